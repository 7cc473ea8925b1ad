"""Model coordinates and the closed forms of the sequential cases: item-aware plane, line, sphere and
circle fits, levelling from the vertical, trace and parallel angles (Eq. (5)-(25)).

The sphere and circle fits (:func:`sphere_fit`, :func:`circle_fit`) are the one checked fit of each shape
of both systems: the bundle's start values (photolib.simultaneous.bundle_terms) are theirs, written as
the shape parameters of Eq. (50) and (53)."""
import math

import numpy as np

from ..leastsquares.dense import _point
from ..model import geometry
from ..model.geometry import PARAMETERS
from ..model.control import ControlError, ControlItem

__all__ = ["model_coordinates", "level_from_vertical", "plane_fit", "line_fit", "sphere_fit",
    "circle_fit"]

UP = np.array([0.0, 0.0, 1.0])


def model_coordinates(model, sigma=None):
    """(lookup, sigma, camera ids) of a StereoModel or a plain mapping id -> (x, y, z).

    ``sigma`` overrides the model's noise sigma; a sigma of 0 or None means
    "unknown" (unit weights, a posteriori standard deviations).
    """
    if hasattr(model, "model_points"):
        cameras = dict(getattr(model, "camera_stations", {}) or {})
        lookup = {**model.model_points, **cameras}
        sigma = getattr(model, "sigma", None) if sigma is None else sigma
    else:
        lookup, cameras = dict(model), {}
    if sigma is not None and not (np.isfinite(sigma) and sigma >= 0):
        raise ControlError(f"model-coordinate sigma must be finite and >= 0, got {sigma}")
    return lookup, (float(sigma) if sigma else None), set(cameras)


def _points(lookup, item, ids=None):
    return np.array([_point(lookup, pid, item) for pid in (item.points if ids is None else ids)])


def require(item, kinds, min_points=None):
    if not isinstance(item, ControlItem):
        raise ControlError(f"expected a ControlItem, got {type(item).__name__}")
    if item.kind not in kinds:
        raise ControlError(f"{item.label}: this case needs an item of kind {' or '.join(kinds)}")
    if min_points and len(item.points) < min_points:
        raise ControlError(f"{item.label}: too few points for this case: needs at least {min_points}, "
                           f"got {len(item.points)}")


def fit_each(items, kinds, min_points, fit, lookup, sigma):
    """(vectors, noise): each item checked (:func:`require`) and fitted by ``fit`` (:func:`plane_fit`
    gives plane normals, :func:`line_fit` line directions) to its model points."""
    vectors, noise = [], []
    for item in items:
        require(item, kinds, min_points)
        vector, error = fit(_points(lookup, item), item, sigma)
        vectors.append(vector)
        noise.append(error)
    return vectors, noise


def _label(item):
    """The words that name ``item`` in an error: a ControlItem's label, or the label itself."""
    return getattr(item, "label", item)


def plane_fit(P, item, sigma=None):
    """Unit normal of the plane through points P (n, 3), and its angular noise (geometry.fit_plane).

    The normal is the smallest singular vector of the centred points (for
    three points the exact plane through them).  Raises ControlError when the
    points are coincident or collinear (within the noise when sigma is known).
    """
    fit = geometry.fit_plane(P)
    sv = fit.singular_values
    tol = max(1e-9 * sv[0], 3.0 * (sigma or 0.0) * math.sqrt(len(P)))
    if sv[0] <= tol:
        raise ControlError(f"{_label(item)}: the points coincide and define no plane")
    if sv[1] <= tol:
        raise ControlError(f"{_label(item)}: the points are collinear and do not define a plane")
    noise = (sigma or 0.0) / sv[1]
    return fit.normal, noise


def line_fit(P, item, sigma=None):
    """Unit direction of the line through points P (n, 3), and its angular noise (geometry.fit_line)."""
    fit = geometry.fit_line(P)
    sv = fit.singular_values
    extent = 1e-12 * np.abs(P).max(initial=0.0)            # round-off, relative: unit-free
    noise = 3.0 * (sigma or 0.0) * math.sqrt(len(P))
    if sv[0] <= max(extent, noise):
        why = "coincide" if sv[0] <= extent else f"are spread less than 3 standard deviations ({sigma:g})"
        raise ControlError(f"{item.label}: the points {why} and do not define a line")
    return fit.direction, (sigma or 0.0) / sv[0]


def sphere_fit(P, item):
    """Centre and radius of the sphere through P (algebraic fit of Eq. (50), geometry.fit_sphere).

    ``item`` (a ControlItem, or its label) is named when the points are fewer than four, coincide or
    lie on a plane.
    """
    P = np.asarray(P, dtype=float)
    if len(P) < 4:
        raise ControlError(f"{_label(item)}: {len(P)} points are too few: a sphere needs at least 4")
    try:
        fit = geometry.fit_sphere(P)
    except geometry.GeometryError as error:
        raise ControlError(f"{_label(item)}: {error}") from None
    return fit.centre, fit.radius


def circle_fit(P, item, sigma=None):
    """Centre, radius and normal of the circle through P (:func:`photolib.model.geometry.fit_circle`).

    The plane fit checks, with the noise ``sigma``, that the points are not
    on a line, and names ``item`` (a ControlItem, or its label) when they are.
    """
    normal, _ = plane_fit(P, item, sigma)
    circle = geometry.fit_circle(P)
    return circle.centre, circle.radius, normal


def level_from_vertical(z_model, up=None):
    """(omega, phi) of R = R_phi R_omega, Eq. (15), whose third row is the vertical z_model.

    The third row r3 = (sin phi, -sin omega cos phi, cos omega cos phi) of
    Eq. (15) is the object Z axis seen in the model; its sense is chosen on
    the side of ``up`` (default the model +z axis).
    """
    z = np.asarray(z_model, float) / np.linalg.norm(z_model)
    if z @ (UP if up is None else np.asarray(up, float)) < 0:
        z = -z
    return math.atan2(-z[1], z[2]), math.asin(float(np.clip(z[0], -1.0, 1.0)))


def trace_angles(u):
    """(alpha, beta) of Eq. (12) from the model normal u = (cos a sin b, -cos a cos b, sin a)."""
    u = u / np.linalg.norm(u)
    alpha, beta = math.asin(float(np.clip(u[2], -1, 1))), math.atan2(u[0], -u[1])
    if not (-math.pi / 2 < beta <= math.pi / 2):      # same rotation as (-alpha, beta -+ pi)
        alpha, beta = -alpha, beta - math.copysign(math.pi, beta)
    return alpha, beta


def parallel_angles(n, axis):
    """(omega, kappa) for XZ or (phi, kappa) for YZ from the model normal n of the plane."""
    n = n / np.linalg.norm(n)
    if axis == "XZ":          # second row of R_kappa R_omega = (-sk, ck cw, ck sw), |omega| <= pi/2
        n = n if n[1] >= 0 else -n
        return math.atan2(n[2], n[1]), math.atan2(-n[0], math.hypot(n[1], n[2]))
    n = n if n[0] >= 0 else -n  # first row of R_kappa R_phi = (ck cp, sk, -ck sp), |phi| <= pi/2
    return math.atan2(-n[2], n[0]), math.atan2(n[1], math.hypot(n[0], n[2]))


def _wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def _check_angle(P, item):
    a, b = P[1] - P[0], P[2] - P[0]
    na, nb = np.linalg.norm(a), np.linalg.norm(b)
    if na == 0 or nb == 0:
        raise ControlError(f"{item.label}: a side of the angle has zero length in the model")
    if np.linalg.norm(np.cross(a, b)) <= 1e-9 * na * nb:
        raise ControlError(f"{item.label}: the model angle is 0 or pi (collinear points): it defines no plane")
