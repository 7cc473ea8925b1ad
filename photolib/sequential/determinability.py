"""Which of the seven absolute-orientation parameters a set of control determines.

For control items and object-space coordinates, the conditions of every
item (the object-space catalogue: Eq. (27)-(54), and Eq. (1) for control
points) are differentiated with respect to the seven parameters in the
*tangent parametrisation* at the solution,

    X = O + (1 + ds) R(domega, dphi, dkappa) (X0 - O) + dC,

i.e. a small scale change about the reference point O, small rotations
about the OBJECT X, Y, Z axes through O, and small translations along X, Y,
Z.  This is Eq. (1)'s generated ``absolute_control`` Jacobian evaluated at
s = 1, omega = phi = kappa = 0, C = O with model_point = X0 - O, chained
with each condition's Jacobian with respect to its points.  The parameters
are named as in Eq. (1): s, omega, phi, kappa, Cx, Cy, Cz, with this
tangent meaning (omega, phi, kappa = rotations about the object X, Y, Z
axes; the kappa of Eq. (1) is always the rotation about the object Z axis).

The reference point O is the centroid of the control points (items of
kind control_point) when there are any, else the centroid of every point
the control names: so "rotation about the object Z axis" is a rotation
about the vertical through O, and is not mixed with a translation.

The Jacobian is whitened by the conditions' weight (A A^T)^-1 (unit sigma
for every coordinate) and translations are measured in units of the
control's size L, so the singular values say how strongly each direction
is fixed per unit of coordinate noise.  Shape parameters (sphere, circle)
are eliminated by projection.  Rank = number of singular values above
1e-8 of the largest (or of L); a parameter is *determined* when its unit
vector is orthogonal to the null space; the null space is described in
words in the object frame by photolib.model.transformations.in_words, as
the datum analysis of the simultaneous system describes its free
transformations.
"""
from dataclasses import dataclass, field

import numpy as np

from ..leastsquares.dense import Chain, Observations, assemble, block_eigh, cofactor_of_conditions
from ..leastsquares.errors import InputError
from ..model.control import ControlError, ControlItem
from ..model.geometry import PARAMETERS
from ..model.transformations import in_words
from .object_terms import build_conditions

__all__ = ["Determinability", "analyse", "rank_analysis", "fixed_subspace", "subspace_gap"]



def _whitener(A, q):
    """W with W^T W = (A Q A^T)^-1 on its range (dependent conditions dropped).

    Judged unit-free on D M D with a unit diagonal (D = diag(M)^(-1/2)): the
    conditions differ in units, so their eigenvalues cannot be compared unscaled.
    """
    M = cofactor_of_conditions(A, q)
    if M.size == 0:
        return np.zeros((0, 0))
    d = np.diag(M)
    D = np.where(d > 0, 1.0 / np.sqrt(np.where(d > 0, d, 1.0)), 0.0)
    w, V = block_eigh(M * D[:, None] * D[None, :])     # the same range and W^T W, block by block
    keep = w > 1e-12 * max(w.max(initial=0.0), 1e-300)
    return (V[:, keep] / np.sqrt(w[keep])).T * D[None, :]


def rank_analysis(A, B, q, column_scale, n_main=7, rtol=1e-8, reference=1.0, min_singular=0.0, rank=None):
    """Rank, singular values (n_main,), null space (n_main, k, scaled) and whitened Jacobian of conditions.

    The shape-parameter columns (after the first n_main) are projected out;
    ``column_scale`` multiplies the main columns (units).  A direction
    counts when its singular value exceeds ``rtol`` of the largest (or of
    ``reference``) and ``min_singular`` (with variances q in their true
    units, 1 / singular value is the direction's standard deviation).
    A given ``rank`` overrides the count (the null space is then the
    n_main - rank weakest directions).
    """
    W = _whitener(A, q)
    J = W @ B
    Jm = J[:, :n_main] * column_scale[None, :]
    if J.shape[1] > n_main and J.shape[0]:
        Jn = J[:, n_main:]
        U, sv, _ = np.linalg.svd(Jn, full_matrices=False)
        U = U[:, sv > 1e-10 * max(sv.max(initial=0.0), 1e-300)]
        Jm = Jm - U @ (U.T @ Jm)
    if Jm.shape[0] == 0:
        return 0, np.zeros(n_main), np.eye(n_main), Jm
    _, sv, Vt = np.linalg.svd(Jm, full_matrices=True)
    singular = np.zeros(n_main)
    singular[:len(sv)] = sv
    if rank is None:
        rank = int(np.sum(singular > max(rtol * max(singular.max(), reference), min_singular)))
    null = Vt[rank:].T                              # scaled coordinates, orthonormal
    return rank, singular, null, Jm


@dataclass
class Determinability:
    """What a set of control determines (tangent parametrisation about ``origin``, see the module).

    rank               rank of the whitened Jacobian of the conditions wrt the seven parameters
    singular_values    (7,) descending; zero ones are the free directions
    determined         parameter names (of s, omega, phi, kappa, Cx, Cy, Cz) fixed individually
    free, fixed        the free and the fixed directions in words (object frame)
    null_space         (7, k) basis of the free directions (ds, dω, dφ, dκ, dCx, dCy, dCz), translations in m
    fixed_fraction     (7,) |projection of each parameter's unit vector onto the fixed directions|^2
    """
    rank: int
    singular_values: np.ndarray
    determined: list
    free: list
    fixed: list
    null_space: np.ndarray
    fixed_fraction: np.ndarray
    origin: np.ndarray
    length_scale: float
    conditions: int
    jacobian: np.ndarray = field(repr=False, default=None)

    def as_dict(self):
        return {"rank": self.rank, "determined": list(self.determined), "free": list(self.free),
                "fixed": list(self.fixed), "singular_values": [float(v) for v in self.singular_values]}

    def summary(self):
        return (f"rank {self.rank}: determined {', '.join(self.determined) or 'none'}; "
                f"free: {', '.join(self.free) or 'none'}")


def reference_point(items, coordinates):
    """O: centroid of the control points, else of every point the control names."""
    cps = [i.points[0] for i in items if i.kind == "control_point"]
    ids = cps or list(dict.fromkeys(p for i in items for p in i.points))
    return np.mean([np.asarray(coordinates[p], float) for p in ids], axis=0) if ids else np.zeros(3)


def analyse(items, object_points, camera_stations=None, origin=None, sigma=None, max_std=0.1):
    """The determinability of ``items`` given true (or solved) object-space coordinates.

    Parameters
    ----------
    items : list of ControlItem
    object_points, camera_stations : dict id -> (3,) object coordinates
    origin : (3,), optional
        Reference point O of the rotations and scale (default :func:`reference_point`).
    sigma : float, optional
        Object-space standard deviation of the coordinates (for noisy,
        adjusted coordinates): a direction whose standard deviation exceeds
        ``max_std`` (rad; relative scale; translation in units of the
        control's size) then counts as free.  None: exact coordinates, a
        purely numerical rank.
    """
    items = [items] if isinstance(items, ControlItem) else list(items)
    cams = dict(camera_stations or {})
    coords = {**object_points, **cams}
    for item in items:
        if not isinstance(item, ControlItem):
            raise ControlError(f"expected ControlItems, got {type(item).__name__}")
        for pid in item.points:
            if pid not in coords:
                raise ControlError(f"{item.label}: unknown point id {pid!r} (not in the object points)")
            if not np.all(np.isfinite(np.asarray(coords[pid], float))):
                raise ControlError(f"{item.label}: point {pid!r} has non-finite coordinates {coords[pid]}")
    O = reference_point(items, coords) if origin is None else np.asarray(origin, float)
    relative = {k: np.asarray(v, float) - O for k, v in coords.items()}
    obs = Observations(relative, sigma=1.0, camera_ids=cams)
    chain = Chain.full(0)
    terms, names, values = build_conditions(items, obs, chain, lambda ids: np.array([coords[p] for p in ids]))
    x = np.concatenate([[1.0, 0.0, 0.0, 0.0], O, values])
    F, A, B, _ = assemble(terms, x, obs.values)
    used = list(dict.fromkeys(p for i in items for p in i.points))
    L = float(np.sqrt(np.mean([np.sum(relative[p] ** 2) for p in used]))) if used else 1.0
    L = L if L > 0 else 1.0
    scale = np.array([1.0, 1.0, 1.0, 1.0, L, L, L])
    min_singular = 0.0 if sigma is None else sigma / max_std
    rank, sv, null_scaled, J = rank_analysis(A, B, obs.variances, scale, reference=L, min_singular=min_singular)
    null = null_scaled * scale[:, None]
    null = np.linalg.qr(null)[0] if null.shape[1] else null
    fixed_fraction = 1.0 - np.sum(null_scaled ** 2, axis=1)
    determined = [p for p, f in zip(PARAMETERS, fixed_fraction) if f > 1 - (1e-9 if sigma is None else 1e-6)]
    free, fixed = in_words(null_scaled, O, L)
    return Determinability(rank=rank, singular_values=sv, determined=determined, free=free, fixed=fixed,
                           null_space=null, fixed_fraction=np.clip(fixed_fraction, 0.0, 1.0), origin=O,
                           length_scale=L, conditions=len(F), jacobian=J)


def fixed_subspace(jacobian, rank):
    """Orthonormal basis (7, rank) of the directions a control set fixes.

    ``jacobian`` is the whitened, column-scaled Jacobian (m, 7) of the
    conditions with respect to (ds, dω, dφ, dκ, dCx, dCy, dCz) (the
    ``jacobian`` of a :class:`photolib.sequential.determinability.Determinability`);
    its row space is the fixed subspace, the null space the free one.
    """
    J = np.asarray(jacobian, dtype=float)
    if J.ndim != 2 or J.shape[1] != 7:
        raise InputError(f"fixed_subspace: the Jacobian must have shape (m, 7), got {J.shape}")
    if not 0 <= rank <= min(J.shape[0], 7):
        raise InputError(f"fixed_subspace: rank {rank} impossible for a Jacobian of shape {J.shape}")
    if rank == 0:
        return np.zeros((7, 0))
    return np.linalg.svd(J, full_matrices=True)[2][:rank].T


def subspace_gap(A, B):
    """Sine of the largest principal angle between the column spaces of A and B (0: the same space).

    Subspaces of different dimension are 1 apart.
    """
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    if A.shape[1] != B.shape[1]:
        return 1.0
    if A.shape[1] == 0:
        return 0.0
    Qa, Qb = np.linalg.qr(A)[0], np.linalg.qr(B)[0]
    return float(np.linalg.norm(Qa - Qb @ (Qb.T @ Qa), 2))
