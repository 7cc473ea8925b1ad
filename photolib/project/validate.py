"""Project files: the validation of the two forms.

:func:`validate_project` (``photolib-project``, the simultaneous system) and
:func:`validate_model` (``photolib-model``, the sequential system; see
docs/project-format.md) check parsed JSON completely before anything is
computed and return the validated content of photolib.project.format (SI
units and radians).  They collect every problem and raise them together as
one :class:`ProjectError`, each line naming the file, the item (by position
and id) and what is wrong.
"""
from collections import Counter
from operator import itemgetter

from . import bulk
from .cameras import CALIBRATED, expand_cameras
from .checks import (Errors, id_field, id_problem, is_number, _label, number_field, object_list, quote, short,
                     sigma_field, text_field, type_name, unknown_fields, vector_field)
from .control_fields import BAD, control_items, _point_control
from .exclusions import flags, leave_out
from .format import (ANGLE_UNITS, CAMERA_STATION_FIELDS, DEFAULT_MODEL_OPTIONS, DEFAULT_OPTIONS,
                     EXTERIOR_ANGLES, EXTERIOR_POSITION, LENGTH_UNITS, MAX_ITERATIONS_RANGE, MODEL_FORMAT,
                     MODEL_OPTIONS, MODEL_POINT_FIELDS, MODEL_SECTIONS, PHOTO_COORDINATE_FIELDS, PHOTO_FIELDS,
                     PHOTO_HOLD_PARTS, POINT_FIELDS, PROJECT_FORMAT, PROJECT_OPTIONS, PROJECT_SECTIONS,
                     TOLERANCE_RANGE, VERSION, DatumChoice, ModelPoint, ModelProject, ObjectPoint, Photo,
                     PhotoCoordinate, Project, Units)

__all__ = ["validate_project", "validate_model"]


def _check_header(errors, data, expected_format, known_sections):
    if not isinstance(data, dict):
        errors.add("file", f"must hold one JSON object, got {type_name(data)}")
        return False
    fmt = data.get("format")
    if fmt != expected_format:
        other = {PROJECT_FORMAT: "adjust", MODEL_FORMAT: "orient"}.get(fmt) if isinstance(fmt, str) else None
        hint = f" (a {fmt!r} file is for `python -m photolib {other}`)" if other else ""
        errors.add("format", f"must be {expected_format!r}, got {short(fmt)}{hint}")
    version = data.get("version")
    if "version" not in data:
        errors.add("version", "missing field 'version'")
    elif not isinstance(version, int) or isinstance(version, bool) or version != VERSION:
        what = "" if is_number(version) else f" ({type_name(version)})"
        errors.add("version", f"unsupported version {short(version)}{what}; this photolib reads version {VERSION}")
    text_field(errors, "title", data, "title")
    unknown_fields(errors, "file", data, known_sections)
    return True


def _units(errors, data):
    raw = data.get("units")
    if raw is None:
        errors.add("units", "missing section 'units' (e.g. {\"length\": \"m\", \"photo_length\": \"mm\", \"angle\": \"deg\"})")
        return Units(unknown=("length", "photo_length", "angle"))
    if not isinstance(raw, dict):
        errors.add("units", f"must be an object, got {type_name(raw)}")
        return Units(unknown=("length", "photo_length", "angle"))
    unknown_fields(errors, "units", raw, ("length", "photo_length", "angle"))
    chosen, unknown = {}, []
    for key, table in (("length", LENGTH_UNITS), ("photo_length", LENGTH_UNITS), ("angle", ANGLE_UNITS)):
        value = raw.get(key)
        if value is None and key == "photo_length":
            value = chosen["length"]             # photo_length absent or null: the object-space unit
        if value is None:
            errors.add("units", f"missing field {key!r} (one of {', '.join(table)})")
        elif not isinstance(value, str):
            errors.add("units", f"field {key!r} must be a unit name (a string, one of {', '.join(table)}), "
                       f"got {type_name(value)} {short(value, 24)}")
        elif value not in table:
            errors.add("units", f"unknown {key.replace('_', ' ')} unit {short(value)}; known: {', '.join(table)}")
        if not isinstance(value, str) or value not in table:
            value = "m" if table is LENGTH_UNITS else "rad"
            unknown.append(key)
        chosen[key] = value
    return Units(**chosen, unknown=tuple(unknown))


def validate_project(data, source="<project>"):
    """Validate the parsed JSON of a ``photolib-project`` -> :class:`Project`.

    Raises ProjectError listing every problem found.
    """
    errors = Errors(source)
    if not _check_header(errors, data, PROJECT_FORMAT, PROJECT_SECTIONS):
        errors.raise_if_any()
    units = _units(errors, data)
    data = expand_cameras(errors, data)        # photos with a camera in the per-photo form (project/cameras.py)
    photos, photo_ids = _photos(errors, data, units)
    points, point_ids, point_control = _points(errors, data, units)
    for pid, i in point_ids.items():
        if pid in photo_ids:
            errors.add(f"points[{i}] (id {quote(pid)})", f"duplicate id {quote(pid)}: it is also the id of photos[{photo_ids[pid]}] "
                       "(photo ids name camera stations, so they must differ from point ids)")
    options = _project_options(errors, data, units, set(photo_ids), set(point_ids))
    observations, links = _photo_coordinates(errors, data, units, photo_ids, point_ids, options)
    control, origin = control_items(errors, data, units, set(point_ids), set(photo_ids))
    unused, checks = flags(errors, data)
    photos, observations, links, control, origin, checked, excluded = leave_out(
        errors, unused, checks, photos, observations, links, control, origin, _held_photos(options))
    photo_ids = {pid: i for pid, i in photo_ids.items() if i not in unused["photos"]}
    full = {c.points[0] for c, _ in point_control if all(v is not None for v in c.value)}
    full |= {c.points[0] for c in control if c.kind == "control_point" and all(v is not None for v in c.value)}
    _coverage(errors, photo_ids, point_ids, links, full,
              after=" once the entries with \"use\": false are left out" if excluded else "")
    errors.raise_if_any()
    control_points = [c for c, _ in point_control]
    calibrated = data.get(CALIBRATED) or {"photos": {}, "cameras": {}}
    for p in photos:
        p.camera = calibrated["photos"].get(p.id)
    return Project(source=source, units=units, photos=photos, points=points, photo_coordinates=observations,
                   cameras=_si_cameras(calibrated["cameras"], units.photo_to_m), control=control_points + control,
                   control_origin=[w for _, w in point_control] + origin,
                   options=options, title=data.get("title") or "", excluded=excluded,
                   checks=[c for c, _ in checked], check_origin=[w for _, w in checked])


def _si_cameras(cameras, s):
    """Calibrated cameras in metres of the photo: f, x0, y0 times s, k_n / s^2n, p / s (and their sigmas)."""
    factor = dict(zip(("f", "x0", "y0", "k1", "k2", "k3", "p1", "p2"), (s, s, s, s ** -2, s ** -4, s ** -6, 1 / s, 1 / s)))
    return {cid: {"values": [v * f for v, f in zip(c["values"], factor.values())], "free": list(c["free"]),
                  "sigma": {n: v * factor[n] for n, v in c["sigma"].items()}} for cid, c in cameras.items()}


def _held_photos(options):
    """The photo ids the datum holds name (checked against the excluded photos)."""
    return [ids[0] for what, ids, _ in options["datum"].holds if what == "photo"]


def _photos(errors, data, units):
    photos, seen = [], {}
    for i, raw in object_list(errors, data, "photos"):
        where = _label("photos", i, raw, "id")
        unknown_fields(errors, where, raw, PHOTO_FIELDS)
        pid = id_field(errors, where, raw)
        f = number_field(errors, where, raw, "focal_length", positive=True)
        pp = vector_field(errors, where, raw, "principal_point", 2)
        exterior = _exterior(errors, where, raw.get("exterior"), units)
        if pid is not None and pid in seen:
            errors.add(where, f"duplicate id {quote(pid)} (also photos[{seen[pid]}])")
            continue
        if pid is not None:
            seen[pid] = i
        if pid is None or f is None or exterior is BAD or (raw.get("principal_point") is not None and pp is None):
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
        errors.add(where, f"field 'exterior' must be an object with omega, phi, kappa, X, Y, Z, got {type_name(raw)}")
        return BAD
    unknown_fields(errors, where, raw, EXTERIOR_ANGLES + EXTERIOR_POSITION)
    values = {k: number_field(errors, f"{where} exterior", raw, k) for k in EXTERIOR_ANGLES + EXTERIOR_POSITION}
    if any(v is None for v in values.values()):
        return BAD
    return {k: v * (units.to_rad if k in EXTERIOR_ANGLES else units.to_m) for k, v in values.items()}


def _points(errors, data, units):
    valid = bulk.points(data.get("points"), units.to_m)
    if valid is not None:                      # the common case, checked as columns (photolib.project.bulk)
        points, seen, with_control = valid
        control = []
        for i, raw in with_control:
            item = _point_control(errors, _label("points", i, raw, "id"), raw["id"], raw["control"], units)
            if item is not None:
                control.append((item, f"points[{i}].control"))
        return points, seen, control
    points, control, seen = [], [], {}
    for i, raw in object_list(errors, data, "points"):
        where = _label("points", i, raw, "id")
        unknown_fields(errors, where, raw, POINT_FIELDS)
        pid = id_field(errors, where, raw)
        approx = vector_field(errors, where, raw, "approximate", 3)
        if pid is None:
            continue
        if pid in seen:
            errors.add(where, f"duplicate id {quote(pid)} (also points[{seen[pid]}])")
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


def _options_object(errors, data, defaults, allowed):
    """(the defaults, the file's options object or None): None when absent or not an object (reported)."""
    raw = data.get("options")
    if raw is not None and not isinstance(raw, dict):
        errors.add("options", f"must be an object, got {type_name(raw)}")
        raw = None
    if raw is not None:
        unknown_fields(errors, "options", raw, allowed)
    return dict(defaults), raw


def _project_options(errors, data, units, photo_ids, point_ids):
    options, raw = _options_object(errors, data, DEFAULT_OPTIONS, PROJECT_OPTIONS)
    if raw is None:
        return options
    if raw.get("datum") is not None:
        options["datum"] = _datum(errors, raw["datum"], photo_ids, point_ids)
    for key, (low, high), integer in (("max_iterations", MAX_ITERATIONS_RANGE, True),
                                      ("tolerance", TOLERANCE_RANGE, False)):
        value = number_field(errors, "options", raw, key, required=False, positive=True, integer=integer)
        if value is not None and not low <= value <= high:
            errors.add("options", f"field {key!r} must lie between {low:g} and {high:g}, got {raw[key]}")
        elif value is not None:
            options[key] = int(value) if integer else value
    if raw.get("photo_coordinate_sigma") is not None:
        options["photo_coordinate_sigma"] = sigma_field(errors, "options", raw, "photo_coordinate_sigma", 2,
                                                         units.photo_to_m)
    return options


def _known_id(errors, where, value, known, what="point"):
    """``value`` as the string of an id in ``known``, or None after recording what is wrong."""
    problem = id_problem(value)
    if problem:
        errors.add(where, f"a {what} id {problem}")
        return None
    if str(value) not in known:
        errors.add(where, f"unknown {what} id {quote(str(value))}")
        return None
    return str(value)


def _datum(errors, raw, photo_ids, point_ids):
    """``"inner"``, ``{"inner": [point ids]}`` or ``{"hold": [...]}`` -> :class:`DatumChoice`."""
    where = "options.datum"
    if raw == "inner":
        return DatumChoice()
    if isinstance(raw, str):
        errors.add(where, f"unknown datum {quote(raw)}; use \"inner\", {{\"inner\": [point ids]}} or {{\"hold\": [...]}}")
        return DatumChoice()
    if not isinstance(raw, dict) or len(raw) != 1 or next(iter(raw)) not in ("inner", "hold"):
        errors.add(where, "must be \"inner\", {\"inner\": [point ids]} or {\"hold\": [...]}, got "
                   f"{short(raw, 60)}")
        return DatumChoice()
    key, value = next(iter(raw.items()))
    if not isinstance(value, list) or not value:
        errors.add(where, f"field {key!r} must be a non-empty list, got {short(value, 60)}")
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
                   f"or {{\"distance\": [id, id]}}, got {short(hold, 60)}")
        return None
    what = kinds[0]
    if what == "distance":
        unknown_fields(errors, where, hold, ("distance",))
        ids = hold["distance"]
        if not isinstance(ids, list) or len(ids) != 2:
            errors.add(where, f"a held distance needs two ids, got {short(ids, 60)}")
            return None
        ids = [_known_id(errors, where, p, point_ids | photo_ids, "point or photo") for p in ids]
        return None if None in ids else ("distance", tuple(ids), ())
    if what == "point":
        unknown_fields(errors, where, hold, ("point", "coordinates"))
        pid, parts = _known_id(errors, where, hold["point"], point_ids), hold.get("coordinates", "XYZ")
        if pid is None:
            return None
        if not isinstance(parts, str) or not parts or any(c not in "XYZ" for c in parts) or len(set(parts)) != len(parts):
            errors.add(where, f"coordinates must be letters of \"XYZ\", got {short(parts)}")
            return None
        return ("point", (pid,), tuple(parts))
    unknown_fields(errors, where, hold, ("photo", "parameters"))
    pid, parts = _known_id(errors, where, hold["photo"], photo_ids, "photo"), hold.get("parameters", list(PHOTO_HOLD_PARTS))
    if pid is None:
        return None
    if not isinstance(parts, list) or not parts or any(not isinstance(p, str) or p not in PHOTO_HOLD_PARTS
                                                       for p in parts):
        errors.add(where, f"parameters must be among {', '.join(PHOTO_HOLD_PARTS)}, got {short(parts, 60)}")
        return None
    return ("photo", (pid,), tuple(parts))


def _photo_coordinates(errors, data, units, photo_ids, point_ids, options):
    valid = bulk.photo_coordinates(data.get("photo_coordinates"), units.photo_to_m, photo_ids, point_ids)
    if valid is not None:                      # the common case, checked as columns (photolib.project.bulk)
        return valid, [(o.photo, o.point) for o in valid]
    out, seen, links = [], {}, []
    default_sigma = options.get("photo_coordinate_sigma")
    for i, raw in object_list(errors, data, "photo_coordinates"):
        where = _label("photo_coordinates", i, raw, "photo", "point")
        unknown_fields(errors, where, raw, PHOTO_COORDINATE_FIELDS)
        ok = True
        for key, known, what in (("photo", photo_ids, "photo"), ("point", point_ids, "point")):
            if key not in raw:
                errors.add(where, f"missing field {key!r}")
                ok = False
            elif _known_id(errors, where, raw[key], known, what) is None:
                ok = False
        if ok:
            links.append((str(raw["photo"]), str(raw["point"])))
        x = number_field(errors, where, raw, "x")
        y = number_field(errors, where, raw, "y")
        sigma = sigma_field(errors, where, raw, "sigma", 2, units.photo_to_m)
        if raw.get("sigma") is None:            # absent or null: the default of the options
            if default_sigma is None:
                errors.add(where, "missing field 'sigma' (or set options.photo_coordinate_sigma)")
                ok = False
            sigma = default_sigma
        if not ok or x is None or y is None or sigma is None:
            continue
        key = (str(raw["photo"]), str(raw["point"]))
        if key in seen:
            errors.add(where, f"duplicate measurement: point {quote(key[1])} on photo {quote(key[0])} "
                       f"is already photo_coordinates[{seen[key]}]")
            continue
        seen[key] = i
        f = units.photo_to_m
        out.append(PhotoCoordinate(key[0], key[1], (x * f, y * f), tuple(s * f for s in sigma), index=i))
    return out, links


def _coverage(errors, photo_ids, point_ids, links, fully_controlled=(), after=""):
    """Each point on at least two photos (one for a full control point), each photo with three points.

    ``links`` are the (photo, point) pairs of the photo coordinates whose ids
    are known, whatever else is wrong with them (so one bad number does not
    cascade into coverage errors).
    """
    links = set(links)
    photos_of = Counter(map(itemgetter(1), links))         # the number of photos each point is on
    points_on = Counter(map(itemgetter(0), links))
    photo_of = None
    for pid, i in point_ids.items():
        where = f"points[{i}] (id {quote(pid, 40)})"
        n = photos_of[pid]
        if not n:
            errors.add(where, "a point on no photo: it has no photo_coordinates" + after)
        elif n == 1 and pid not in fully_controlled:
            photo_of = photo_of or {point: photo for photo, point in links}
            errors.add(where, f"observed on one photo only ({quote(photo_of[pid])}){after}; an object point needs "
                       "at least two (or all three control coordinates)")
    for pid, i in photo_ids.items():
        n = points_on[pid]
        if n < 3:
            errors.add(f"photos[{i}] (id {quote(pid, 40)})", f"has {n} photo coordinate{'s' if n != 1 else ''}"
                       f"{after}; at least 3 points are needed to fix its exterior orientation")


def validate_model(data, source="<model>"):
    """Validate the parsed JSON of a ``photolib-model`` -> :class:`ModelProject`."""
    errors = Errors(source)
    if not _check_header(errors, data, MODEL_FORMAT, MODEL_SECTIONS):
        errors.raise_if_any()
    units = _units(errors, data)
    sigma = number_field(errors, "sigma", data, "sigma", positive=True, sigma_factor=units.to_m)
    model_points, point_control, seen = [], [], {}
    for section, is_camera in (("model_points", False), ("camera_stations", True)):
        for i, raw in object_list(errors, data, section, required=not is_camera):
            where = _label(section, i, raw, "id")
            unknown_fields(errors, where, raw, CAMERA_STATION_FIELDS if is_camera else MODEL_POINT_FIELDS)
            pid = id_field(errors, where, raw)
            xyz = [number_field(errors, where, raw, k) for k in "xyz"]
            if pid is not None and pid in seen:
                errors.add(where, f"duplicate id {quote(pid)} (also {seen[pid][0]})")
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
    control, origin = control_items(errors, data, units, object_ids, camera_ids)
    if not point_control and (data.get("control") is None or data.get("control") == []):
        errors.add("control", "no relative control (no 'control' items and no model point with 'control'): "
                   "there is nothing to orient the model with")
    errors.raise_if_any()
    return ModelProject(source=source, units=units, model_points=model_points,
                        control=[c for c, _ in point_control] + control,
                        control_origin=[w for _, w in point_control] + origin,
                        options=options, title=data.get("title") or "", sigma=sigma * units.to_m)


def _model_options(errors, data):
    options, raw = _options_object(errors, data, DEFAULT_MODEL_OPTIONS, MODEL_OPTIONS)
    if raw is None:
        return options
    up = vector_field(errors, "options", raw, "up", 3)
    if up is not None:
        if not any(up):
            errors.add("options", "field 'up' must not be the zero vector")
        else:
            options["up"] = up
    return options
