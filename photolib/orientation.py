"""Initial approximations for the bundle: projection, relative orientation,
resection and intersection, all on the collinearity condition, Eq. (26).

Conventions (from the generated code, ``photolib.generated.collinearity``):

* ``exterior_orientation`` = (omega, phi, kappa, Xc, Yc, Zc); the camera
  coordinates of an object point X are ``[U V W] = R (X - Xc)`` with
  ``R = R_kappa R_phi R_omega`` (:func:`photolib.rotation.rotation_opk`).
* The generated misclosure is ``F = x - x0 + f U/W`` (and likewise y), i.e.
  observed minus computed photo coordinates; the computed (projected) photo
  coordinates are therefore ``-F`` evaluated with photo_coordinates = 0:
  ``x = x0 - f U/W``, ``y = y0 - f V/W``.
* The camera looks along its **-z axis**: a point in front of the camera has
  ``W < 0`` (for f > 0).  Then ``x - x0 = f U/|W|``: the photo x and y axes
  are parallel to the camera's U and V axes (a positive, not mirrored image).
* The normalised image ray of a photo point is ``m = (u, v, 1)`` with
  ``u = -(x - x0)/f``, ``v = -(y - y0)/f``; the camera coordinates of the
  object point are ``W m`` (W < 0 in front).
* Photo coordinates, f, x0, y0 in metres; angles in radians.

Every derivative used here comes from the generated Jacobians
``J['exterior_orientation']`` (2x6) and ``J['object_point']`` (2x3); the
linear starting values (eight-point essential matrix, DLT, plane homography,
linear ray intersection) need none.  The iterations are Gauss-Newton on
Eq. (26) (a correction that increases the residuals is halved), judged on
the size of the corrections.

Functions: :func:`project`, :func:`in_front`, :func:`relative_orientation`
(the paper's stereo model: left photo fixed, base of unit length),
:func:`resection`, :func:`intersection`, :func:`intersect_points`.
Every failure raises :class:`OrientationError` (a ValueError) naming the
pair, photo or point and what is wrong.
"""
from dataclasses import dataclass, field

import numpy as np

from .attitude import collinearity_at, opk_jacobian
from .generated.collinearity import collinearity
from .rotation import apply_rotation_increment, opk_from_matrix, rotation_opk

__all__ = [
    "OrientationError", "RelativeOrientation", "project", "camera_coordinates",
    "in_front", "rotation_matrices", "relative_orientation", "resection",
    "intersection", "intersect_points",
]


class OrientationError(ValueError):
    """An orientation that cannot be computed; the message says which and why."""


# ----------------------------------------------------------------------------
# projection and the sign convention

def project(exterior, interior, object_points):
    """Photo coordinates (M, 2) of object points (M, 3) on one photo, Eq. (26).

    ``x = x0 - f U/W``: minus the generated misclosure at photo_coordinates = 0.
    ``exterior`` (6,) or (M, 6) and ``interior`` (3,) or (M, 3) broadcast.
    """
    F, _ = collinearity(exterior, object_points, np.zeros(2), interior)
    return -F


def rotation_matrices(exteriors):
    """R = R_kappa R_phi R_omega for each row of ``exteriors`` (K, >=3) -> (K, 3, 3)."""
    exteriors = np.atleast_2d(np.asarray(exteriors, dtype=float))
    return np.array([rotation_opk(*e[:3]) for e in exteriors]).reshape(-1, 3, 3)


def camera_coordinates(exterior, object_points):
    """[U V W] = R (X - Xc) of object points (M, 3) for one exterior (6,)."""
    exterior = np.asarray(exterior, dtype=float)
    points = np.asarray(object_points, dtype=float)
    return (points - exterior[3:6]) @ rotation_opk(*exterior[:3]).T


def in_front(exterior, object_points):
    """Boolean array: True where a point is in front of the camera (W < 0)."""
    return camera_coordinates(exterior, object_points)[..., 2] < 0.0


def in_front_at(rotation, station, object_points):
    """:func:`in_front` for a camera given by its rotation matrix R and station."""
    return (np.asarray(object_points, dtype=float) - station) @ np.asarray(rotation)[2] < 0.0


# ----------------------------------------------------------------------------
# small numerical helpers (no derivatives)

def _normalized_rays(xy, interior):
    """(u, v) with camera coordinates W (u, v, 1) of the imaged point."""
    f, x0, y0 = interior
    return np.column_stack([-(xy[:, 0] - x0) / f, -(xy[:, 1] - y0) / f])


def _hartley(points, label):
    """Similarity T (d+1, d+1) moving points (n, d) to centroid 0, mean distance sqrt(d)."""
    d = points.shape[1]
    centroid = points.mean(axis=0)
    spread = np.linalg.norm(points - centroid, axis=1).mean()
    if not spread > 0:
        raise OrientationError(f"{label}: all points coincide")
    s = np.sqrt(d) / spread
    T = np.eye(d + 1)
    T[:d, :d] *= s
    T[:d, d] = -s * centroid
    return T


def _homogeneous(points):
    return np.column_stack([points, np.ones(len(points))])


def _nearest_rotation(M):
    U, _, Vt = np.linalg.svd(M)
    return U @ np.diag([1.0, 1.0, np.linalg.det(U @ Vt)]) @ Vt


def _null_vector(A, label, what, tol=1e-10):
    """Unit null vector of A; OrientationError when the null space is not one-dimensional.

    Degenerate when the second smallest singular value is below tol times the
    largest, or (with redundant equations) below twice the smallest: then the
    data fit a two-dimensional family as well as one solution.
    """
    if A.shape[0] < A.shape[1]:                       # fewer equations than unknowns: pad with zero rows
        A = np.vstack([A, np.zeros((A.shape[1] - A.shape[0], A.shape[1]))])
    _, s, Vt = np.linalg.svd(A, full_matrices=False)
    if s[-2] <= tol * s[0] or s[-2] < 2.0 * s[-1]:
        raise OrientationError(
            f"{label}: degenerate geometry: the linear system for {what} is ill-conditioned "
            f"(singular values {s[-2]:.3g} and {s[-1]:.3g} of {s[0]:.3g})")
    return Vt[-1]


def _sum_by(index, values, n):
    """Sum rows of values (N, ...) into n bins by index (N,) -> (n, ...)."""
    flat = values.reshape(len(values), int(np.prod(values.shape[1:])))
    out = np.empty((n, flat.shape[1]))
    for c in range(flat.shape[1]):
        out[:, c] = np.bincount(index, weights=flat[:, c], minlength=n)
    return out.reshape((n,) + values.shape[1:])


def _scaled_conditions(N):
    """Condition numbers of symmetric matrices N (..., k, k) after Jacobi scaling
    (inf where not positive definite)."""
    d = np.sqrt(np.clip(np.einsum("...ii->...i", N), 0.0, None))
    ok = np.all(d > 0, axis=-1)
    safe = np.where(d > 0, d, 1.0)
    eig = np.linalg.eigvalsh(N / (safe[..., :, None] * safe[..., None, :]))
    with np.errstate(divide="ignore"):
        cond = np.where(eig[..., 0] > 0, eig[..., -1] / np.where(eig[..., 0] > 0, eig[..., 0], 1.0), np.inf)
    return np.where(ok, cond, np.inf)


def _scaled_condition(N):
    """Condition number of one symmetric matrix N after Jacobi scaling."""
    return float(_scaled_conditions(N))


def _finite(array, label, ids=None):
    array = np.asarray(array, dtype=float)
    bad = ~np.isfinite(array.reshape(len(array), -1)).all(axis=1) if array.ndim else ~np.isfinite([array])
    if bad.any():
        where = [ids[i] for i in np.flatnonzero(bad)[:5]] if ids is not None else np.flatnonzero(bad)[:5].tolist()
        raise OrientationError(f"{label}: NaN or infinite values at {where}")
    return array


def _check_interior(interior, label):
    interior = np.asarray(interior, dtype=float)
    if interior.shape != (3,) or not np.isfinite(interior).all() or not interior[0] > 0:
        raise OrientationError(f"{label}: interior orientation (f, x0, y0) must be 3 finite numbers "
                               f"with f > 0, got {interior}")
    return interior


# ----------------------------------------------------------------------------
# intersection

def _ray_directions(R, interiors, xy):
    """Unit object-space directions (N, 3) of the rays: R^T (x - x0, y - y0, -f)."""
    d = np.column_stack([xy[:, 0] - interiors[:, 1], xy[:, 1] - interiors[:, 2], -interiors[:, 0]])
    u = np.einsum("nji,nj->ni", R, d)
    return u / np.linalg.norm(u, axis=1, keepdims=True)


def _linear_intersection(R, C, interiors, point_index, xy, n_points):
    """Least-squares intersection of rays: sum (I - u u^T)(X - C) = 0.

    Returns the points (P, 3) and the intersection angle (P,) of each from the
    eigenvalues of the summed matrix, 2 arcsin sqrt(lambda_min / lambda_max)
    (exact for two rays; NaN points where the matrix is singular).
    """
    u = _ray_directions(R, interiors, xy)
    A = np.eye(3) - u[:, :, None] * u[:, None, :]
    b = np.einsum("nij,nj->ni", A, C)
    A_sum, b_sum = _sum_by(point_index, A, n_points), _sum_by(point_index, b, n_points)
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
    X, angle = _linear_intersection(obs_R, obs_C, obs_int, point_index, xy, n_points)
    parallel = (angle < min_angle) & ~bad
    if parallel.any():
        reasons[f"near-parallel rays (intersection angle below {min_angle:g} rad)"] = np.flatnonzero(parallel)
        bad |= parallel
    good = ~bad[point_index]
    g_point, g_xy, g_int, g_C = point_index[good], xy[good], obs_int[good], obs_C[good]
    g_ext = exteriors[photo_index[good]]
    X[bad] = 0.0
    mean_station = _sum_by(g_point, g_C, n_points) / np.maximum(rays, 1)[:, None]
    step_tol = tol * np.maximum(np.linalg.norm(X - mean_station, axis=1), 1.0)
    active = ~bad
    for _ in range(max_iterations):
        F, J = collinearity(g_ext, X[g_point], g_xy, g_int)
        B = J["object_point"]
        N = _sum_by(g_point, np.einsum("nri,nrj->nij", B, B), n_points)
        g = _sum_by(g_point, np.einsum("nri,nr->ni", B, F), n_points)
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


# ----------------------------------------------------------------------------
# relative orientation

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
    the attitude increment (photolib.attitude.opk_jacobian; not finite for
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
    Tl, Tr = _hartley(ml, label), _hartley(mr, label)
    ql, qr = _homogeneous(ml) @ Tl.T, _homogeneous(mr) @ Tr.T
    A = (qr[:, :, None] * ql[:, None, :]).reshape(len(ql), 9)
    E = Tr.T @ _null_vector(A, label, "the essential matrix (eight-point algorithm: points coplanar "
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
    X, _ = _linear_intersection(R[photo], exteriors[photo, 3:6], interiors, point, np.vstack([xl, xr]), n)
    return X


def _relative_starts(xl, xr, interior_left, interior_right, label):
    """The four candidate starts (exterior_right, model points), most points in front first."""
    U, Vt = _eight_point(_normalized_rays(xl, interior_left), _normalized_rays(xr, interior_right), label)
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
    interior_left = _check_interior(interior_left, f"{label}: left photo")
    interior_right = _check_interior(interior_right, f"{label}: right photo")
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
    sigma0 = float(np.sqrt(vtpv / redundancy)) if redundancy > 0 else float("nan")
    T = np.zeros((6, 5))                       # (dtheta, tangent 1, 2) -> exterior_right
    T[:3, :3] = opk_jacobian(R)[0, :3, :3]     # not finite for omega, kappa at gimbal lock
    T[3:, 3:] = _tangent_basis(ext[3:])
    with np.errstate(invalid="ignore"):
        covariance = sigma0 ** 2 * T @ np.linalg.inv(weight * S) @ T.T
    return RelativeOrientation(
        exterior_left=np.zeros(6), exterior_right=ext,
        model_points={i: X[k].copy() for k, i in enumerate(ids)},
        residuals=np.hstack([F_l, F_r]), sigma0=sigma0, point_ids=ids,
        redundancy=redundancy, iterations=iterations, condition=_scaled_condition(S), covariance=covariance,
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
    cond_j = _scaled_conditions(system["N_jj"])
    if np.any(cond_j > 1e14):
        raise OrientationError(f"{label}: degenerate geometry: no parallax (parallel rays) at points "
                               f"{[ids[i] for i in np.flatnonzero(cond_j > 1e14)[:5]]}")
    _, _, S = _relative_step(system)
    cond = _scaled_condition(S)
    if cond > 1e12:
        raise OrientationError(f"{label}: degenerate geometry: the reduced normal matrix of the five "
                               f"orientation parameters is singular (condition {cond:.3g})")


# ----------------------------------------------------------------------------
# resection

def _dlt_start(X, m, label):
    """Exterior from the direct linear transformation m ~ P (X, 1) (>= 6 points, not coplanar)."""
    T3, T2 = _hartley(X, label), _hartley(m, label)
    Xh, mh = _homogeneous(X) @ T3.T, _homogeneous(m) @ T2.T
    zero = np.zeros_like(Xh)
    A = np.vstack([np.hstack([Xh, zero, -mh[:, :1] * Xh]), np.hstack([zero, Xh, -mh[:, 1:2] * Xh])])
    P = np.linalg.inv(T2) @ _null_vector(A, label, "the DLT (points coplanar?)").reshape(3, 4) @ T3
    M = P[:, :3]
    scale = np.cbrt(np.linalg.det(M))
    if scale == 0:
        raise OrientationError(f"{label}: degenerate DLT (singular 3x3 part)")
    R = _nearest_rotation(M / scale)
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
    Tq, T2 = _hartley(plane, label), _hartley(m, label)
    qh, mh = _homogeneous(plane) @ Tq.T, _homogeneous(m) @ T2.T
    zero = np.zeros_like(qh)
    A = np.vstack([np.hstack([qh, zero, -mh[:, :1] * qh]), np.hstack([zero, qh, -mh[:, 1:2] * qh])])
    H = np.linalg.inv(T2) @ _null_vector(A, label, "the plane homography (points collinear?)").reshape(3, 3) @ Tq
    lam = 2.0 / (np.linalg.norm(H[:, 0]) + np.linalg.norm(H[:, 1]))
    if np.median((_homogeneous(plane) @ H.T)[:, 2]) * lam > 0:       # camera coordinates need W < 0
        lam = -lam
    r1, r2 = lam * H[:, 0], lam * H[:, 1]
    Rc = _nearest_rotation(np.column_stack([r1, r2, np.cross(r1, r2)]))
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
        cond = _scaled_condition(N)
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
    (photolib.attitude.opk_jacobian: not finite for omega and kappa at
    gimbal lock).
    """
    label = "resection" + (f" of photo {photo_id!r}" if photo_id is not None else "")
    interior = _check_interior(interior, label)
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
        m = _normalized_rays(xy, interior)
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
    sigma0 = float(np.sqrt(weight * np.sum(F ** 2) / redundancy)) if redundancy > 0 else float("nan")
    T = opk_jacobian(R)[0]                     # (dtheta, station) -> (omega, phi, kappa, station)
    with np.errstate(invalid="ignore"):
        covariance = sigma0 ** 2 * T @ np.linalg.inv(weight * A.T @ A) @ T.T
    return ext, covariance, sigma0
