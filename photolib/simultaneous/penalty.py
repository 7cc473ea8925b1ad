"""A hard condition held exactly (Lagrange multipliers) or as a heavy penalty, as today's libraries do.

The paper holds its constraints exactly, with the bordered normal
equations of its appendix (photolib.leastsquares.reduction)::

    [ N  C^T ] [dx]   [  b ]
    [ C   0  ] [ k ] = [ -w ].

Users of today's bundle-adjustment libraries (Ceres, GTSAM; Triggs et al.
2000) often write the same condition as one more observation with a tiny
standard deviation sigma_hard, a *penalty*::

    (N + C^T W_1 C / sigma_hard^2) dx = b - C^T W_1 w / sigma_hard^2,

W_1 = (A A^T)^-1 the weight of the condition observed with sigma 1 (for the
distance of Eq. (30), F = S^2 - |X_j - X_s|^2, A = dF/dS = 2 S).  The
penalty solution differs from the exact one by a bias of order
sigma_hard^2 (the condition is only nearly held), and the penalty normal
matrix grows ill-conditioned as 1/sigma_hard^2, so that its Cholesky
factorization, the workhorse of those libraries, breaks down at a stiff
penalty while the bordered system stays regular.

:func:`hard_condition_system` reads the bundle's linearization
(photolib.leastsquares.terms.linearize, in the order of photolib.leastsquares.layout)
into dense matrices, the datum fixed the way Ceres does it: the parameters
of one photo held constant (their columns removed), the scale left to the
hard condition.  For the small networks of the book only.
"""
from dataclasses import dataclass

import numpy as np

from ..leastsquares.layout import Layout
from ..leastsquares.linalg import bordered_scale, equilibrated_condition, jacobi_conditions
from ..leastsquares.terms import Unknown, linearize, zero_residuals
from .bundle_terms import BundleError

__all__ = ["HardConditionSystem", "hard_condition_system", "bordered_matrix", "exact_step", "condition_sigma",
           "penalty_normal", "penalty_step", "cholesky_trial", "penalty_bias", "condition_numbers", "slope_range",
           "loglog_slope"]

#: the bias of a penalty below this many network sizes times the machine epsilon is round-off (slope_range)
ROUND_OFF = 1e3
#: the penalty regime: sigma_hard at most this fraction of condition_sigma (slope_range)
STIFF = 0.1
#: a Cholesky factor whose L L^T misses the normal matrix of the photos by more than this (relative) has lost them
RECONSTRUCTION_BOUND = 1e-6


@dataclass
class HardConditionSystem:
    """The linearized network around one hard condition, dense (see the module docstring).

    normal      (u, u) N of every observation but the hard condition, held photo columns removed
    rhs         (u,) b = -B^T W w of the same observations
    condition   (c, u) C, the rows of the hard condition
    misclosure  (c,) w, its misclosure at the approximations
    unit_weight (c, c) W_1, its weight observed with standard deviation 1 (its value's unit)
    lengths     (u,) True for the coordinates of object points and camera stations
    names       (u,) (kind, id, component) of every unknown
    size        the extent of the object points (RMS distance from their centroid), in the network's units
    """
    normal: np.ndarray
    rhs: np.ndarray
    condition: np.ndarray
    misclosure: np.ndarray
    unit_weight: np.ndarray
    lengths: np.ndarray
    names: list
    size: float


def _addresses(layout):
    """{(kind, index, component): dense address} of every unknown in the bordered ordering of photolib.leastsquares.layout."""
    out = {}
    for kind, n, size in (("photo", layout.n_photos, 6), ("point", layout.n_points, 3)):
        for index in range(n):
            ref = layout.ref(Unknown(kind, np.array([index])))
            for c, a in enumerate(layout.full_address(ref)[0] + np.arange(size)):
                out[(kind, index, c)] = int(a)
    return out


def _design_rows(lt, layout, address):
    """The dense Jacobian (N, r, n) of one linearized term over all unknowns."""
    n = len(address)
    J = np.zeros((lt.F.shape[0], lt.F.shape[1], n))
    for unknown, Ju in zip(lt.term.unknowns, lt.J):
        for c in range(Ju.shape[2]):
            columns = [address[(unknown.kind, int(i), int(unknown.columns[0]) + c)] for i in unknown.index]
            np.add.at(J, (np.arange(len(columns)), slice(None), columns), Ju[:, :, c])
    return J


def hard_condition_system(bundle, condition, held_photo):
    """The :class:`HardConditionSystem` of ``bundle`` at its approximations.

    ``condition`` names an observed control item of the bundle (its sigma
    does not matter: the weight is rescaled to W_1); ``held_photo`` the
    photo whose six parameters are held constant (Ceres:
    SetParameterBlockConstant), six of the seven datum parameters; the
    scale must come from the other observations or the condition.
    """
    params, terms, _ = bundle.build()
    if held_photo not in params.photo_ids:
        raise BundleError(f"held photo {held_photo!r} is not a photo of the bundle")
    layout = Layout(params, terms)
    if layout.n_shapes:
        raise BundleError("hard_condition_system: a bundle with shape parameters is not supported")
    lin = linearize(params, layout, zero_residuals(layout.terms))
    address = _addresses(layout)
    n = len(address)
    hard = [lt for lt in lin.terms if condition in lt.term.labels]
    if len(hard) != 1 or hard[0].W is None:
        raise BundleError(f"{condition!r} must be one observed control item of the bundle (with a sigma)")
    normal, rhs = np.zeros((n, n)), np.zeros(n)
    for lt in lin.terms:
        if lt.W is None:
            raise BundleError(f"{lt.term.kind or lt.term.name} {lt.term.labels[0]!r}: hard_condition_system "
                              "takes observations only (photo coordinates and the one condition)")
        J = _design_rows(lt, layout, address)
        others = np.array([label != condition for label in lt.term.labels])    # the term's other instances
        J, W, w = J[others], lt.W[others], lt.w[others]
        normal += np.einsum("kri,krj->ij", J, W @ J)
        rhs -= np.einsum("kri,kr->i", J, np.einsum("krs,ks->kr", W, w))
    lt = hard[0]
    k = lt.term.labels.index(condition)
    C = _design_rows(lt, layout, address)[k]
    A = lt.A[k]
    held = np.array([address[("photo", params.photo_ids.index(held_photo), c)] for c in range(6)])
    keep = np.setdiff1d(np.arange(n), held)
    order = sorted(address, key=address.get)
    names = [(kind, (params.photo_ids if kind == "photo" else params.point_ids)[i], c) for kind, i, c in order]
    lengths = np.array([kind == "point" or c >= 3 for kind, _, c in order])
    X = params.points - params.points.mean(axis=0)
    return HardConditionSystem(normal[np.ix_(keep, keep)], rhs[keep], C[:, keep], lt.w[k].copy(),
                               np.linalg.inv(A @ A.T), lengths[keep], [names[i] for i in keep],
                               float(np.sqrt(np.mean(np.sum(X ** 2, axis=1)))))


def bordered_matrix(system):
    """The bordered matrix [N C^T; C 0] and right-hand side [b; -w] of the paper's appendix."""
    N, C = system.normal, system.condition
    c = len(C)
    return np.block([[N, C.T], [C, np.zeros((c, c))]]), np.r_[system.rhs, -system.misclosure]


def exact_step(system):
    """The correction dx (u,) with the condition held exactly: the bordered normal equations (module docstring)."""
    M, rhs = bordered_matrix(system)
    scale = bordered_scale(M)                       # unit-free, as the bundle's own solves
    solution = scale * np.linalg.solve(M * scale[:, None] * scale[None, :], scale * rhs)
    return solution[:len(system.normal)]


def condition_sigma(system):
    """How well the other observations determine the condition's value: sqrt(W_1 C N^-1 C^T) (sigma0 = 1).

    A penalty much looser than this is no constraint; much stiffer, its
    bias falls as sigma_hard^2 (the bias is the misfit times
    sigma_hard^2 / (sigma_hard^2 + condition_sigma^2)).
    """
    C = system.condition
    return float(np.sqrt(np.trace(system.unit_weight @ C @ np.linalg.solve(system.normal, C.T))))


def penalty_normal(system, sigma_hard):
    """(N_p, b_p): the normal equations with the condition observed with standard deviation ``sigma_hard``."""
    if not (np.isfinite(sigma_hard) and sigma_hard > 0):
        raise ValueError(f"sigma_hard must be positive and finite, got {sigma_hard}")
    W = system.unit_weight / sigma_hard ** 2
    C = system.condition
    return system.normal + C.T @ W @ C, system.rhs - C.T @ W @ system.misclosure


def cholesky_trial(matrix, reference):
    """(L or None, why): numpy's Cholesky of ``matrix``; None when it raises or L L^T loses ``reference``.

    ``reference`` is the normal matrix of the photos alone: once the penalty
    swamps it, L L^T - matrix (round-off of the large entries) is no longer
    small against it (relative Frobenius norm above RECONSTRUCTION_BOUND).
    """
    try:
        L = np.linalg.cholesky(matrix)
    except np.linalg.LinAlgError:
        return None, "not positive definite (LinAlgError)"
    error = np.linalg.norm(L @ L.T - matrix) / np.linalg.norm(reference)
    if not np.isfinite(error) or error > RECONSTRUCTION_BOUND:
        return None, f"L L^T misses the photos' normal matrix by more than {RECONSTRUCTION_BOUND:g}"
    return L, "ok"


def penalty_step(system, sigma_hard):
    """(dx or None, why): the penalty correction by Cholesky, None where the factorization breaks down."""
    N, b = penalty_normal(system, sigma_hard)
    L, why = cholesky_trial(N, system.normal)
    if L is None:
        return None, why
    return np.linalg.solve(L.T, np.linalg.solve(L, b)), why


def penalty_bias(system, sigmas):
    """(bias (m,), why (m,)): the largest coordinate difference of the penalty step from the exact one.

    Coordinates of object points and camera stations, in the network's
    units; nan where the Cholesky breaks down.
    """
    exact = exact_step(system)
    bias, why = [], []
    for sigma in sigmas:
        dx, reason = penalty_step(system, sigma)
        bias.append(np.nan if dx is None else float(np.max(np.abs(dx - exact)[system.lengths])))
        why.append(reason)
    return np.array(bias), why


def condition_numbers(system, sigmas):
    """(penalty (m,), bordered): condition numbers of the Jacobi-scaled N_p and of the equilibrated bordered matrix."""
    penalty = np.array([jacobi_conditions(penalty_normal(system, sigma)[0]) for sigma in sigmas])
    return penalty, float(equilibrated_condition(bordered_matrix(system)[0])[0])


def slope_range(system, sigmas, bias):
    """Mask of the sigmas where the bias follows the penalty law, not the looseness or the round-off.

    From the stiffest-but-one side of the regime sigma_hard <= STIFF *
    condition_sigma downwards, while the bias keeps falling and stays above
    ROUND_OFF * eps * the network's size (below it, or once it grows again
    with the condition number, round-off dominates).
    """
    sigmas, bias = np.asarray(sigmas, float), np.asarray(bias, float)
    floor = ROUND_OFF * np.finfo(float).eps * system.size
    mask = np.zeros(len(sigmas), dtype=bool)
    previous = np.inf
    for i in np.argsort(-sigmas):
        if sigmas[i] > STIFF * condition_sigma(system):
            continue
        if not (np.isfinite(bias[i]) and floor < bias[i] < previous):
            break
        mask[i], previous = True, bias[i]
    return mask


def loglog_slope(sigmas, bias):
    """The least-squares slope of log(bias) against log(sigma)."""
    x, y = np.log(np.asarray(sigmas, float)), np.log(np.asarray(bias, float))
    if len(x) < 2 or not np.all(np.isfinite(y)):
        raise ValueError("loglog_slope needs two or more finite, positive biases")
    return float(np.polyfit(x, y, 1)[0])
