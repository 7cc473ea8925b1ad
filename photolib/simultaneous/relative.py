"""Relative orientation of a pair of photos (coplanarity, eight-point start, then Gauss-Newton on
Eq. (26))."""
from dataclasses import dataclass, field

import numpy as np

from ..leastsquares.linalg import jacobi_conditions
from ..leastsquares.statistics import a_posteriori_sigma0
from ..generated.collinearity import collinearity
from ..model.rotation import apply_rotation_increment, opk_from_matrix, rotation_opk
from .attitude import collinearity_at, opk_jacobian
from .intersection import linear_intersection
from .rays import (OrientationError, check_interior, _finite, hartley, homogeneous, in_front, in_front_at,
                   normalized_rays, null_vector, rotation_matrices)

__all__ = ["RelativeOrientation", "relative_orientation"]


@dataclass
class RelativeOrientation:
    """A relatively oriented stereo model (one photo fixed, the base of unit length).

    The model frame is the camera frame of the left photo: ``exterior_left``
    is all zeros; ``exterior_right`` = (omega, phi, kappa, bx, by, bz) with
    ``bx^2 + by^2 + bz^2 = 1`` (the right camera station is the base vector).
    ``model_points`` {id: (3,)} for the common points, in base units;
    ``residuals`` (n, 4) = (vx, vy) left, (vx, vy) right, observed minus
    computed, rows in ``point_ids`` order; ``sigma0`` a posteriori standard
    deviation of unit weight (with sigma=None: rms photo residual in metres),
    ``redundancy`` = 4 n - (5 + 3 n) = n - 5; ``condition`` of the reduced
    (Jacobi-scaled) 5x5 normal matrix; ``covariance`` (6, 6) of
    ``exterior_right`` (rank 5: the base moves only on the unit sphere),
    sigma0^2 times the inverse of the reduced normal matrix, propagated from
    the attitude increment (photolib.simultaneous.attitude.opk_jacobian; not finite for
    omega and kappa at gimbal lock); ``rotation_right`` the right photo's R.
    """
    exterior_left: np.ndarray
    exterior_right: np.ndarray
    model_points: dict
    residuals: np.ndarray
    sigma0: float
    point_ids: list
    redundancy: int
    iterations: int
    condition: float = field(default=np.nan)
    covariance: np.ndarray = field(default=None, repr=False)
    rotation_right: np.ndarray = field(default=None, repr=False)

    @property
    def base(self):
        return self.exterior_right[3:6]


def _eight_point(ml, mr, label):
    """Essential matrix E with m_r^T E m_l = 0 from normalised rays (n >= 8), Hartley-normalised."""
    Tl, Tr = hartley(ml, label), hartley(mr, label)
    ql, qr = homogeneous(ml) @ Tl.T, homogeneous(mr) @ Tr.T
    A = (qr[:, :, None] * ql[:, None, :]).reshape(len(ql), 9)
    E = Tr.T @ null_vector(A, label, "the essential matrix (eight-point algorithm: points coplanar "
                            "or collinear, or no base parallax)").reshape(3, 3) @ Tl
    U, _, Vt = np.linalg.svd(E)
    if np.linalg.det(U) < 0:
        U = -U
    if np.linalg.det(Vt) < 0:
        Vt = -Vt
    return U, Vt


def _essential_candidates(U, Vt):
    """The four (R_rel, base) decompositions of E = [t]x R with t = -R b."""
    Wz = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    for R in (U @ Wz @ Vt, U @ Wz.T @ Vt):
        for t in (U[:, 2], -U[:, 2]):
            yield R, -R.T @ t


def _triangulate_pair(ext_right, xl, xr, interior_left, interior_right):
    exteriors = np.vstack([np.zeros(6), ext_right])
    R = rotation_matrices(exteriors)
    n = len(xl)
    photo = np.repeat([0, 1], n)
    point = np.tile(np.arange(n), 2)
    interiors = np.vstack([np.tile(interior_left, (n, 1)), np.tile(interior_right, (n, 1))])
    X, _ = linear_intersection(R[photo], exteriors[photo, 3:6], interiors, point, np.vstack([xl, xr]), n)
    return X


def _relative_starts(xl, xr, interior_left, interior_right, label):
    """The four candidate starts (exterior_right, model points), most points in front first."""
    U, Vt = _eight_point(normalized_rays(xl, interior_left), normalized_rays(xr, interior_right), label)
    starts = []
    for R, b in _essential_candidates(U, Vt):
        ext = np.concatenate([opk_from_matrix(R), b])
        X = _triangulate_pair(ext, xl, xr, interior_left, interior_right)
        if not np.isfinite(X).all():
            continue
        starts.append((int(np.sum((X[:, 2] < 0) & in_front(ext, X))), ext, X))
    if not starts:
        raise OrientationError(f"{label}: degenerate geometry: parallel rays for every candidate start")
    starts.sort(key=lambda s: -s[0])
    return [(ext, X) for count, ext, X in starts if count > len(xl) // 2] or [starts[0][1:]]


def _tangent_basis(b):
    """Two unit vectors orthogonal to the unit base b (the free base directions)."""
    helper = np.eye(3)[np.argmin(np.abs(b))]
    e1 = np.cross(b, helper)
    e1 /= np.linalg.norm(e1)
    return np.column_stack([e1, np.cross(b, e1)])


def relative_orientation(coords_left, coords_right, interior_left, interior_right, sigma=None,
                         initial=None, pair=None, max_iterations=100, tol=1e-10):
    """Relative orientation of a stereo pair from photo coordinates alone.

    The paper's path: the left photo held fixed (exterior all zeros), the base
    of unit length.  Five parameters of the right photo: its attitude,
    corrected by the local increment R <- R(dtheta) R (any attitude, the
    generated ``collinearity_increment``), and the direction of the base b
    (|b| = 1 kept exactly: each step moves b in its tangent plane, two
    parameters, and renormalises).

    Start: the linear eight-point algorithm on normalised rays with Hartley
    normalisation (needs >= 8 common points, not all coplanar), decomposed into
    the four (R, b) candidates; the one with most points in front of both
    cameras.  With ``initial`` = (omega, phi, kappa, bx, by, bz) the start is
    given and 5 common points suffice.  Then Gauss-Newton on Eq. (26) over the
    5 parameters and the model points with the generated Jacobians, the
    points reduced out by batched 3x3 blocks, a correction that increases the
    residuals halved; converged when every correction is below ``tol``
    (radians and base units).  When the best candidate does not converge,
    the other candidates with most points in front are tried.  With noise,
    exactly 8 points often give a poor start: use 12 or more.

    Parameters
    ----------
    coords_left, coords_right : {point_id: (x, y)} photo coordinates.
    interior_left, interior_right : (f, x0, y0).
    sigma : standard deviation of a photo coordinate (None: unit weight).
    pair : optional (left_id, right_id) for the messages.

    Raises OrientationError: too few common points, NaN, degenerate geometry
    (ill-conditioned eight-point system or final normal matrix), points
    behind a camera, non-convergence.
    """
    label = "relative orientation" + (f" of {pair[0]!r} and {pair[1]!r}" if pair else "")
    interior_left = check_interior(interior_left, f"{label}: left photo")
    interior_right = check_interior(interior_right, f"{label}: right photo")
    if sigma is not None and not (np.isfinite(sigma) and sigma > 0):
        raise OrientationError(f"{label}: sigma {sigma} must be positive and finite")
    ids = [i for i in coords_left if i in coords_right]
    needed = 5 if initial is not None else 8
    if len(ids) < needed:
        why = "with initial values" if initial is not None else \
            "for the linear eight-point start; 5 suffice with initial="
        raise OrientationError(f"{label}: needs at least {needed} common points ({why}), got {len(ids)}: {ids}")
    xl = _finite(np.array([coords_left[i] for i in ids], dtype=float).reshape(-1, 2),
                 f"{label}: left photo coordinates", ids)
    xr = _finite(np.array([coords_right[i] for i in ids], dtype=float).reshape(-1, 2),
                 f"{label}: right photo coordinates", ids)
    for side, xy in (("left", xl), ("right", xr)):
        spread = np.linalg.svd(xy - xy.mean(axis=0), compute_uv=False)
        if not spread[1] > 1e-2 * spread[0]:
            raise OrientationError(f"{label}: degenerate geometry: the {side} photo points are (nearly) collinear "
                                   f"(spread {spread[1]:.3g} m across, {spread[0]:.3g} m along the line)")
    if initial is None:
        starts = _relative_starts(xl, xr, interior_left, interior_right, label)
    else:
        ext = _finite(np.asarray(initial, dtype=float).reshape(6), f"{label}: initial")
        norm = np.linalg.norm(ext[3:])
        if not norm > 0:
            raise OrientationError(f"{label}: the initial base has no length")
        ext[3:] /= norm
        X = _triangulate_pair(ext, xl, xr, interior_left, interior_right)
        if not np.isfinite(X).all():
            raise OrientationError(f"{label}: the initial values give parallel rays")
        starts = [(ext, X)]
    first_error = None
    for ext, X in starts:
        try:
            ext, R, X, F_l, F_r, S, iterations = _relative_gauss_newton(
                ext, X, xl, xr, interior_left, interior_right, ids, label, max_iterations, tol)
            behind = ~((X[:, 2] < 0) & in_front_at(R, ext[3:], X))
            if behind.any():
                raise OrientationError(f"{label}: model points behind a camera (wrong start or blunders): "
                                       f"{[ids[i] for i in np.flatnonzero(behind)[:5]]}")
            break
        except OrientationError as error:
            first_error = first_error or error
    else:
        raise first_error
    redundancy = len(ids) - 5
    weight = 1.0 if sigma is None else 1.0 / sigma ** 2
    vtpv = weight * (np.sum(F_l ** 2) + np.sum(F_r ** 2))
    sigma0 = float(a_posteriori_sigma0(vtpv, redundancy))
    T = np.zeros((6, 5))                       # (dtheta, tangent 1, 2) -> exterior_right
    T[:3, :3] = opk_jacobian(R)[0, :3, :3]     # not finite for omega, kappa at gimbal lock
    T[3:, 3:] = _tangent_basis(ext[3:])
    with np.errstate(invalid="ignore"):
        covariance = sigma0 ** 2 * T @ np.linalg.inv(weight * S) @ T.T
    return RelativeOrientation(
        exterior_left=np.zeros(6), exterior_right=ext,
        model_points={i: X[k].copy() for k, i in enumerate(ids)},
        residuals=np.hstack([F_l, F_r]), sigma0=sigma0, point_ids=ids,
        redundancy=redundancy, iterations=iterations, condition=float(jacobi_conditions(S)), covariance=covariance,
        rotation_right=R)


def _relative_normals(R, b, X, xl, xr, interior_left, interior_right):
    """Misclosures and normal-equation blocks of the pair at (R, b, X), Eq. (26).

    Unknowns: p = (the increment dtheta of the right attitude R <- R(dtheta) R,
    two base directions in the tangent plane of b) and the model points;
    A = dF_right/dp (the generated ``collinearity_increment``, its base
    columns times the tangent basis), B = dF/dX (generated).
    """
    F_l, J_l = collinearity(np.zeros(6), X, xl, interior_left)
    F_r, J_r = collinearity_at(R, b, X, xr, interior_right)
    E2 = _tangent_basis(b)
    A = np.concatenate([J_r["exterior_orientation"][..., :3], J_r["exterior_orientation"][..., 3:] @ E2], axis=-1)
    Bl, Br = J_l["object_point"], J_r["object_point"]
    return dict(
        F_l=F_l, F_r=F_r, E2=E2, cost=float(np.sum(F_l ** 2) + np.sum(F_r ** 2)),
        N_pp=np.einsum("nri,nrj->ij", A, A), N_pj=np.einsum("nri,nrj->nij", A, Br),
        N_jj=np.einsum("nri,nrj->nij", Bl, Bl) + np.einsum("nri,nrj->nij", Br, Br),
        g_p=np.einsum("nri,nr->i", A, F_r),
        g_j=np.einsum("nri,nr->ni", Bl, F_l) + np.einsum("nri,nr->ni", Br, F_r))


def _relative_step(system):
    """Corrections (dp, dX) with the points reduced out by their 3x3 blocks, and the reduced matrix S.

    Normal equations [N_pp N_pj; N_jp N_jj] [dp; dX] = -[g_p; g_j]; with the
    point blocks eliminated, S = N_pp - sum N_pj N_jj^-1 N_jp (5 x 5).
    """
    N_jj_inv = np.linalg.inv(system["N_jj"])
    K = np.einsum("nij,njk->nik", system["N_pj"], N_jj_inv)          # N_pj N_jj^-1
    S = system["N_pp"] - np.einsum("nik,nlk->il", K, system["N_pj"])
    dp = np.linalg.solve(S, -system["g_p"] + np.einsum("nik,nk->i", K, system["g_j"]))
    dX = -np.einsum("nij,nj->ni", N_jj_inv, system["g_j"] + np.einsum("nij,i->nj", system["N_pj"], dp))
    return dp, dX, S


def _relative_apply(R, b, X, E2, dp, dX):
    """The right attitude by R <- R(dtheta) R, the base in its tangent plane (renormalised), the points."""
    base = b + E2 @ dp[3:]
    return apply_rotation_increment(R, dp[:3]), base / np.linalg.norm(base), X + dX


def _relative_gauss_newton(ext, X, xl, xr, interior_left, interior_right, ids, label, max_iterations, tol):
    """Gauss-Newton with step halving: a correction that increases the residuals is halved
    (at most 10 times); convergence is judged on the full correction.

    Returns (exterior_right (omega, phi, kappa, base), R of the right photo, X, F_l, F_r, S, iterations).
    """
    R, b = rotation_opk(*ext[:3]), np.asarray(ext[3:6], dtype=float)
    system = _relative_normals(R, b, X, xl, xr, interior_left, interior_right)
    for iteration in range(1, max_iterations + 1):
        try:
            dp, dX, _ = _relative_step(system)
        except np.linalg.LinAlgError:
            raise OrientationError(f"{label}: degenerate geometry: singular normal equations at iteration "
                                   f"{iteration} (points coplanar or collinear, or no base parallax?)") from None
        if not (np.isfinite(dp).all() and np.isfinite(dX).all()):
            raise OrientationError(f"{label}: Gauss-Newton diverged at iteration {iteration}")
        small = max(np.abs(dp).max(), np.abs(dX).max()) <= tol
        step = 1.0
        for _ in range(11):
            trial_R, trial_b, trial_X = _relative_apply(R, b, X, system["E2"], step * dp, step * dX)
            trial = _relative_normals(trial_R, trial_b, trial_X, xl, xr, interior_left, interior_right)
            if small or (np.isfinite(trial["cost"]) and trial["cost"] <= system["cost"] * (1.0 + 1e-9)):
                break
            step /= 2.0
        else:
            raise OrientationError(f"{label}: Gauss-Newton diverged: no correction reduces the residuals "
                                   f"(iteration {iteration}; weak geometry, too few points or blunders?)")
        R, b, X, system = trial_R, trial_b, trial_X, trial
        if small:
            _check_relative_geometry(system, ids, label)
            _, _, S = _relative_step(system)
            ext = np.concatenate([opk_from_matrix(R), b])
            return ext, R, X, system["F_l"], system["F_r"], S, iteration
    raise OrientationError(f"{label}: Gauss-Newton did not converge in {max_iterations} iterations "
                           f"(last corrections {np.abs(dp).max():.3g} rad / {np.abs(dX).max():.3g} base units)")


def _check_relative_geometry(system, ids, label):
    """OrientationError when the final normal matrix is (nearly) singular."""
    cond_j = jacobi_conditions(system["N_jj"])
    if np.any(cond_j > 1e14):
        raise OrientationError(f"{label}: degenerate geometry: no parallax (parallel rays) at points "
                               f"{[ids[i] for i in np.flatnonzero(cond_j > 1e14)[:5]]}")
    _, _, S = _relative_step(system)
    cond = float(jacobi_conditions(S))
    if cond > 1e12:
        raise OrientationError(f"{label}: degenerate geometry: the reduced normal matrix of the five "
                               f"orientation parameters is singular (condition {cond:.3g})")
