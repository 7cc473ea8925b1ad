"""Intersection of object points from oriented photos (the rays of Eq. (26)), linear then
Gauss-Newton."""
import numpy as np

from ..generated.collinearity import collinearity
from .rays import OrientationError, _finite, ray_directions, rotation_matrices, sum_by

__all__ = ["intersection", "intersect_points"]


def linear_intersection(R, C, interiors, point_index, xy, n_points):
    """Least-squares intersection of rays: sum (I - u u^T)(X - C) = 0.

    Returns the points (P, 3) and the intersection angle (P,) of each from the
    eigenvalues of the summed matrix, 2 arcsin sqrt(lambda_min / lambda_max)
    (exact for two rays; NaN points where the matrix is singular).
    """
    u = ray_directions(R, interiors, xy)
    A = np.eye(3) - u[:, :, None] * u[:, None, :]
    b = np.einsum("nij,nj->ni", A, C)
    A_sum, b_sum = sum_by(point_index, A, n_points), sum_by(point_index, b, n_points)
    eig = np.linalg.eigvalsh(A_sum)
    angle = 2.0 * np.sqrt(np.clip(eig[:, 0], 0.0, None) / np.maximum(eig[:, 2], 1e-300))
    angle = np.arcsin(np.clip(angle / 2.0, 0.0, 1.0)) * 2.0
    ok = angle > 0
    X = np.full((n_points, 3), np.nan)
    X[ok] = np.linalg.solve(A_sum[ok], b_sum[ok][..., None])[..., 0]
    return X, angle


def intersect_points(exteriors, interiors, photo_index, point_index, xy, n_points=None,
                     point_ids=None, min_angle=1e-5, max_iterations=20, tol=1e-12, on_bad="raise"):
    """Space intersection of many points at once: linear rays, then Gauss-Newton.

    Parameters
    ----------
    exteriors : (K, 6) exterior orientations of the photos.
    interiors : (K, 3) or (3,) interior orientations (f, x0, y0).
    photo_index, point_index : (N,) int, photo and point of each observation.
    xy : (N, 2) observed photo coordinates.
    n_points : number of points P (default max(point_index) + 1).
    point_ids : optional names of the P points for error messages.
    min_angle : rays meeting at less than this angle (rad) are "parallel".
    on_bad : "raise" (OrientationError naming the points) or "nan" (set them NaN).

    Returns
    -------
    (P, 3) object points.  Each point is the least-squares intersection of its
    rays (batched 3x3 normal equations of the generated ``J['object_point']``).
    """
    exteriors = np.atleast_2d(np.asarray(exteriors, dtype=float))
    interiors = np.broadcast_to(np.asarray(interiors, dtype=float), (len(exteriors), 3))
    photo_index = np.asarray(photo_index, dtype=int)
    point_index = np.asarray(point_index, dtype=int)
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    label = "intersection"
    if not (len(photo_index) == len(point_index) == len(xy)):
        raise OrientationError(f"{label}: photo_index, point_index and xy have lengths "
                               f"{len(photo_index)}, {len(point_index)}, {len(xy)}")
    if n_points is None:
        if len(point_index) == 0:
            raise OrientationError(f"{label}: no observations")
        n_points = int(point_index.max()) + 1
    n_points = int(n_points)
    if len(point_index) and (point_index.min() < 0 or point_index.max() >= n_points):
        raise OrientationError(f"{label}: point_index outside 0..{n_points - 1}")
    if len(photo_index) and (photo_index.min() < 0 or photo_index.max() >= len(exteriors)):
        raise OrientationError(f"{label}: photo_index outside 0..{len(exteriors) - 1}")
    names = list(point_ids) if point_ids is not None else list(range(n_points))
    _finite(exteriors, f"{label}: exterior orientations")
    _finite(interiors, f"{label}: interior orientations")
    bad_xy = ~np.isfinite(xy).all(axis=1)
    bad = np.zeros(n_points, dtype=bool)
    reasons = {}
    if bad_xy.any():
        bad[np.unique(point_index[bad_xy])] = True
        reasons["NaN or infinite photo coordinates"] = np.unique(point_index[bad_xy])
        keep = ~bad[point_index]
        photo_index, point_index, xy = photo_index[keep], point_index[keep], xy[keep]
    rays = np.bincount(point_index, minlength=n_points)
    few = (rays < 2) & ~bad
    if few.any():
        reasons["fewer than 2 rays"] = np.flatnonzero(few)
        bad |= few
    R = rotation_matrices(exteriors)
    obs_R, obs_C, obs_int = R[photo_index], exteriors[photo_index, 3:6], interiors[photo_index]
    X, angle = linear_intersection(obs_R, obs_C, obs_int, point_index, xy, n_points)
    parallel = (angle < min_angle) & ~bad
    if parallel.any():
        reasons[f"near-parallel rays (intersection angle below {min_angle:g} rad)"] = np.flatnonzero(parallel)
        bad |= parallel
    good = ~bad[point_index]
    g_point, g_xy, g_int, g_C = point_index[good], xy[good], obs_int[good], obs_C[good]
    g_ext = exteriors[photo_index[good]]
    X[bad] = 0.0
    mean_station = sum_by(g_point, g_C, n_points) / np.maximum(rays, 1)[:, None]
    step_tol = tol * np.maximum(np.linalg.norm(X - mean_station, axis=1), 1.0)
    active = ~bad
    for _ in range(max_iterations):
        F, J = collinearity(g_ext, X[g_point], g_xy, g_int)
        B = J["object_point"]
        N = sum_by(g_point, np.einsum("nri,nrj->nij", B, B), n_points)
        g = sum_by(g_point, np.einsum("nri,nr->ni", B, F), n_points)
        N[~active] = np.eye(3)
        g[~active] = 0.0
        dX = -np.linalg.solve(N, g[..., None])[..., 0]
        X += dX
        active &= ~(np.abs(dX).max(axis=1) <= step_tol)          # converged points stay put
        if not active.any():
            break
    if active.any():
        reasons[f"Gauss-Newton did not converge in {max_iterations} iterations"] = np.flatnonzero(active)
        bad |= active
    W = np.einsum("nj,nj->n", obs_R[:, 2], X[point_index] - obs_C)
    behind = np.zeros(n_points, dtype=bool)
    behind[point_index[W >= 0]] = True
    behind &= ~bad
    if behind.any():
        reasons["intersects behind a camera"] = np.flatnonzero(behind)
        bad |= behind
    if bad.any():
        if on_bad == "raise":
            text = "; ".join(f"{why}: {[names[i] for i in idx[:5]]}"
                             + (f" and {len(idx) - 5} more" if len(idx) > 5 else "")
                             for why, idx in reasons.items())
            raise OrientationError(f"{label}: {text}")
        X[bad] = np.nan
    return X


def intersection(exteriors, coords, interiors, point_id=None, min_angle=1e-5):
    """Space intersection of one point from two or more rays -> (3,).

    ``exteriors`` [(6,)], ``coords`` [(2,)] photo coordinates, ``interiors``
    [(3,)] (or one (3,) for all).  Linear least squares of the rays, then
    Gauss-Newton on Eq. (26).  OrientationError for fewer than 2 rays,
    near-parallel rays, NaN or a point behind a camera (named by point_id).
    """
    exteriors = np.asarray(exteriors, dtype=float).reshape(-1, 6)
    coords = np.asarray(coords, dtype=float).reshape(-1, 2)
    name = "point" if point_id is None else f"point {point_id!r}"
    if len(exteriors) != len(coords):
        raise OrientationError(f"intersection of {name}: {len(exteriors)} exteriors but "
                               f"{len(coords)} photo coordinates")
    if len(coords) < 2:
        raise OrientationError(f"intersection of {name}: needs at least 2 rays, got {len(coords)}")
    interiors = np.asarray(interiors, dtype=float)
    interiors = np.broadcast_to(interiors, (len(exteriors), 3)) if interiors.ndim == 1 else interiors.reshape(-1, 3)
    k = len(exteriors)
    try:
        return intersect_points(exteriors, interiors, np.arange(k), np.zeros(k, dtype=int), coords,
                                n_points=1, point_ids=[point_id if point_id is not None else "point"],
                                min_angle=min_angle)[0]
    except OrientationError as error:
        raise OrientationError(str(error).replace("intersection:", f"intersection of {name}:", 1)) from None
