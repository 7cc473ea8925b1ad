"""Initial approximations for the bundle: projection, relative orientation,
resection and intersection, all on the collinearity condition, Eq. (26).

Conventions (from the generated code, ``photolib.generated.collinearity``):

* ``exterior_orientation`` = (omega, phi, kappa, Xc, Yc, Zc); the camera
  coordinates of an object point X are ``[U V W] = R (X - Xc)`` with
  ``R = R_kappa R_phi R_omega`` (:func:`photolib.model.rotation.rotation_opk`).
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
import numpy as np

from ..generated.collinearity import collinearity
from ..model.rotation import rotation_opk

__all__ = ["OrientationError", "project", "camera_coordinates", "in_front", "rotation_matrices"]


class OrientationError(ValueError):
    """An orientation that cannot be computed; the message says which and why."""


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


def normalized_rays(xy, interior):
    """(u, v) with camera coordinates W (u, v, 1) of the imaged point."""
    f, x0, y0 = interior
    return np.column_stack([-(xy[:, 0] - x0) / f, -(xy[:, 1] - y0) / f])


def hartley(points, label):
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


def homogeneous(points):
    return np.column_stack([points, np.ones(len(points))])


def nearest_rotation(M):
    U, _, Vt = np.linalg.svd(M)
    return U @ np.diag([1.0, 1.0, np.linalg.det(U @ Vt)]) @ Vt


def null_vector(A, label, what, tol=1e-10):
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


def sum_by(index, values, n):
    """Sum rows of values (N, ...) into n bins by index (N,) -> (n, ...)."""
    flat = values.reshape(len(values), int(np.prod(values.shape[1:])))
    out = np.empty((n, flat.shape[1]))
    for c in range(flat.shape[1]):
        out[:, c] = np.bincount(index, weights=flat[:, c], minlength=n)
    return out.reshape((n,) + values.shape[1:])


def _finite(array, label, ids=None):
    array = np.asarray(array, dtype=float)
    bad = ~np.isfinite(array.reshape(len(array), -1)).all(axis=1) if array.ndim else ~np.isfinite([array])
    if bad.any():
        where = [ids[i] for i in np.flatnonzero(bad)[:5]] if ids is not None else np.flatnonzero(bad)[:5].tolist()
        raise OrientationError(f"{label}: NaN or infinite values at {where}")
    return array


def check_interior(interior, label):
    interior = np.asarray(interior, dtype=float)
    if interior.shape != (3,) or not np.isfinite(interior).all() or not interior[0] > 0:
        raise OrientationError(f"{label}: interior orientation (f, x0, y0) must be 3 finite numbers "
                               f"with f > 0, got {interior}")
    return interior


def ray_directions(R, interiors, xy):
    """Unit object-space directions (N, 3) of the rays: R^T (x - x0, y - y0, -f)."""
    d = np.column_stack([xy[:, 0] - interiors[:, 1], xy[:, 1] - interiors[:, 2], -interiors[:, 0]])
    u = np.einsum("nji,nj->ni", R, d)
    return u / np.linalg.norm(u, axis=1, keepdims=True)
