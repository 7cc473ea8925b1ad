"""Closed-form fits of shapes and of the similarity, shared by the sequential and the simultaneous systems.

One implementation of each fit that the library uses for initial values,
checks and comparisons with the truth:

==========================  ===========================================================
:func:`principal_axes`      centroid and principal axes of points (SVD of the centred points)
:func:`fit_plane`           plane: the unit normal is the least principal axis
:func:`fit_line`            line: the unit direction is the main principal axis
:func:`fit_sphere`          algebraic sphere, Eq. (50), by linear least squares
:func:`sphere_radius`       the radius of the (a, b, c, d) of Eq. (50)
:func:`fit_circle`          circle: the plane, then the algebraic circle of Eq. (53) in it
:func:`circle_in_plane`     the algebraic circle of plane coordinates (u, v)
:func:`best_similarity`     X ~ s R x + t of Eq. (1) by least squares (Umeyama 1991)
:func:`umeyama_rotation`    its rotation and scale numerator alone
:func:`error_ellipses`      half axes and orientation of the error ellipses of 2 x 2 covariances
==========================  ===========================================================

The functions take plain arrays (points as rows of an (n, 3) array) and know
nothing of control items: the callers (photolib.sequential,
photolib.simultaneous.bundle_terms, ...) judge degeneracy with their own tolerances
(noise-aware in the sequential system) from the singular values returned,
and name the item in their error messages.  Only :func:`fit_sphere` checks
its points itself (:class:`GeometryError`), where its arithmetic would break
down.
"""
import math
from typing import NamedTuple

import numpy as np

__all__ = ["PARAMETERS", "PARAMETER_SYMBOLS",
    "GeometryError", "PrincipalAxes", "Plane", "Line", "Sphere", "Circle", "Similarity",
    "principal_axes", "fit_plane", "fit_line", "fit_sphere", "sphere_radius", "fit_circle", "circle_in_plane",
    "umeyama_rotation", "best_similarity", "confidence_radius", "error_ellipses"]

#: The seven parameters of the similarity X = s R(omega, phi, kappa) x + C of Eq. (1), in this order everywhere.
PARAMETERS = ("s", "omega", "phi", "kappa", "Cx", "Cy", "Cz")
#: Their symbols for figure labels, in the same order.
PARAMETER_SYMBOLS = ("s", "ω", "φ", "κ", "Cx", "Cy", "Cz")


class GeometryError(ValueError):
    """The points do not define the shape asked for (the caller adds which item)."""


class PrincipalAxes(NamedTuple):
    """Centroid (3,), singular values (descending, min(n, 3)) and unit axes (3, 3), main axis first (rows)."""
    centroid: np.ndarray
    singular_values: np.ndarray
    axes: np.ndarray


class Plane(NamedTuple):
    """Least-squares plane: a point on it, the unit normal, two in-plane unit axes (2, 3), the singular values."""
    centroid: np.ndarray
    normal: np.ndarray
    in_plane: np.ndarray
    singular_values: np.ndarray


class Line(NamedTuple):
    """Least-squares line: a point on it, the unit direction, the singular values."""
    centroid: np.ndarray
    direction: np.ndarray
    singular_values: np.ndarray


class Sphere(NamedTuple):
    """Centre (3,), radius and the (a, b, c, d) of Eq. (50): X^2 + Y^2 + Z^2 = 2aX + 2bY + 2cZ + d."""
    centre: np.ndarray
    radius: float
    coefficients: np.ndarray


class Circle(NamedTuple):
    """Centre (3,), radius, unit normal of its plane and the singular values of the centred points."""
    centre: np.ndarray
    radius: float
    normal: np.ndarray
    singular_values: np.ndarray


class Similarity(NamedTuple):
    """X = s R x + t of Eq. (1); :meth:`apply` takes points as the rows of an (n, 3) array."""
    scale: float
    rotation: np.ndarray
    translation: np.ndarray

    def apply(self, x):
        return self.scale * np.asarray(x, dtype=float) @ self.rotation.T + self.translation


# --------------------------------------------------------------------------- planes and lines

def principal_axes(points):
    """Centroid and principal axes of points (n, 3): the SVD of the centred points.

    The rows of ``axes`` (V^T) are the main direction, the second one and the
    normal (smallest spread); ``singular_values`` measure the spread along
    them (sqrt of the sums of squares).  For three points the normal is that
    of the exact plane through them.
    """
    P = np.asarray(points, dtype=float)
    centroid = P.mean(axis=0)
    _, singular_values, axes = np.linalg.svd(P - centroid)
    return PrincipalAxes(centroid, singular_values, axes)


def fit_plane(points):
    """The least-squares plane through points (n, 3): its unit normal is the least principal axis.

    Degenerate (coincident or collinear points) when ``singular_values[1]``
    is not clearly above zero: the caller decides with its tolerance.
    """
    centroid, singular_values, axes = principal_axes(points)
    return Plane(centroid, axes[2], axes[:2], singular_values)


def fit_line(points):
    """The least-squares line through points (n, 3): its unit direction is the main principal axis.

    Degenerate (coincident points) when ``singular_values[0]`` is not clearly
    above zero.
    """
    centroid, singular_values, axes = principal_axes(points)
    return Line(centroid, axes[0], singular_values)


# --------------------------------------------------------------------------- spheres and circles

def fit_sphere(points, normalise=True):
    """The sphere through points (n, 3) by the linear least squares of Eq. (50).

    X^2 + Y^2 + Z^2 = 2aX + 2bY + 2cZ + d is linear in (a, b, c, d); the
    centre is (a, b, c) and the radius sqrt(d + a^2 + b^2 + c^2).
    ``normalise=True`` solves it in coordinates centred on the centroid and
    scaled to unit size (better conditioned) and raises GeometryError when the
    points coincide or lie on a plane; ``normalise=False`` solves it in the
    given coordinates, without checks (the caller's), and ``coefficients`` is
    then the least-squares solution itself.  Both are the same sphere up to
    rounding (the algebraic fit does not depend on the origin or the unit).
    """
    P = np.asarray(points, dtype=float)
    if normalise:
        origin, size = P.mean(axis=0), np.abs(P - P.mean(axis=0)).max()
        if size == 0:
            raise GeometryError("the points coincide and define no sphere")
        Q = (P - origin) / size
    else:
        Q = P
    D = np.column_stack([2 * Q, np.ones(len(Q))])
    if normalise:
        sv = np.linalg.svd(D, compute_uv=False)
        if sv[-1] <= 1e-9 * sv[0]:
            raise GeometryError("the points lie on a plane and define no sphere")
    abcd = np.linalg.lstsq(D, (Q * Q).sum(axis=1), rcond=None)[0]
    radius = sphere_radius(abcd)
    if not normalise:
        return Sphere(abcd[:3].copy(), radius, abcd)
    centre, radius = origin + size * abcd[:3], size * radius
    return Sphere(centre, radius, np.r_[centre, radius ** 2 - centre @ centre])


def sphere_radius(abcd):
    """sqrt(d + a^2 + b^2 + c^2): the radius of X^2 + Y^2 + Z^2 = 2aX + 2bY + 2cZ + d, Eq. (50) (0 if imaginary)."""
    abcd = np.asarray(abcd, dtype=float)
    return math.sqrt(max(abcd[3] + abcd[:3] @ abcd[:3], 0.0))


def circle_in_plane(uv):
    """(u0, v0, e) of the algebraic circle u^2 + v^2 = 2 u0 u + 2 v0 v + e of plane coordinates uv (n, 2).

    Linear least squares (Eq. (53) written in the circle's plane); the
    centre is (u0, v0) and the radius sqrt(e + u0^2 + v0^2).
    """
    D = np.column_stack([2 * uv, np.ones(len(uv))])
    return np.linalg.lstsq(D, (uv * uv).sum(axis=1), rcond=None)[0]


def fit_circle(points):
    """The circle through points (n, 3): the least-squares plane, then the algebraic circle in it.

    The plane coordinates are along the first two principal axes
    (:func:`principal_axes`); the circle's normal is the third.  Degenerate
    (collinear points) when ``singular_values[1]`` is not clearly above zero.
    """
    P = np.asarray(points, dtype=float)
    centroid, singular_values, axes = principal_axes(P)
    uv = (P - centroid) @ axes[:2].T
    u0, v0, e = circle_in_plane(uv)
    return Circle(centroid + u0 * axes[0] + v0 * axes[1], math.sqrt(max(e + u0 ** 2 + v0 ** 2, 0.0)),
                  axes[2], singular_values)


# --------------------------------------------------------------------------- similarity

def umeyama_rotation(x, X):
    """(R, tr(S D), mx, mX): the rotation taking x - mx (n, 3) closest to X - mX (Umeyama 1991).

    U S V^T = (X - mX)^T (x - mx) (SVD of the cross-covariance),
    D = diag(1, 1, det(U V^T)) (a rotation, never a reflection) and
    R = U D V^T; tr(S D) / sum |x_i - mx|^2 is the best scale.  mx, mX are
    the centroids.
    """
    mx, mX = x.mean(axis=0), X.mean(axis=0)
    U, S, Vt = np.linalg.svd((X - mX).T @ (x - mx))
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt))])
    return U @ D @ Vt, np.trace(np.diag(S) @ D), mx, mX


def best_similarity(x, X, scale=True):
    """The similarity X ~ s R x + t (Eq. (1)) taking points x (n, 3) closest to X, n >= 3 not collinear.

    Least squares over all points, sum |X_i - (s R x_i + t)|^2 minimal, in
    closed form (:func:`umeyama_rotation`); ``scale=False`` gives the rigid
    motion (s = 1).  Returns a :class:`Similarity`.
    """
    x, X = np.asarray(x, dtype=float), np.asarray(X, dtype=float)
    if x.shape != X.shape or x.ndim != 2 or x.shape[1] != 3 or len(x) < 3:
        raise GeometryError(f"best_similarity: needs two (n, 3) arrays of the same shape, n >= 3; "
                            f"got {x.shape}, {X.shape}")
    if not (np.isfinite(x).all() and np.isfinite(X).all()):
        raise GeometryError("best_similarity: the points have non-finite coordinates")
    R, trace, mx, mX = umeyama_rotation(x, X)
    s = float(trace / np.sum((x - mx) ** 2)) if scale else 1.0
    return Similarity(s, R, mX - s * mx @ R.T)


def onto_sphere(points, centre, radius):
    """The points (n, 3) moved radially onto the sphere (centre, radius): the nearest points on it."""
    P = np.asarray(points, dtype=float)
    ray = P - centre
    length = np.linalg.norm(ray, axis=1, keepdims=True)
    return np.where(length > 0, centre + radius * ray / np.where(length > 0, length, 1.0), P)


def onto_circle(points, centre, radius, normal):
    """The points (n, 3) moved onto the circle (centre, radius, unit normal of its plane): into its
    plane along the normal, then radially onto the circle (the nearest points on it)."""
    P = np.asarray(points, dtype=float)
    in_plane = P - np.outer((P - centre) @ normal, normal)
    return onto_sphere(in_plane, centre, radius)


def confidence_radius(confidence=0.95):
    """k = sqrt(-2 ln(1 - confidence)): the 2-D chi-square radius of a ``confidence`` error ellipse."""
    return np.sqrt(-2.0 * np.log(1.0 - confidence))


def error_ellipses(covariances):
    """(half axes (M, 2), angles (M,)) of the standard error ellipses of (M, 2, 2) covariances.

    The half axes are the square roots of the eigenvalues (minor, major;
    negative round-off clipped to 0); the angle (degrees) is that of the
    major axis from the first coordinate axis.  Multiply the half axes by
    :func:`confidence_radius` for a confidence region.
    """
    lam, vec = np.linalg.eigh(np.asarray(covariances, dtype=float).reshape(-1, 2, 2))
    return np.sqrt(np.maximum(lam, 0.0)), np.degrees(np.arctan2(vec[:, 1, 1], vec[:, 0, 1]))
