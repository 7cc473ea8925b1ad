"""Project files: what a valid one is, and its validation (the public face is photolib.project).

The vocabulary of the two forms (``photolib-project``, the simultaneous
system; ``photolib-model``, the sequential system; see
docs/project-format.md): formats, units, the control kinds' values; the
validated content in SI units and radians (:class:`Project`,
:class:`ModelProject` and their parts); and :func:`validate_project` /
:func:`validate_model`, which check parsed JSON completely before
anything is computed, collect every problem and raise them together as one
:class:`ProjectError`, each line naming the file, the item (by position and
id) and what is wrong.  Everything here is importable from photolib.project,
which adds reading, writing and the conversions to and from the systems.
"""
from dataclasses import dataclass, field
import math

from .control import EXACT_POINTS, KINDS, MIN_POINTS, ControlError, ControlItem
from .project_checks import (  # noqa: F401  (ProjectError and COMMENT_KEYS are re-exported)
    COMMENT_KEYS, ProjectError, _Errors, _id_field, _id_problem, _is_number, _label, _number_field,
    _object_list, _quote, _short, _sigma_field, _text_field, _type_name, _unknown_fields, _vector_field,
    _check_number,
)

__all__ = [
    "PROJECT_FORMAT", "MODEL_FORMAT", "RESULT_FORMAT", "VERSION",
    "LENGTH_UNITS", "ANGLE_UNITS", "ProjectError", "Units",
    "Photo", "ObjectPoint", "PhotoCoordinate", "Project", "DatumChoice",
    "ModelPoint", "ModelProject", "validate_project", "validate_model",
]

PROJECT_FORMAT = "photolib-project"
MODEL_FORMAT = "photolib-model"
RESULT_FORMAT = "photolib-result"
VERSION = 1

#: metres per unit
LENGTH_UNITS = {"m": 1.0, "km": 1000.0, "cm": 0.01, "mm": 0.001, "um": 1e-6,
                "ft": 0.3048, "in": 0.0254}
#: radians per unit
ANGLE_UNITS = {"rad": 1.0, "mrad": 0.001, "deg": math.pi / 180.0, "gon": math.pi / 200.0,
               "arcsec": math.pi / 648000.0}

#: the kinds whose ``value`` is a length, and those whose ``value`` is an angle
LENGTH_VALUED = ("distance", "sphere", "circle")
ANGLE_VALUED = ("angle", "horizontal_angle", "vertical_angle")
#: kinds that need their value, and kinds that take none
VALUE_REQUIRED = ("distance", "angle")
NO_VALUE = tuple(k for k in KINDS if k not in LENGTH_VALUED + ANGLE_VALUED + ("control_point",))
#: kinds that may name camera stations (photo ids) among their points
CAMERA_KINDS = ("distance", "control_point")
#: the refinements ``axis`` may take, per kind (sequential system, Eq. (13)-(14), (23)-(25))
AXES = {"vertical_plane": ("XZ", "YZ"), "horizontal_angle": ("X", "Y")}

EXTERIOR_ANGLES = ("omega", "phi", "kappa")
EXTERIOR_POSITION = ("X", "Y", "Z")


# ---------------------------------------------------------------------------
# The validated content, in SI units and radians
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class Units:
    """The units of a file and their factors to metres / radians."""
    length: str = "m"
    photo_length: str = "mm"
    angle: str = "deg"
    unknown: tuple = field(default=(), compare=False)   # keys whose unit was not recognised

    @property
    def to_m(self):
        return LENGTH_UNITS[self.length]

    @property
    def photo_to_m(self):
        return LENGTH_UNITS[self.photo_length]

    @property
    def to_rad(self):
        return ANGLE_UNITS[self.angle]

    def as_dict(self):
        return {"length": self.length, "photo_length": self.photo_length, "angle": self.angle}


@dataclass
class Photo:
    """A photo: known interior orientation, optional approximate exterior orientation.

    ``exterior`` holds (omega, phi, kappa) in radians and the camera station
    (X, Y, Z) in metres, or is None.
    """
    id: str
    focal_length: float
    principal_point: tuple = (0.0, 0.0)
    exterior: dict = None
    index: int = 0


@dataclass
class ObjectPoint:
    """An object point; ``approximate`` (X, Y, Z) in metres or None."""
    id: str
    approximate: tuple = None
    index: int = 0


@dataclass
class PhotoCoordinate:
    """One measured image point (x, y) in metres on the photo, with sigma (sx, sy)."""
    photo: str
    point: str
    xy: tuple
    sigma: tuple
    index: int = 0


@dataclass
class Project:
    """A validated ``photolib-project`` (simultaneous system), in SI units."""
    source: str
    units: Units
    photos: list
    points: list
    photo_coordinates: list
    control: list                    # ControlItem, points[].control included
    options: dict
    control_origin: list = field(default_factory=list)  # where each control item was written
    title: str = ""

    def photo_ids(self):
        return [p.id for p in self.photos]

    def point_ids(self):
        return [p.id for p in self.points]


@dataclass
class ModelPoint:
    """A point of a relatively oriented model: model coordinates (x, y, z), their sigma."""
    id: str
    xyz: tuple
    sigma: float
    camera_station: bool = False
    index: int = 0


@dataclass
class ModelProject:
    """A validated ``photolib-model`` (sequential system), lengths converted by ``units``."""
    source: str
    units: Units
    model_points: list               # ModelPoint, camera stations included (camera_station=True)
    control: list
    options: dict
    control_origin: list = field(default_factory=list)
    title: str = ""
    sigma: float = None              # standard deviation of a model coordinate (metres)

    def ids(self):
        return [p.id for p in self.model_points]


# ---------------------------------------------------------------------------
# The header and the units (both forms); the field checks are in photolib.project_checks
# ---------------------------------------------------------------------------

def _check_header(errors, data, expected_format, known_sections):
    if not isinstance(data, dict):
        errors.add("file", f"must hold one JSON object, got {_type_name(data)}")
        return False
    fmt = data.get("format")
    if fmt != expected_format:
        other = {PROJECT_FORMAT: "adjust", MODEL_FORMAT: "orient"}.get(fmt) if isinstance(fmt, str) else None
        hint = f" (a {fmt!r} file is for `python -m photolib {other}`)" if other else ""
        errors.add("format", f"must be {expected_format!r}, got {_short(fmt)}{hint}")
    version = data.get("version")
    if "version" not in data:
        errors.add("version", "missing field 'version'")
    elif not isinstance(version, int) or isinstance(version, bool) or version != VERSION:
        what = "" if _is_number(version) else f" ({_type_name(version)})"
        errors.add("version", f"unsupported version {_short(version)}{what}; this photolib reads version {VERSION}")
    _text_field(errors, "title", data, "title")
    _unknown_fields(errors, "file", data, known_sections)
    return True


def _units(errors, data):
    raw = data.get("units")
    if raw is None:
        errors.add("units", "missing section 'units' (e.g. {\"length\": \"m\", \"photo_length\": \"mm\", \"angle\": \"deg\"})")
        return Units(unknown=("length", "photo_length", "angle"))
    if not isinstance(raw, dict):
        errors.add("units", f"must be an object, got {_type_name(raw)}")
        return Units(unknown=("length", "photo_length", "angle"))
    _unknown_fields(errors, "units", raw, ("length", "photo_length", "angle"))
    chosen, unknown = {}, []
    for key, table in (("length", LENGTH_UNITS), ("photo_length", LENGTH_UNITS), ("angle", ANGLE_UNITS)):
        value = raw.get(key)
        if value is None and key == "photo_length":
            value = chosen["length"]             # photo_length absent or null: the object-space unit
        if value is None:
            errors.add("units", f"missing field {key!r} (one of {', '.join(table)})")
        elif not isinstance(value, str):
            errors.add("units", f"field {key!r} must be a unit name (a string, one of {', '.join(table)}), "
                       f"got {_type_name(value)} {_short(value, 24)}")
        elif value not in table:
            errors.add("units", f"unknown {key.replace('_', ' ')} unit {_short(value)}; known: {', '.join(table)}")
        if not isinstance(value, str) or value not in table:
            value = "m" if table is LENGTH_UNITS else "rad"
            unknown.append(key)
        chosen[key] = value
    return Units(**chosen, unknown=tuple(unknown))


# ---------------------------------------------------------------------------
# Relative control (both forms)
# ---------------------------------------------------------------------------

CONTROL_FIELDS = ("type", "points", "value", "sigma", "name", "axis")


def _control_items(errors, data, units, object_ids, camera_ids):
    """ControlItems of the ``control`` section, values converted to SI / radians."""
    items, origin = [], []
    for i, raw in _object_list(errors, data, "control", required=False):
        where = _label("control", i, raw, "name", "type")
        item = _control_item(errors, where, raw, units, object_ids, camera_ids)
        if item is not None:
            items.append(item)
            origin.append(f"control[{i}]")
    return items, origin


def _control_item(errors, where, raw, units, object_ids, camera_ids):
    _unknown_fields(errors, where, raw, CONTROL_FIELDS)
    kind = raw.get("type")
    if kind is None:
        errors.add(where, f"missing field 'type' (one of {', '.join(KINDS)})")
        return None
    if not isinstance(kind, str) or kind not in KINDS:
        errors.add(where, f"unknown control type {_short(kind)}; known types: {', '.join(KINDS)}")
        return None
    ids = _control_point_ids(errors, where, raw, kind, object_ids, camera_ids)
    value, sigma = _control_value(errors, where, raw, kind, units)
    axis = raw.get("axis")
    if axis is None:
        axis = ""
    if not isinstance(axis, str):
        errors.add(where, f"field 'axis' must be a string, got {_type_name(axis)} {_short(axis, 24)}")
        return None
    if axis:
        allowed = AXES.get(kind, ())
        if axis not in allowed:
            errors.add(where, f"axis {_short(axis)} is not allowed for a {kind}"
                       + (f" (allowed: {', '.join(allowed)})" if allowed else " (it takes no axis)"))
            return None
    count = errors.count
    name = _text_field(errors, where, raw, "name")
    if errors.count > count:
        return None
    if ids is None or value is _BAD or sigma is _BAD:
        return None
    try:
        return ControlItem(kind, tuple(ids), value=value, sigma=sigma, name=name, axis=axis)
    except ControlError as exc:
        errors.add(where, str(exc))
        return None


_BAD = object()


def _control_point_ids(errors, where, raw, kind, object_ids, camera_ids):
    if "points" not in raw:
        errors.add(where, "missing field 'points' (the ids of the points involved)")
        return None
    ids = raw["points"]
    if not isinstance(ids, list) or any(_id_problem(p) for p in ids):
        problem = "" if not isinstance(ids, list) else f" (points[{next(k for k, p in enumerate(ids) if _id_problem(p))}] "\
            f"{_id_problem(next(p for p in ids if _id_problem(p)))})"
        errors.add(where, f"field 'points' must be a list of ids, got {_short(ids, 60)}{problem}")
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
            errors.add(where, f"point {_quote(p)} is listed twice")
            ok = False
        seen.add(p)
        if p in camera_ids and kind not in CAMERA_KINDS:
            errors.add(where, f"{_quote(p)} is a camera station; a {kind} takes object points only "
                       f"(camera stations may enter: {', '.join(CAMERA_KINDS)})")
            ok = False
        elif p not in object_ids and p not in camera_ids:
            errors.add(where, f"unknown point id {_quote(p)}")
            ok = False
    return ids if ok else None


def _control_value(errors, where, raw, kind, units):
    """(value, sigma) in SI / radians, None where absent, _BAD after an error."""
    if kind == "control_point":
        return _control_point_value(errors, where, raw.get("value"), raw.get("sigma"), units)
    factor = units.to_m if kind in LENGTH_VALUED else units.to_rad
    unit = units.length if kind in LENGTH_VALUED else units.angle
    value = raw.get("value")
    if value is None:
        if kind in VALUE_REQUIRED:
            errors.add(where, f"missing field 'value' (a {kind} needs its known value, in {unit})")
            return _BAD, _BAD
        if raw.get("sigma") is not None:
            errors.add(where, "field 'sigma' is given but there is no observed 'value'")
            return _BAD, _BAD
        return None, None
    if kind in NO_VALUE:
        errors.add(where, f"a {kind} takes no 'value' (it is a constraint without an observed quantity)")
        return _BAD, _BAD
    v = _check_number(errors, where, "field 'value'", value, positive=kind in LENGTH_VALUED)
    s = None
    if raw.get("sigma") is not None:
        s = _check_number(errors, where, "field 'sigma'", raw["sigma"], positive=True, sigma_factor=factor)
        if s is None:
            return _BAD, _BAD
    if v is None:
        return _BAD, _BAD
    if ("angle" if kind in ANGLE_VALUED else "length") in units.unknown:
        return _BAD, _BAD          # the unit is already reported; the value cannot be read
    v *= factor
    if kind in ANGLE_VALUED and not (0.0 < v < math.pi):
        errors.add(where, f"an angle must lie strictly between 0 and 180 deg, got {value} {unit}")
        return _BAD, _BAD
    return v, (None if s is None else s * factor)


def _control_point_value(errors, where, value, sigma, units):
    """Coordinates (X, Y, Z) with None where unknown, and their sigmas, in metres."""
    if isinstance(value, dict):
        _unknown_fields(errors, where, value, ("X", "Y", "Z"))
        value = [value.get(k) for k in ("X", "Y", "Z")]
    if not isinstance(value, list) or len(value) != 3:
        errors.add(where, f"control coordinates must be [X, Y, Z] (null where unknown), got {_short(value, 60)}")
        return _BAD, _BAD
    coords = []
    for axis, c in zip("XYZ", value):
        if c is None:
            coords.append(None)
            continue
        number = _check_number(errors, where, f"control coordinate {axis}", c)
        if number is None:
            return _BAD, _BAD
        coords.append(number * units.to_m)
    if all(c is None for c in coords):
        errors.add(where, "control point has no known coordinate (X, Y and Z are all null)")
        return _BAD, _BAD
    if sigma is None:
        return tuple(coords), None
    if isinstance(sigma, list) and len(sigma) == 3 and any(s is None for s in sigma):
        sig = [None if s is None else _check_number(errors, where, f"sigma[{k}]", s, positive=True,
                                                   sigma_factor=units.to_m)
               for k, s in enumerate(sigma)]
        if any(s is None and r is not None for s, r in zip(sig, sigma)):
            return _BAD, _BAD
    else:
        sig = _sigma_field(errors, where, {"sigma": sigma}, "sigma", 3, units.to_m)
        if sig is None:
            return _BAD, _BAD
    return tuple(coords), tuple(None if s is None else s * units.to_m for s in sig)


def _point_control(errors, where, point_id, raw, units):
    """The ControlItem of a point's own ``control`` field, or None."""
    if not isinstance(raw, dict):
        errors.add(where, f"field 'control' must be an object like {{\"X\": 1.0, \"Y\": null, \"Z\": 2.0, "
                   f"\"sigma\": 0.01}}, got {_type_name(raw)}")
        return None
    _unknown_fields(errors, where, raw, ("X", "Y", "Z", "sigma"))
    value, sigma = _control_point_value(errors, where, [raw.get(k) for k in "XYZ"], raw.get("sigma"), units)
    if value is _BAD:
        return None
    try:
        return ControlItem("control_point", (point_id,), value=value, sigma=sigma, name=f"control point {point_id}")
    except ControlError as exc:
        errors.add(where, str(exc))
        return None


# ---------------------------------------------------------------------------
# The simultaneous form: photolib-project
# ---------------------------------------------------------------------------

PROJECT_SECTIONS = ("format", "version", "title", "units", "photos", "points", "photo_coordinates",
                    "control", "options")
PHOTO_FIELDS = ("id", "focal_length", "principal_point", "exterior")
POINT_FIELDS = ("id", "approximate", "control")
PHOTO_COORDINATE_FIELDS = ("photo", "point", "x", "y", "sigma")
PROJECT_OPTIONS = ("datum", "max_iterations", "tolerance", "photo_coordinate_sigma")



def validate_project(data, source="<project>"):
    """Validate the parsed JSON of a ``photolib-project`` -> :class:`Project`.

    Raises ProjectError listing every problem found.
    """
    errors = _Errors(source)
    if not _check_header(errors, data, PROJECT_FORMAT, PROJECT_SECTIONS):
        errors.raise_if_any()
    units = _units(errors, data)
    photos, photo_ids = _photos(errors, data, units)
    points, point_ids, point_control = _points(errors, data, units)
    for pid, i in point_ids.items():
        if pid in photo_ids:
            errors.add(f"points[{i}] (id {_quote(pid)})", f"duplicate id {_quote(pid)}: it is also the id of photos[{photo_ids[pid]}] "
                       "(photo ids name camera stations, so they must differ from point ids)")
    options = _project_options(errors, data, units, set(photo_ids), set(point_ids))
    observations, links = _photo_coordinates(errors, data, units, photo_ids, point_ids, options)
    control, origin = _control_items(errors, data, units, set(point_ids), set(photo_ids))
    full = {c.points[0] for c, _ in point_control if all(v is not None for v in c.value)}
    full |= {c.points[0] for c in control if c.kind == "control_point" and all(v is not None for v in c.value)}
    _coverage(errors, photo_ids, point_ids, links, full)
    errors.raise_if_any()
    control_points = [c for c, _ in point_control]
    return Project(source=source, units=units, photos=photos, points=points, photo_coordinates=observations,
                   control=control_points + control,
                   control_origin=[w for _, w in point_control] + origin,
                   options=options, title=data.get("title") or "")


def _photos(errors, data, units):
    photos, seen = [], {}
    for i, raw in _object_list(errors, data, "photos"):
        where = _label("photos", i, raw, "id")
        _unknown_fields(errors, where, raw, PHOTO_FIELDS)
        pid = _id_field(errors, where, raw)
        f = _number_field(errors, where, raw, "focal_length", positive=True)
        pp = _vector_field(errors, where, raw, "principal_point", 2)
        exterior = _exterior(errors, where, raw.get("exterior"), units)
        if pid is not None and pid in seen:
            errors.add(where, f"duplicate id {_quote(pid)} (also photos[{seen[pid]}])")
            continue
        if pid is not None:
            seen[pid] = i
        if pid is None or f is None or exterior is _BAD or (raw.get("principal_point") is not None and pp is None):
            continue
        pp = (0.0, 0.0) if pp is None else tuple(c * units.photo_to_m for c in pp)
        photos.append(Photo(pid, f * units.photo_to_m, pp, exterior, index=i))
    if "photos" in data and isinstance(data["photos"], list) and not data["photos"]:
        errors.add("photos", "no photos: a bundle needs at least two")
    return photos, seen


def _exterior(errors, where, raw, units):
    if raw is None:
        return None
    if not isinstance(raw, dict):
        errors.add(where, f"field 'exterior' must be an object with omega, phi, kappa, X, Y, Z, got {_type_name(raw)}")
        return _BAD
    _unknown_fields(errors, where, raw, EXTERIOR_ANGLES + EXTERIOR_POSITION)
    values = {k: _number_field(errors, f"{where} exterior", raw, k) for k in EXTERIOR_ANGLES + EXTERIOR_POSITION}
    if any(v is None for v in values.values()):
        return _BAD
    return {k: v * (units.to_rad if k in EXTERIOR_ANGLES else units.to_m) for k, v in values.items()}


def _points(errors, data, units):
    points, control, seen = [], [], {}
    for i, raw in _object_list(errors, data, "points"):
        where = _label("points", i, raw, "id")
        _unknown_fields(errors, where, raw, POINT_FIELDS)
        pid = _id_field(errors, where, raw)
        approx = _vector_field(errors, where, raw, "approximate", 3)
        if pid is None:
            continue
        if pid in seen:
            errors.add(where, f"duplicate id {_quote(pid)} (also points[{seen[pid]}])")
            continue
        seen[pid] = i
        if raw.get("control") is not None:
            item = _point_control(errors, where, pid, raw["control"], units)
            if item is not None:
                control.append((item, f"points[{i}].control"))
        if "approximate" in raw and raw["approximate"] is not None and approx is None:
            continue
        points.append(ObjectPoint(pid, None if approx is None else tuple(c * units.to_m for c in approx), index=i))
    return points, seen, control


#: the accepted ranges of the iteration options (a tolerance below round-off can never be met;
#: the iterations stop earlier when the corrections stall, photolib.adjustment.iterate)
MAX_ITERATIONS_RANGE = (1, 1000)
TOLERANCE_RANGE = (1e-16, 1e-2)


def _project_options(errors, data, units, photo_ids, point_ids):
    raw = data.get("options")
    options = dict(DEFAULT_OPTIONS)
    if raw is None:
        return options
    if not isinstance(raw, dict):
        errors.add("options", f"must be an object, got {_type_name(raw)}")
        return options
    _unknown_fields(errors, "options", raw, PROJECT_OPTIONS)
    if raw.get("datum") is not None:
        options["datum"] = _datum(errors, raw["datum"], photo_ids, point_ids)
    for key, (low, high), integer in (("max_iterations", MAX_ITERATIONS_RANGE, True),
                                      ("tolerance", TOLERANCE_RANGE, False)):
        value = _number_field(errors, "options", raw, key, required=False, positive=True, integer=integer)
        if value is not None and not low <= value <= high:
            errors.add("options", f"field {key!r} must lie between {low:g} and {high:g}, got {raw[key]}")
        elif value is not None:
            options[key] = int(value) if integer else value
    if raw.get("photo_coordinate_sigma") is not None:
        options["photo_coordinate_sigma"] = _sigma_field(errors, "options", raw, "photo_coordinate_sigma", 2,
                                                         units.photo_to_m)
    return options


def _known_id(errors, where, value, known, what="point"):
    """``value`` as the string of an id in ``known``, or None after recording what is wrong."""
    problem = _id_problem(value)
    if problem:
        errors.add(where, f"a {what} id {problem}")
        return None
    if str(value) not in known:
        errors.add(where, f"unknown {what} id {_quote(str(value))}")
        return None
    return str(value)


PHOTO_HOLD_PARTS = EXTERIOR_ANGLES + EXTERIOR_POSITION


@dataclass(frozen=True)
class DatumChoice:
    """How the free datum transformations are fixed.

    ``method`` "inner" (inner constraints on ``points``, None: all points) or
    "minimal" (``holds``: tuples (what, ids, parts) with what "point",
    "photo" or "distance", as in photolib.datum.Hold; photo parts use the
    file's names omega, phi, kappa, X, Y, Z).
    """
    method: str = "inner"
    points: tuple = None
    holds: tuple = ()

    def as_dict(self):
        if self.method == "inner":
            return "inner" if self.points is None else {"inner": list(self.points)}
        out = []
        for what, ids, parts in self.holds:
            if what == "distance":
                out.append({"distance": list(ids)})
            elif what == "point":
                out.append({"point": ids[0], "coordinates": "".join(parts)})
            else:
                out.append({"photo": ids[0], "parameters": list(parts)})
        return {"hold": out}


DEFAULT_OPTIONS = {"datum": DatumChoice(), "max_iterations": 20, "tolerance": 1e-8}


def _datum(errors, raw, photo_ids, point_ids):
    """``"inner"``, ``{"inner": [point ids]}`` or ``{"hold": [...]}`` -> :class:`DatumChoice`."""
    where = "options.datum"
    if raw == "inner":
        return DatumChoice()
    if isinstance(raw, str):
        errors.add(where, f"unknown datum {_quote(raw)}; use \"inner\", {{\"inner\": [point ids]}} or {{\"hold\": [...]}}")
        return DatumChoice()
    if not isinstance(raw, dict) or len(raw) != 1 or next(iter(raw)) not in ("inner", "hold"):
        errors.add(where, "must be \"inner\", {\"inner\": [point ids]} or {\"hold\": [...]}, got "
                   f"{_short(raw, 60)}")
        return DatumChoice()
    key, value = next(iter(raw.items()))
    if not isinstance(value, list) or not value:
        errors.add(where, f"field {key!r} must be a non-empty list, got {_short(value, 60)}")
        return DatumChoice()
    if key == "inner":
        ids = [_known_id(errors, f"{where} (inner constraints)", p, point_ids) for p in value]
        return DatumChoice("inner", tuple(p for p in ids if p is not None))
    holds = []
    for i, hold in enumerate(value):
        item = f"{where}.hold[{i}]"
        parsed = _hold(errors, item, hold, photo_ids, point_ids)
        if parsed is not None:
            holds.append(parsed)
    return DatumChoice("minimal", holds=tuple(holds))


def _hold(errors, where, hold, photo_ids, point_ids):
    kinds = [k for k in ("point", "photo", "distance") if isinstance(hold, dict) and k in hold]
    if len(kinds) != 1:
        errors.add(where, "must be {\"point\": id, \"coordinates\": \"XYZ\"}, {\"photo\": id, \"parameters\": [...]} "
                   f"or {{\"distance\": [id, id]}}, got {_short(hold, 60)}")
        return None
    what = kinds[0]
    if what == "distance":
        _unknown_fields(errors, where, hold, ("distance",))
        ids = hold["distance"]
        if not isinstance(ids, list) or len(ids) != 2:
            errors.add(where, f"a held distance needs two ids, got {_short(ids, 60)}")
            return None
        ids = [_known_id(errors, where, p, point_ids | photo_ids, "point or photo") for p in ids]
        return None if None in ids else ("distance", tuple(ids), ())
    if what == "point":
        _unknown_fields(errors, where, hold, ("point", "coordinates"))
        pid, parts = _known_id(errors, where, hold["point"], point_ids), hold.get("coordinates", "XYZ")
        if pid is None:
            return None
        if not isinstance(parts, str) or not parts or any(c not in "XYZ" for c in parts) or len(set(parts)) != len(parts):
            errors.add(where, f"coordinates must be letters of \"XYZ\", got {_short(parts)}")
            return None
        return ("point", (pid,), tuple(parts))
    _unknown_fields(errors, where, hold, ("photo", "parameters"))
    pid, parts = _known_id(errors, where, hold["photo"], photo_ids, "photo"), hold.get("parameters", list(PHOTO_HOLD_PARTS))
    if pid is None:
        return None
    if not isinstance(parts, list) or not parts or any(not isinstance(p, str) or p not in PHOTO_HOLD_PARTS
                                                       for p in parts):
        errors.add(where, f"parameters must be among {', '.join(PHOTO_HOLD_PARTS)}, got {_short(parts, 60)}")
        return None
    return ("photo", (pid,), tuple(parts))


def _photo_coordinates(errors, data, units, photo_ids, point_ids, options):
    out, seen, links = [], {}, []
    default_sigma = options.get("photo_coordinate_sigma")
    for i, raw in _object_list(errors, data, "photo_coordinates"):
        where = _label("photo_coordinates", i, raw, "photo", "point")
        _unknown_fields(errors, where, raw, PHOTO_COORDINATE_FIELDS)
        ok = True
        for key, known, what in (("photo", photo_ids, "photo"), ("point", point_ids, "point")):
            if key not in raw:
                errors.add(where, f"missing field {key!r}")
                ok = False
            elif _known_id(errors, where, raw[key], known, what) is None:
                ok = False
        if ok:
            links.append((str(raw["photo"]), str(raw["point"])))
        x = _number_field(errors, where, raw, "x")
        y = _number_field(errors, where, raw, "y")
        sigma = _sigma_field(errors, where, raw, "sigma", 2, units.photo_to_m)
        if raw.get("sigma") is None:            # absent or null: the default of the options
            if default_sigma is None:
                errors.add(where, "missing field 'sigma' (or set options.photo_coordinate_sigma)")
                ok = False
            sigma = default_sigma
        if not ok or x is None or y is None or sigma is None:
            continue
        key = (str(raw["photo"]), str(raw["point"]))
        if key in seen:
            errors.add(where, f"duplicate measurement: point {_quote(key[1])} on photo {_quote(key[0])} "
                       f"is already photo_coordinates[{seen[key]}]")
            continue
        seen[key] = i
        f = units.photo_to_m
        out.append(PhotoCoordinate(key[0], key[1], (x * f, y * f), tuple(s * f for s in sigma), index=i))
    return out, links


def _coverage(errors, photo_ids, point_ids, links, fully_controlled=()):
    """Each point on at least two photos (one for a full control point), each photo with three points.

    ``links`` are the (photo, point) pairs of the photo coordinates whose ids
    are known, whatever else is wrong with them (so one bad number does not
    cascade into coverage errors).
    """
    photos_of = {p: set() for p in point_ids}
    points_on = {p: set() for p in photo_ids}
    for photo, point in links:
        photos_of[point].add(photo)
        points_on[photo].add(point)
    for pid, i in point_ids.items():
        where = f"points[{i}] (id {_quote(pid, 40)})"
        seen_on = sorted(photos_of[pid])
        if not seen_on:
            errors.add(where, "a point on no photo: it has no photo_coordinates")
        elif len(seen_on) == 1 and pid not in fully_controlled:
            errors.add(where, f"observed on one photo only ({_quote(seen_on[0])}); an object point needs at least "
                       "two (or all three control coordinates)")
    for pid, i in photo_ids.items():
        n = len(points_on[pid])
        if n < 3:
            errors.add(f"photos[{i}] (id {_quote(pid, 40)})", f"has {n} photo coordinate{'s' if n != 1 else ''}; "
                       "at least 3 points are needed to fix its exterior orientation")


# ---------------------------------------------------------------------------
# The sequential form: photolib-model
# ---------------------------------------------------------------------------

MODEL_SECTIONS = ("format", "version", "title", "units", "sigma", "model_points", "camera_stations",
                  "control", "options")
MODEL_POINT_FIELDS = ("id", "x", "y", "z", "control")
CAMERA_STATION_FIELDS = ("id", "x", "y", "z")
MODEL_OPTIONS = ("up",)
DEFAULT_MODEL_OPTIONS = {"up": None}


def validate_model(data, source="<model>"):
    """Validate the parsed JSON of a ``photolib-model`` -> :class:`ModelProject`."""
    errors = _Errors(source)
    if not _check_header(errors, data, MODEL_FORMAT, MODEL_SECTIONS):
        errors.raise_if_any()
    units = _units(errors, data)
    sigma = _number_field(errors, "sigma", data, "sigma", positive=True, sigma_factor=units.to_m)
    model_points, point_control, seen = [], [], {}
    for section, is_camera in (("model_points", False), ("camera_stations", True)):
        for i, raw in _object_list(errors, data, section, required=not is_camera):
            where = _label(section, i, raw, "id")
            _unknown_fields(errors, where, raw, CAMERA_STATION_FIELDS if is_camera else MODEL_POINT_FIELDS)
            pid = _id_field(errors, where, raw)
            xyz = [_number_field(errors, where, raw, k) for k in "xyz"]
            if pid is not None and pid in seen:
                errors.add(where, f"duplicate id {_quote(pid)} (also {seen[pid][0]})")
                continue
            if pid is None:
                continue
            seen[pid] = (f"{section}[{i}]", is_camera)
            if raw.get("control") is not None:
                item = _point_control(errors, where, pid, raw["control"], units)
                if item is not None:
                    point_control.append((item, f"{section}[{i}].control"))
            if any(c is None for c in xyz) or sigma is None:
                continue
            model_points.append(ModelPoint(pid, tuple(c * units.to_m for c in xyz), sigma * units.to_m,
                                           camera_station=is_camera, index=i))
    if isinstance(data.get("model_points"), list) and not data["model_points"]:
        errors.add("model_points", "no model points")
    options = _model_options(errors, data)
    object_ids = {p for p, (_, camera) in seen.items() if not camera}
    camera_ids = {p for p, (_, camera) in seen.items() if camera}
    control, origin = _control_items(errors, data, units, object_ids, camera_ids)
    if not point_control and (data.get("control") is None or data.get("control") == []):
        errors.add("control", "no relative control (no 'control' items and no model point with 'control'): "
                   "there is nothing to orient the model with")
    errors.raise_if_any()
    return ModelProject(source=source, units=units, model_points=model_points,
                        control=[c for c, _ in point_control] + control,
                        control_origin=[w for _, w in point_control] + origin,
                        options=options, title=data.get("title") or "", sigma=sigma * units.to_m)


def _model_options(errors, data):
    raw = data.get("options")
    options = dict(DEFAULT_MODEL_OPTIONS)
    if raw is None:
        return options
    if not isinstance(raw, dict):
        errors.add("options", f"must be an object, got {_type_name(raw)}")
        return options
    _unknown_fields(errors, "options", raw, MODEL_OPTIONS)
    up = _vector_field(errors, "options", raw, "up", 3)
    if up is not None:
        if not any(up):
            errors.add("options", "field 'up' must not be the zero vector")
        else:
            options["up"] = up
    return options
