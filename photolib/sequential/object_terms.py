"""Control items as object-space conditions of the sequential system: X = s R x + C chained into
each kind's condition (Eq. (1) with Eq. (2)-(25), (27)-(54) in object space)."""
import numpy as np

from ..leastsquares.dense import Term
from ..conditions import instances, point_blocks
from ..model.control import ControlError, ControlItem
from ..model.kinds import KIND_TABLE
from .closed_forms import circle_fit, sphere_fit

__all__ = ["object_terms"]

AXES = {"X": np.array([1.0, 0.0, 0.0]), "Y": np.array([0.0, 1.0, 0.0]), "Z": np.array([0.0, 0.0, 1.0])}


def _pattern(name, idx):
    """Point blocks of ``name`` over the paper's instance pattern of an item's point indices (n, 3)."""
    inst = instances(name, len(idx))
    return {b: ("points", idx[inst[:, k]]) for k, b in enumerate(point_blocks(name))}


def _patterns(kind, n):
    """The conditions the kind's row (photolib.model.kinds) lays out over its ``n`` points."""
    return [name for name, need in KIND_TABLE[kind].patterns if n >= need]


def _pair(name, a, b, idx, blocks_extra=None):
    names = point_blocks(name)
    out = {names[0]: ("points", idx[None, a]), names[1]: ("points", idx[None, b])}
    out.update(blocks_extra or {})
    return out


def _control_sigmas(item):
    s = item.sigma
    return tuple(s) if isinstance(s, (tuple, list)) else (s, s, s)


def object_terms(item, obs, chain, first_col, object_xyz):
    """The object-space conditions of one control item, written on Eq. (1)-transformed model points.

    Parameters
    ----------
    item : ControlItem
    obs : Observations
        Holds the model coordinates (and gets the item's observed values).
    chain : Chain
        Eq. (1) from model to object coordinates (the seven parameters' sources).
    first_col : int
        Column of the first shape parameter this item may add.
    object_xyz : callable
        ids -> (n, 3) current object coordinates (initial values of shape parameters).

    Returns
    -------
    (terms, shape_names, shape_values) : list of Term, list of str, list of float
    """
    if not KIND_TABLE[item.kind].sequential:
        raise ControlError(f"{item.label}: a {item.kind} is a kind of the simultaneous system only: the "
                           "sequential absolute orientation has no condition for it (photolib.model.kinds)")
    idx = obs.points(item.points, item)
    kind, n = item.kind, len(item.points)
    T = lambda name, blocks, rows=None: Term(name, item, blocks, rows=rows, chain=chain)  # noqa: E731
    terms, names, values = [], [], []
    if kind == "distance":
        cams = [p in obs.camera_ids for p in item.points]
        D = ("vector", [("l", obs.scalar(item.name, item.value, item.sigma))])
        if all(cams):
            terms.append(T("camera_camera_distance", _pair("camera_camera_distance", 0, 1, idx, {"L_ir": D})))
        elif any(cams):
            a, b = (0, 1) if cams[0] else (1, 0)
            terms.append(T("camera_point_distance", _pair("camera_point_distance", a, b, idx, {"D_ij": D})))
        else:
            terms.append(T("point_point_distance", _pair("point_point_distance", 0, 1, idx, {"S_js": D})))
    elif kind in ("angle", "horizontal_angle", "vertical_angle"):
        terms += [T(name, _pattern(name, idx)) for name in _patterns(kind, n)]   # a horizontal/vertical angle's plane
        if kind == "horizontal_angle" and item.axis:   # the side apex -> point 2 along Y: X2 - X1 = 0 (row x of Eq. (39))
            axis = item.axis.upper()
            if axis not in ("X", "Y"):
                raise ControlError(f"{item.label}: axis must be 'X' or 'Y', got {item.axis!r}")
            terms.append(T("vertical_line", _pair("vertical_line", 0, 1, idx), rows=[0 if axis == "Y" else 1]))
        if item.value is not None:
            theta = ("vector", [("l", obs.scalar(item.name, item.value, item.sigma))])
            terms.append(T("angle", {"point_1": ("points", idx[None, 0]), "point_2": ("points", idx[None, 1]),
                                     "point_3": ("points", idx[None, 2]), "theta": theta}))
    elif kind == "vertical_plane" and item.axis:
        axis = item.axis.upper()
        if axis not in ("XZ", "YZ"):
            raise ControlError(f"{item.label}: axis must be 'XZ' or 'YZ', got {item.axis!r}")
        # Y_i - Y_1 = 0 (XZ) or X_i - X_1 = 0 (YZ): a row of Eq. (39)
        terms.append(T("vertical_line", _pattern("vertical_line", idx), rows=[1 if axis == "XZ" else 0]))
    elif KIND_TABLE[kind].constraint:
        terms += [T(name, _pattern(name, idx)) for name in _patterns(kind, n)]
    elif kind in ("sphere", "circle"):
        P = object_xyz(item.points)
        if kind == "sphere":
            centre, radius = sphere_fit(P, item)
        else:
            centre, radius, _ = circle_fit(P, item)
        if kind == "sphere" and item.value is None:                 # Eq. (50) with a, b, c, d
            names, values = [f"{item.name}.{c}" for c in "abcd"], list(centre) + [radius ** 2 - centre @ centre]
            terms.append(T("sphere", {"point_j": ("points", idx),
                                      "sphere": ("vector", [("x", first_col + k) for k in range(4)])}))
        else:
            if item.value is None:
                names, values = [f"{item.name}.{c}" for c in ("X0", "Y0", "Z0", "R")], list(centre) + [radius]
                circle = [("x", first_col + k) for k in range(4)]
            else:
                names, values = [f"{item.name}.{c}" for c in ("X0", "Y0", "Z0")], list(centre)
                circle = [("x", first_col + k) for k in range(3)] + [
                    ("l", obs.scalar(item.name, item.value, item.sigma))]
            terms.append(T("circle_point", {"point_j": ("points", idx), "circle": ("vector", circle)}))
            if kind == "circle":
                terms.append(T("circle_plane", {**_pattern("circle_plane", idx), "circle": ("vector", circle)}))
    elif kind == "control_point":
        known = [k for k, c in enumerate(item.value) if c is not None]
        sig = _control_sigmas(item)
        target = [("l", obs.scalar(f"{item.name}.{'XYZ'[k]}", item.value[k], sig[k])) if k in known else ("c", 0.0)
                  for k in range(3)]
        terms.append(Term("absolute_control", item, {"orientation": ("vector", chain.sources),
                                                      "model_point": ("points", idx[None, 0]),
                                                      "control_point": ("vector", target)}, rows=known))
    else:
        raise ControlError(f"{item.label}: no object-space condition for kind {kind!r}")
    return terms, names, values


def build_conditions(items, obs, chain, object_xyz, first_col=7):
    """Terms of all items, and the names and initial values of their shape parameters."""
    terms, names, values = [], [], []
    for item in items:
        if not isinstance(item, ControlItem):
            raise ControlError(f"expected ControlItems, got {type(item).__name__}")
        t, n, v = object_terms(item, obs, chain, first_col + len(names), object_xyz)
        terms += t
        names += n
        values += v
    return terms, names, values
