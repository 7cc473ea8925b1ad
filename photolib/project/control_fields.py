"""Validation of the control entries of project and model files: kind, points, value, sigma, axis;
every error is collected with the item it belongs to."""
import math

from ..model.control import EXACT_POINTS, MIN_POINTS, ControlError, ControlItem
from ..model.kinds import KIND_TABLE, KINDS
from .checks import (check_number, id_problem, _label, object_list, quote, short, sigma_field, text_field,
                     type_name, unknown_fields)
from .format import ANGLE_VALUED, AXES, CAMERA_KINDS, CONTROL_FIELDS, LENGTH_VALUED, NO_VALUE, VALUE_REQUIRED


def control_items(errors, data, units, object_ids, camera_ids):
    """ControlItems of the ``control`` section, values converted to SI / radians."""
    items, origin = [], []
    for i, raw in object_list(errors, data, "control", required=False):
        where = _label("control", i, raw, "name", "type")
        item = _control_item(errors, where, raw, units, object_ids, camera_ids)
        if item is not None:
            items.append(item)
            origin.append(f"control[{i}]")
    return items, origin


def _control_item(errors, where, raw, units, object_ids, camera_ids):
    unknown_fields(errors, where, raw, CONTROL_FIELDS)
    kind = raw.get("type")
    if kind is None:
        errors.add(where, f"missing field 'type' (one of {', '.join(KINDS)})")
        return None
    if not isinstance(kind, str) or kind not in KINDS:
        errors.add(where, f"unknown control type {short(kind)}; known types: {', '.join(KINDS)}")
        return None
    ids = _control_point_ids(errors, where, raw, kind, object_ids, camera_ids)
    value, sigma = _control_value(errors, where, raw, kind, units)
    axis = raw.get("axis")
    if axis is None:
        axis = ""
    if not isinstance(axis, str):
        errors.add(where, f"field 'axis' must be a string, got {type_name(axis)} {short(axis, 24)}")
        return None
    if axis:
        allowed = AXES.get(kind, ())
        if axis not in allowed:
            errors.add(where, f"axis {short(axis)} is not allowed for a {kind}"
                       + (f" (allowed: {', '.join(allowed)})" if allowed else " (it takes no axis)"))
            return None
    count = errors.count
    name = text_field(errors, where, raw, "name")
    if errors.count > count:
        return None
    if ids is None or value is BAD or sigma is BAD:
        return None
    try:
        return ControlItem(kind, tuple(ids), value=value, sigma=sigma, name=name, axis=axis)
    except ControlError as exc:
        errors.add(where, str(exc))
        return None


BAD = object()


def _control_point_ids(errors, where, raw, kind, object_ids, camera_ids):
    if "points" not in raw:
        errors.add(where, "missing field 'points' (the ids of the points involved)")
        return None
    ids = raw["points"]
    if not isinstance(ids, list) or any(id_problem(p) for p in ids):
        problem = "" if not isinstance(ids, list) else f" (points[{next(k for k, p in enumerate(ids) if id_problem(p))}] "\
            f"{id_problem(next(p for p in ids if id_problem(p)))})"
        errors.add(where, f"field 'points' must be a list of ids, got {short(ids, 60)}{problem}")
        return None
    ids = [str(p) for p in ids]
    ok = True
    n, need = len(ids), MIN_POINTS[kind]
    if kind in EXACT_POINTS and n != EXACT_POINTS[kind]:
        errors.add(where, f"a {kind} takes exactly {EXACT_POINTS[kind]} points, got {n}")
        ok = False
    elif n < need:
        errors.add(where, f"too few points for a {kind}: needs at least {need}, got {n}")
        ok = False
    seen = set()
    for p in ids:
        if p in seen:
            errors.add(where, f"point {quote(p)} is listed twice")
            ok = False
        seen.add(p)
        if p in camera_ids and kind not in CAMERA_KINDS:
            errors.add(where, f"{quote(p)} is a camera station; a {kind} takes object points only "
                       f"(camera stations may enter: {', '.join(CAMERA_KINDS)})")
            ok = False
        elif p not in object_ids and p not in camera_ids:
            errors.add(where, f"unknown point id {quote(p)}")
            ok = False
    return ids if ok else None


def _control_value(errors, where, raw, kind, units, single=False):
    """(value, sigma) in SI / radians, None where absent, BAD after an error (``single``: one number of a list)."""
    if kind == "control_point":
        return _control_point_value(errors, where, raw.get("value"), raw.get("sigma"), units)
    factor = units.to_m if kind in LENGTH_VALUED else units.to_rad
    unit = units.length if kind in LENGTH_VALUED else units.angle
    value = raw.get("value")
    if value is None:
        if kind in VALUE_REQUIRED:
            errors.add(where, f"missing field 'value' (a {kind} needs its known value, in {unit})")
            return BAD, BAD
        if raw.get("sigma") is not None:
            errors.add(where, "field 'sigma' is given but there is no observed 'value'")
            return BAD, BAD
        return None, None
    if kind in NO_VALUE:
        errors.add(where, f"a {kind} takes no 'value' (it is a constraint without an observed quantity)")
        return BAD, BAD
    if KIND_TABLE[kind].values > 1 and not single:              # a rectangle's sides [a, b]: each a length
        if not isinstance(value, list) or len(value) != KIND_TABLE[kind].values:
            errors.add(where, f"field 'value' of a {kind} must be a list of {KIND_TABLE[kind].values} numbers, "
                       f"got {short(value, 60)}")
            return BAD, BAD
        pairs = [_control_value(errors, where, {"value": v, "sigma": raw.get("sigma") if k == 0 else None}, kind,
                                units, single=True) for k, v in enumerate(value)]
        if any(v is BAD for v, _ in pairs):
            return BAD, BAD
        return [v for v, _ in pairs], pairs[0][1]
    v = check_number(errors, where, "field 'value'", value, positive=kind in LENGTH_VALUED)
    s = None
    if raw.get("sigma") is not None:
        s = check_number(errors, where, "field 'sigma'", raw["sigma"], positive=True, sigma_factor=factor)
        if s is None:
            return BAD, BAD
    if v is None:
        return BAD, BAD
    if ("angle" if kind in ANGLE_VALUED else "length") in units.unknown:
        return BAD, BAD          # the unit is already reported; the value cannot be read
    v *= factor
    if kind in ANGLE_VALUED and not (0.0 < v < math.pi):
        errors.add(where, f"an angle must lie strictly between 0 and 180 deg, got {value} {unit}")
        return BAD, BAD
    return v, (None if s is None else s * factor)


def _control_point_value(errors, where, value, sigma, units):
    """Coordinates (X, Y, Z) with None where unknown, and their sigmas, in metres."""
    if isinstance(value, dict):
        unknown_fields(errors, where, value, ("X", "Y", "Z"))
        value = [value.get(k) for k in ("X", "Y", "Z")]
    if not isinstance(value, list) or len(value) != 3:
        errors.add(where, f"control coordinates must be [X, Y, Z] (null where unknown), got {short(value, 60)}")
        return BAD, BAD
    coords = []
    for axis, c in zip("XYZ", value):
        if c is None:
            coords.append(None)
            continue
        number = check_number(errors, where, f"control coordinate {axis}", c)
        if number is None:
            return BAD, BAD
        coords.append(number * units.to_m)
    if all(c is None for c in coords):
        errors.add(where, "control point has no known coordinate (X, Y and Z are all null)")
        return BAD, BAD
    if sigma is None:
        return tuple(coords), None
    if isinstance(sigma, list) and len(sigma) == 3 and any(s is None for s in sigma):
        sig = [None if s is None else check_number(errors, where, f"sigma[{k}]", s, positive=True,
                                                   sigma_factor=units.to_m)
               for k, s in enumerate(sigma)]
        if any(s is None and r is not None for s, r in zip(sig, sigma)):
            return BAD, BAD
    else:
        sig = sigma_field(errors, where, {"sigma": sigma}, "sigma", 3, units.to_m)
        if sig is None:
            return BAD, BAD
    return tuple(coords), tuple(None if s is None else s * units.to_m for s in sig)


def _point_control(errors, where, point_id, raw, units):
    """The ControlItem of a point's own ``control`` field, or None."""
    if not isinstance(raw, dict):
        errors.add(where, f"field 'control' must be an object like {{\"X\": 1.0, \"Y\": null, \"Z\": 2.0, "
                   f"\"sigma\": 0.01}}, got {type_name(raw)}")
        return None
    unknown_fields(errors, where, raw, ("X", "Y", "Z", "sigma"))
    value, sigma = _control_point_value(errors, where, [raw.get(k) for k in "XYZ"], raw.get("sigma"), units)
    if value is BAD:
        return None
    try:
        return ControlItem("control_point", (point_id,), value=value, sigma=sigma, name=f"control point {point_id}")
    except ControlError as exc:
        errors.add(where, str(exc))
        return None
