"""Resection of one photo from known object points: DLT or plane-homography start, then Gauss-Newton
on Eq. (26)."""
import numpy as np

from ..leastsquares.linalg import jacobi_conditions
from ..leastsquares.statistics import a_posteriori_sigma0
from ..model.rotation import apply_rotation_increment, opk_from_matrix, rotation_opk
from .attitude import collinearity_at, opk_jacobian
from .rays import (OrientationError, check_interior, _finite, hartley, homogeneous, in_front_at,
                   nearest_rotation, normalized_rays, null_vector)

__all__ = ["resection"]


def _dlt_start(X, m, label):
    """Exterior from the direct linear transformation m ~ P (X, 1) (>= 6 points, not coplanar)."""
    T3, T2 = hartley(X, label), hartley(m, label)
    Xh, mh = homogeneous(X) @ T3.T, homogeneous(m) @ T2.T
    zero = np.zeros_like(Xh)
    A = np.vstack([np.hstack([Xh, zero, -mh[:, :1] * Xh]), np.hstack([zero, Xh, -mh[:, 1:2] * Xh])])
    P = np.linalg.inv(T2) @ null_vector(A, label, "the DLT (points coplanar?)").reshape(3, 4) @ T3
    M = P[:, :3]
    scale = np.cbrt(np.linalg.det(M))
    if scale == 0:
        raise OrientationError(f"{label}: degenerate DLT (singular 3x3 part)")
    R = nearest_rotation(M / scale)
    centre = -np.linalg.solve(M, P[:, 3])
    return np.concatenate([opk_from_matrix(R), centre])


def _homography_start(X, m, label):
    """Exterior from the plane homography m ~ H (a, b, 1) of coplanar points (>= 4, not collinear)."""
    P0 = X.mean(axis=0)
    _, s, Vt = np.linalg.svd(X - P0, full_matrices=False)
    if s[1] <= 1e-8 * s[0]:
        raise OrientationError(f"{label}: degenerate geometry: the object points are collinear")
    e1, e2 = Vt[0], Vt[1]
    e3 = np.cross(e1, e2)
    plane = np.column_stack([(X - P0) @ e1, (X - P0) @ e2])
    Tq, T2 = hartley(plane, label), hartley(m, label)
    qh, mh = homogeneous(plane) @ Tq.T, homogeneous(m) @ T2.T
    zero = np.zeros_like(qh)
    A = np.vstack([np.hstack([qh, zero, -mh[:, :1] * qh]), np.hstack([zero, qh, -mh[:, 1:2] * qh])])
    H = np.linalg.inv(T2) @ null_vector(A, label, "the plane homography (points collinear?)").reshape(3, 3) @ Tq
    lam = 2.0 / (np.linalg.norm(H[:, 0]) + np.linalg.norm(H[:, 1]))
    if np.median((homogeneous(plane) @ H.T)[:, 2]) * lam > 0:       # camera coordinates need W < 0
        lam = -lam
    r1, r2 = lam * H[:, 0], lam * H[:, 1]
    Rc = nearest_rotation(np.column_stack([r1, r2, np.cross(r1, r2)]))
    R = Rc @ np.vstack([e1, e2, e3])
    centre = P0 - R.T @ (lam * H[:, 2])
    return np.concatenate([opk_from_matrix(R), centre])


def _resection_gauss_newton(ext, X, xy, interior, label, max_iterations, tol):
    """Gauss-Newton on the attitude increment and the camera station (Jacobi-scaled, step halving).

    The attitude is carried as R and corrected by R <- R(dtheta) R0 (any
    attitude, no gimbal lock); the Jacobian is the generated
    ``collinearity_increment``.  Returns (exterior (omega, phi, kappa, Xc,
    Yc, Zc), F, J by (dtheta, station) (2n, 6), R).
    """
    R, C = rotation_opk(*ext[:3]), np.asarray(ext[3:6], dtype=float)
    scale = np.linalg.norm(X - C, axis=1).mean()
    F, J = collinearity_at(R, C, X, xy, interior)
    cost = np.sum(F ** 2)
    for iteration in range(1, max_iterations + 1):
        A = J["exterior_orientation"].reshape(-1, 6)
        N = A.T @ A
        if not (np.isfinite(N).all() and np.isfinite(cost)):
            raise OrientationError(f"{label}: Gauss-Newton diverged at iteration {iteration}")
        cond = float(jacobi_conditions(N))
        if cond > 1e12:
            raise OrientationError(f"{label}: degenerate geometry: the normal matrix of the six exterior "
                                   f"parameters is singular (condition {cond:.3g}; points collinear?)")
        d = np.sqrt(np.diag(N))
        dp = -np.linalg.solve(N / np.outer(d, d), A.T @ F.reshape(-1) / d) / d
        small = max(np.abs(dp[:3]).max(), np.abs(dp[3:]).max() / scale) <= tol
        step = 1.0
        for _ in range(11):
            trial_R, trial_C = apply_rotation_increment(R, step * dp[:3]), C + step * dp[3:]
            F, J = collinearity_at(trial_R, trial_C, X, xy, interior)
            trial_cost = np.sum(F ** 2)
            if small or (np.isfinite(trial_cost) and trial_cost <= cost * (1.0 + 1e-9)):
                break
            step /= 2.0
        else:
            raise OrientationError(f"{label}: Gauss-Newton diverged: no correction reduces the residuals "
                                   f"(iteration {iteration}); give better initial values")
        R, C, cost = trial_R, trial_C, trial_cost
        if small:
            return np.concatenate([opk_from_matrix(R), C]), F, J["exterior_orientation"].reshape(-1, 6), R
    raise OrientationError(f"{label}: Gauss-Newton did not converge in {max_iterations} iterations")


def resection(object_points, photo_coords, interior, initial=None, photo_id=None, sigma=None,
              max_iterations=50, tol=1e-12, return_covariance=False):
    """Space resection: the exterior orientation (6,) of one photo from known points.

    Start: ``initial`` if given (>= 3 points); otherwise the DLT (>= 6 points
    not coplanar) or, when the points are (nearly) coplanar (smallest to
    largest principal spread below 0.05), the plane homography (>= 4 points,
    not collinear).  Then Gauss-Newton on Eq. (26) with the attitude as a
    local increment R <- R(dtheta) R0 (any attitude; the generated
    ``collinearity_increment``).

    ``object_points`` {id: (X, Y, Z)}, ``photo_coords`` {id: (x, y)}: the
    common ids are used.  With ``return_covariance`` returns
    ``(exterior, covariance (6, 6), sigma0)``; the covariance is
    ``sigma0^2 N^-1`` (or ``sigma^2 N^-1`` scaled by sigma0^2 when sigma is
    given: sigma0 is then the unit-weight standard deviation), N of the
    increment and station, propagated to omega, phi, kappa
    (photolib.simultaneous.attitude.opk_jacobian: not finite for omega and kappa at
    gimbal lock).
    """
    label = "resection" + (f" of photo {photo_id!r}" if photo_id is not None else "")
    interior = check_interior(interior, label)
    ids = [i for i in photo_coords if i in object_points]
    needed = 3 if initial is not None else 4
    if len(ids) < needed:
        raise OrientationError(f"{label}: needs at least {needed} points with known coordinates "
                               f"(6 not coplanar, or 4 coplanar, without initial values), got {len(ids)}: {ids}")
    X = _finite(np.array([object_points[i] for i in ids], dtype=float).reshape(-1, 3), f"{label}: object points", ids)
    xy = _finite(np.array([photo_coords[i] for i in ids], dtype=float).reshape(-1, 2),
                 f"{label}: photo coordinates", ids)
    if initial is not None:
        start = _finite(np.asarray(initial, dtype=float).reshape(6), f"{label}: initial")
    else:
        s = np.linalg.svd(X - X.mean(axis=0), compute_uv=False)
        planar = s[2] < 0.05 * s[0]
        if not planar and len(ids) < 6:
            raise OrientationError(f"{label}: the DLT start needs at least 6 points that are not coplanar, "
                                   f"got {len(ids)}; give initial=")
        m = normalized_rays(xy, interior)
        start = _homography_start(X, m, label) if planar else _dlt_start(X, m, label)
    ext, F, A, R = _resection_gauss_newton(start, X, xy, interior, label, max_iterations, tol)
    behind = ~in_front_at(R, ext[3:], X)
    if behind.any():
        raise OrientationError(f"{label}: points behind the camera at the solution: "
                               f"{[ids[i] for i in np.flatnonzero(behind)[:5]]}")
    if not return_covariance:
        return ext
    redundancy = 2 * len(ids) - 6
    weight = 1.0 if sigma is None else 1.0 / sigma ** 2
    sigma0 = float(a_posteriori_sigma0(weight * np.sum(F ** 2), redundancy))
    T = opk_jacobian(R)[0]                     # (dtheta, station) -> (omega, phi, kappa, station)
    with np.errstate(invalid="ignore"):
        covariance = sigma0 ** 2 * T @ np.linalg.inv(weight * A.T @ A) @ T.T
    return ext, covariance, sigma0
