"""Linear algebra shared by both systems: unit-free scaling, conditions, solves.

* :func:`bordered_scale`, :func:`scaled_condition`, :func:`equilibrated_condition`,
  :func:`scaled_inverse`: the symmetric scaling D under which D M D of a bordered system
  [N C^T; C 0] is the same in every length unit, network size and uniform change of the sigmas,
  the condition number of D M D and the inverse through it (the bundle's reduction and the
  sequential normal equations);
* :func:`jacobi_conditions`: condition numbers of positive definite stacks after Jacobi scaling
  (the approximations' small systems);
* :func:`minimum_norm_solve`: N dx = g, minimum norm over known free directions, with the errors
  naming the parameters the control does not determine;
* :func:`independent_rows`: the conditions that do not repeat earlier ones.
* :func:`numerical_rank`: the rank from the singular values, relative to the largest.

Imports numpy and photolib.leastsquares.errors only.
"""
import numpy as np

from .errors import NotDeterminedError


def bordered_scale(M, from_rows=None):
    """Unit-free symmetric scaling D of a stack of bordered matrices [N C^T; C 0] (see below).

    * an unknown with N_ii > 0: Jacobi, D_i = 1 / sqrt(N_ii), so D N D has a unit diagonal;
    * a row with a zero diagonal -- a constraint row (its multiplier) -- then to unit norm over
      the scaled unknowns of the first kind (D_k);
    * an unknown seen by no observation (zero diagonal, zero row of N), or one that only its
      constraints determine (``from_rows``, a mask: the parameters of a shape, even with an
      observed radius), by its largest coefficient in the scaled constraint rows.

    A change of the length unit or of the network's size multiplies every unknown and every
    condition by a power of the factor, M -> T M T with T diagonal; a uniform change of the
    observation sigmas multiplies N by a constant.  D M D is the same in every case, so the
    rank and conflict decisions made on it are unit-free.
    """
    diagonal = np.diagonal(M, axis1=-2, axis2=-1)
    observed = diagonal > 0
    if from_rows is not None:
        observed = observed & ~from_rows
    scale = np.where(observed, 1.0 / np.sqrt(np.where(observed, diagonal, 1.0)), 0.0)
    row_norm = np.sqrt(np.sum((M * scale[..., None, :]) ** 2, axis=-1))
    rows = ~observed & (row_norm > 0)
    scale = np.where(rows, 1.0 / np.where(rows, row_norm, 1.0), scale)
    largest = np.max(np.abs(M * scale[..., None, :]), axis=-1)
    rest = scale == 0
    return np.where(rest, 1.0 / np.where(rest & (largest > 0), largest, 1.0), scale)


def equilibrated_condition(M, from_rows=None):
    """(condition numbers, scale) of a stack of bordered matrices in the unit-free scaling of
    :func:`bordered_scale`: the quantity tested against :data:`CONDITION_LIMIT`."""
    scale = bordered_scale(M, from_rows)
    return scaled_condition(M, scale), scale


def scaled_condition(M, scale):
    """Condition numbers (ratio of the extreme |eigenvalues|) of a stack of symmetric D M D."""
    Me = M * scale[..., :, None] * scale[..., None, :]
    lam = np.abs(np.linalg.eigvalsh(0.5 * (Me + np.swapaxes(Me, -1, -2))))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(lam.min(axis=-1) > 0, lam.max(axis=-1) / lam.min(axis=-1), np.inf)


def scaled_inverse(M, scale):
    """Inverse of a stack of matrices through the equilibrated matrix D M D (D = diag(scale))."""
    Me = M * scale[..., :, None] * scale[..., None, :]
    return np.linalg.inv(Me) * scale[..., :, None] * scale[..., None, :]


def jacobi_conditions(N):
    """Condition numbers of symmetric matrices N (..., k, k) after Jacobi scaling
    (inf where not positive definite)."""
    d = np.sqrt(np.clip(np.einsum("...ii->...i", N), 0.0, None))
    ok = np.all(d > 0, axis=-1)
    safe = np.where(d > 0, d, 1.0)
    eig = np.linalg.eigvalsh(N / (safe[..., :, None] * safe[..., None, :]))
    with np.errstate(divide="ignore"):
        cond = np.where(eig[..., 0] > 0, eig[..., -1] / np.where(eig[..., 0] > 0, eig[..., 0], 1.0), np.inf)
    return np.where(ok, cond, np.inf)


def minimum_norm_solve(N, g, nullity, names, context):
    """dx with N dx = g; minimum norm (scaled) over the known free directions when nullity > 0."""
    u = N.shape[0]
    if u == 0 or nullity >= u:          # nothing to estimate: every direction is free
        return np.zeros(u), np.zeros((u, u)), 1.0
    d = np.diag(N)
    if nullity == 0:
        # unit-free: a parameter the conditions do not feel has a zero column; the diagonals of parameters
        # in different units (s, angles, lengths) cannot be compared with each other
        dead = [names[k] for k in np.flatnonzero(~(d > 0))]
        if dead:
            raise NotDeterminedError(f"{context}: the control does not determine {', '.join(dead)}")
        Ds = bordered_scale(N)        # Jacobi scaling (bordered_scale): D N D has a unit diagonal
    else:                              # round-off columns of the known free directions stay unscaled
        Ds = 1.0 / np.sqrt(np.where(d > 1e-14 * max(d.max(), 1e-300), d, 1.0))
    w, V = np.linalg.eigh(N * Ds[:, None] * Ds[None, :])
    keep = slice(nullity, u)
    cond = w[-1] / w[nullity] if w[nullity] > 0 else np.inf
    if not np.isfinite(cond) or cond > 1e12:
        weak = [names[k] for k in np.flatnonzero(np.abs(V[:, nullity]) > 0.3)]
        raise NotDeterminedError(f"{context}: singular normal equations (condition number {cond:.1e}); "
                                 f"the control does not determine {', '.join(weak) or 'all parameters'}")
    Qs = (V[:, keep] / w[keep]) @ V[:, keep].T
    Q = Qs * Ds[:, None] * Ds[None, :]
    return Q @ g, Q, cond


def numerical_rank(M, rtol=1e-8):
    """The number of singular values of M above ``rtol`` times the largest (0 for a zero matrix)."""
    s = np.linalg.svd(np.atleast_2d(np.asarray(M, dtype=float)), compute_uv=False)
    return int(np.sum(s > rtol * s[0])) if s.size and s[0] > 0 else 0


def independent_rows(A, variances, tol=1e-9):
    """Bool mask keeping each condition unless it repeats a combination of the earlier ones.

    Rows of A Q^(1/2) are tested in order (Gram-Schmidt): a row whose part
    orthogonal to the earlier kept rows is below ``tol`` of its length is
    dropped.  One QR decomposition of their transpose decides when no row
    is dependent; after a dependent row the diagonal of R no longer
    measures the later rows' new parts (a later row's new direction can
    land above the diagonal), so the rows are then tested one by one.
    """
    W = A * np.sqrt(variances)
    if not len(W):
        return np.zeros(0, bool)
    norms = np.linalg.norm(W, axis=1)
    if W.shape[0] <= W.shape[1]:
        rest = np.abs(np.diag(np.linalg.qr(W.T, mode="r")))
        if np.all((norms > 0) & (rest > tol * norms)):
            return np.ones(len(W), bool)
    return _independent_rows_in_order(W, norms, tol)


def _independent_rows_in_order(W, norms, tol):
    """The Gram-Schmidt test of :func:`independent_rows`, row by row against an orthonormal basis."""
    keep = np.zeros(len(W), bool)
    basis = np.zeros((0, W.shape[1]))
    for i, row in enumerate(W):
        if norms[i] == 0:
            continue
        rest = row - basis.T @ (basis @ row)
        rest -= basis.T @ (basis @ rest)          # a second pass keeps the basis orthonormal
        size = np.linalg.norm(rest)
        if size > tol * norms[i]:
            keep[i] = True
            basis = np.vstack([basis, rest / size])
    return keep
