"""Closed-form starts of the general absolute orientation: item validation, the similarity from
control points, the levelling and azimuth from the control (Eq. (1)-(25) in closed form)."""
import math

import numpy as np

from ..model.control import ControlError, ControlItem
from ..model.geometry import umeyama_rotation
from ..model.rotation import opk_from_matrix, rotation_kappa, rotation_omega, rotation_opk, rotation_phi
from .closed_forms import (_check_angle, circle_fit, level_from_vertical, line_fit, plane_fit, _points,
                           sphere_fit, _wrap)

__all__ = ["initial_orientation", "similarity_from_points", "validate_items"]


def validate_items(lookup, items, sigma=None):
    """Geometric checks of each item in the model (ControlError naming the item)."""
    if not items:
        raise ControlError("absolute_orientation: needs at least one control item")
    for item in items:
        if not isinstance(item, ControlItem):
            raise ControlError(f"expected ControlItems, got {type(item).__name__}")
        P = _points(lookup, item)
        k = item.kind
        if k == "distance" and np.linalg.norm(P[1] - P[0]) <= 1e-12 * max(np.abs(P).max(), 1.0):
            raise ControlError(f"{item.label}: its two points coincide in the model (model distance 0)")
        if k in ("angle", "horizontal_angle", "vertical_angle"):
            _check_angle(P, item)
        if k in ("vertical_plane", "horizontal_plane", "plane", "vertical_angle", "horizontal_angle"):
            plane_fit(P, item, sigma)
        if k == "plane":
            a, b = P[1] - P[0], P[2] - P[0]
            if np.linalg.norm(np.cross(a, b)) <= 1e-9 * np.linalg.norm(a) * np.linalg.norm(b) + 1e-300:
                raise ControlError(f"{item.label}: its points 1, 2, 3 are collinear; Eq. (37) needs them to span "
                                   "the plane (reorder the points)")
        if k in ("vertical_line", "horizontal_line", "line"):
            line_fit(P, item, sigma)
            if np.linalg.norm(P[1] - P[0]) <= 1e-12 * max(np.abs(P).max(), 1.0):
                raise ControlError(f"{item.label}: its points 1 and 2 coincide and do not define the line")
        if k == "sphere":
            sphere_fit(P, item)
        if k == "circle":
            circle_fit(P, item, sigma)


def similarity_from_points(x, X):
    """Closed-form (s, R, C) with X = s R x + C from >= 3 non-collinear point pairs (SVD, Umeyama 1991).

    :func:`photolib.model.geometry.best_similarity` up to rounding: the rotation is
    taken as that of the inverse fit (X onto x), transposed -- the same
    rotation, from the same SVD as this function always used, so that its
    numbers do not change in the last digit.
    """
    x, X = np.asarray(x, float), np.asarray(X, float)
    inverse, trace, mX, mx = umeyama_rotation(X, x)
    R = np.ascontiguousarray(inverse.T)
    s = float(trace / np.sum((x - mx) ** 2))
    return s, R, mX - s * R @ mx


def _half_turn(angle):
    """The angle modulo pi nearest to 0 (for directions known up to sign)."""
    return (angle + math.pi / 2) % math.pi - math.pi / 2


def initial_orientation(lookup, items, up=None, sigma=None):
    """Initial (s, omega, phi, kappa, Cx, Cy, Cz) from the paper's closed forms (see the module)."""
    def pts(item):
        return _points(lookup, item)
    full = [(pts(i)[0], np.array(i.value, float)) for i in items
            if i.kind == "control_point" and all(c is not None for c in i.value)]
    ratios = [i.value / np.linalg.norm(pts(i)[1] - pts(i)[0]) for i in items if i.kind == "distance"]
    for i in items:
        if i.kind in ("sphere", "circle") and i.value is not None:
            radius = sphere_fit(pts(i), i)[1] if i.kind == "sphere" else circle_fit(pts(i), i, sigma)[1]
            ratios.append(i.value / radius)
    if len(full) >= 3:
        x, X = np.array([f[0] for f in full]), np.array([f[1] for f in full])
        if np.linalg.svd(x - x.mean(axis=0), compute_uv=False)[1] > 1e-9 * np.abs(x - x.mean(axis=0)).max():
            s, R, C = similarity_from_points(x, X)
            return np.array([s, *opk_from_matrix(R), *C])
    verticals, horizontals = [], []
    for i in items:
        if i.kind == "vertical_line":
            verticals.append(line_fit(pts(i), i)[0])
        elif i.kind in ("horizontal_plane", "horizontal_angle"):
            verticals.append(plane_fit(pts(i), i)[0])
        elif i.kind in ("vertical_plane", "vertical_angle"):
            horizontals.append(plane_fit(pts(i), i)[0])
        elif i.kind == "horizontal_line":
            horizontals.append(line_fit(pts(i), i)[0])
    up_vec = np.array([0.0, 0.0, 1.0]) if up is None else np.asarray(up, float)
    z = None
    if verticals:
        z = verticals[0]
    elif len(horizontals) >= 2:     # only clearly non-parallel ones (> ~6 degrees) define the vertical
        _, sv, Vt = np.linalg.svd(np.array(horizontals))
        z = Vt[2] if sv[1] > 0.1 * sv[0] else None
    if z is None and horizontals:           # one horizontal direction h: the vertical nearest to up, normal to h
        h = horizontals[0]
        z = up_vec - (up_vec @ h) * h
        if np.linalg.norm(z) < 1e-9:
            z = np.cross(h, [1.0, 0.0, 0.0]) if abs(h[0]) < 0.9 else np.cross(h, [0.0, 1.0, 0.0])
    omega, phi = level_from_vertical(up_vec if z is None else z, up)
    level = rotation_phi(phi) @ rotation_omega(omega)
    kappa = None
    for i in items:           # a directed side (Eq. (25) with its root chosen) first ...
        axis = (i.axis or "").upper()
        if i.kind == "horizontal_angle" and axis in ("X", "Y"):
            d = level @ (pts(i)[1] - pts(i)[0])
            kappa = _wrap(math.atan2(d[1], d[0]) - (math.pi / 2 if axis == "Y" else 0.0))
            break
    for i in items if kappa is None else ():   # ... then a plane parallel to XZ / YZ (kappa modulo pi)
        axis = (i.axis or "").upper()
        if i.kind == "vertical_plane" and axis in ("XZ", "YZ"):
            n = level @ plane_fit(pts(i), i)[0]
            kappa = _half_turn(math.atan2(n[1], n[0]) - (math.pi / 2 if axis == "XZ" else 0.0))
            break
    plan = [(pts(i)[0], np.array(i.value, dtype=object)) for i in items
            if i.kind == "control_point" and i.value[0] is not None and i.value[1] is not None]
    if kappa is None and len(plan) >= 2:
        dm = level @ (plan[1][0] - plan[0][0])
        dX = np.array(plan[1][1][:2], float) - np.array(plan[0][1][:2], float)
        kappa = _wrap(math.atan2(dm[1], dm[0]) - math.atan2(dX[1], dX[0]))
    R = rotation_kappa(kappa or 0.0) @ level
    if not ratios and len(full) >= 2:
        ratios = [np.linalg.norm(full[1][1] - full[0][1]) / np.linalg.norm(full[1][0] - full[0][0])]
    s = float(np.mean(ratios)) if ratios else 1.0
    C = np.zeros(3)
    for j in range(3):
        vals = [float(i.value[j]) - s * (R @ pts(i)[0])[j] for i in items
                if i.kind == "control_point" and i.value[j] is not None]
        C[j] = np.mean(vals) if vals else 0.0
    return np.array([s, *opk_from_matrix(R), *C])


def kappa_modulo_pi(items):
    """True when only undirected azimuth control (planes parallel to XZ / YZ) fixes kappa."""
    planes = any(i.kind == "vertical_plane" and (i.axis or "").upper() in ("XZ", "YZ") for i in items)
    sides = any(i.kind == "horizontal_angle" and (i.axis or "").upper() in ("X", "Y") for i in items)
    plan = sum(1 for i in items if i.kind == "control_point" and i.value[0] is not None and i.value[1] is not None)
    return planes and not sides and plan < 2


def sides_against_axis(items, lookup, x):
    """Horizontal angles whose side apex -> point 2 points along -axis at parameters x."""
    R = rotation_opk(*x[1:4])
    wrong = []
    for item in items:
        axis = (item.axis or "").upper()
        if item.kind == "horizontal_angle" and axis in ("X", "Y"):
            P = _points(lookup, item)
            if (x[0] * R @ (P[1] - P[0]))["XY".index(axis)] < 0:
                wrong.append(item)
    return wrong


def translation_for(items, lookup, x):
    """C from the control points' known coordinates at s, R of x (unchanged where none is known)."""
    R, C = rotation_opk(*x[1:4]), x[4:7].copy()
    for j in range(3):
        vals = [float(i.value[j]) - x[0] * (R @ _points(lookup, i)[0])[j] for i in items
                if i.kind == "control_point" and i.value[j] is not None]
        if vals:
            C[j] = np.mean(vals)
    return C


def check_vertical_plane_pairs(items, lookup, x):
    """Eq. (33) needs a vertical plane's points 1 and 2 apart in plan at the solution."""
    R = rotation_opk(*x[1:4])
    for item in items:
        if item.kind in ("vertical_plane", "vertical_angle") and not item.axis:
            P = _points(lookup, item)[:2] @ R.T
            if np.linalg.norm(P[1, :2] - P[0, :2]) <= 1e-6 * np.linalg.norm(P[1] - P[0]):
                raise ControlError(f"{item.label}: its points 1 and 2 lie on one vertical; Eq. (33) needs them "
                                   "apart in plan (reorder the points)")
