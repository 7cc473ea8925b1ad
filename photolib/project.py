"""Project files: your own photographs and relative control, as JSON.

Two forms, both read with the standard library (see docs/project-format.md):

* ``photolib-project`` — the simultaneous system (bundle adjustment,
  Eq. (26)-(54)): photos with interior orientation, object points, photo
  coordinates, relative-control items, options;
* ``photolib-model`` — the sequential system (absolute orientation, Eq. (1)-
  (25)): the model coordinates of a relatively oriented model and the
  relative control that orients it.

:func:`read_project` validates a file completely *before* anything is
computed; every problem found is collected and raised together as one
:class:`ProjectError`, each line naming the file, the item (by position and
id) and what is wrong.  Inside the library every length is in metres and
every angle in radians; the ``units`` of the file say how to convert.

The formats' vocabulary, the validated content and the validation live in
photolib.project_validate; everything is importable from here.
"""
import json
import os
from pathlib import Path
import stat

from .project_validate import (  # noqa: F401  (re-exported: the public face of project files)
    ANGLE_UNITS, ANGLE_VALUED, AXES, CAMERA_KINDS, CAMERA_STATION_FIELDS, COMMENT_KEYS, CONTROL_FIELDS,
    DEFAULT_MODEL_OPTIONS, DEFAULT_OPTIONS, EXTERIOR_ANGLES, EXTERIOR_POSITION, LENGTH_UNITS, LENGTH_VALUED,
    MODEL_FORMAT, MODEL_OPTIONS, MODEL_POINT_FIELDS, MODEL_SECTIONS, NO_VALUE, PHOTO_COORDINATE_FIELDS,
    PHOTO_FIELDS, PHOTO_HOLD_PARTS, POINT_FIELDS, PROJECT_FORMAT, PROJECT_OPTIONS, PROJECT_SECTIONS,
    RESULT_FORMAT, VALUE_REQUIRED, VERSION, DatumChoice, ModelPoint, ModelProject, ObjectPoint, Photo,
    PhotoCoordinate, Project, ProjectError, Units, validate_model, validate_project,
)

__all__ = [
    "PROJECT_FORMAT", "MODEL_FORMAT", "RESULT_FORMAT", "VERSION",
    "LENGTH_UNITS", "ANGLE_UNITS", "ProjectError", "Units",
    "Photo", "ObjectPoint", "PhotoCoordinate", "Project", "DatumChoice",
    "ModelPoint", "ModelProject",
    "read_project", "read_model", "read_any", "validate_project", "validate_model",
    "write_json_atomic", "write_text_atomic", "write_outputs", "format_json", "load_json",
    "project_to_dict", "model_to_dict", "project_from_mission", "model_from_stereo",
    "to_bundle", "bundle_datum",
]


# ---------------------------------------------------------------------------
# Reading
# ---------------------------------------------------------------------------

#: the largest input file read, in MB (megabytes of 10^6 bytes); the environment variable
#: PHOTOLIB_MAX_INPUT_MB sets another limit
MAX_INPUT_MB = 512
#: the deepest nesting of lists and objects accepted (a project needs 5)
MAX_NESTING = 64
#: integers with more digits than this are read as floats (and then found too large)
MAX_INTEGER_DIGITS = 300


def max_input_bytes():
    """The input size limit in bytes: PHOTOLIB_MAX_INPUT_MB (if set) or MAX_INPUT_MB."""
    text = os.environ.get("PHOTOLIB_MAX_INPUT_MB", "").strip()
    try:
        megabytes = float(text) if text else MAX_INPUT_MB
    except ValueError:
        megabytes = MAX_INPUT_MB
    return int(megabytes * 1e6) if megabytes > 0 else int(MAX_INPUT_MB * 1e6)


def _read_input(path):
    """The text of a regular file of at most :func:`max_input_bytes`, or ProjectError."""
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise ProjectError(path, [f"{path}: file not found"]) from None
    except (OSError, ValueError) as exc:
        raise ProjectError(path, [f"{path}: cannot read the file: {exc}"]) from None
    if not stat.S_ISREG(info.st_mode):
        what = "a folder" if stat.S_ISDIR(info.st_mode) else "a device, pipe or socket"
        raise ProjectError(path, [f"{path}: is {what}, not a regular file; give the path of a project file"])
    limit = max_input_bytes()
    too_big = ProjectError(path, [f"{path}: the file is larger than the input limit of {limit / 1e6:g} MB "
                                  "(set the environment variable PHOTOLIB_MAX_INPUT_MB to raise it)"])
    if info.st_size > limit:
        raise too_big
    try:
        with open(path, "rb") as stream:
            data = stream.read(limit + 1)
    except OSError as exc:
        raise ProjectError(path, [f"{path}: cannot read the file: {exc}"]) from None
    if len(data) > limit:
        raise too_big
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ProjectError(path, [f"{path}: cannot read the file: not UTF-8 text ({exc.reason} at byte "
                                  f"{exc.start})"]) from None


def _parse_int(text):
    """A JSON integer; a huge one as a float (infinite beyond 1e308, reported by the validation)."""
    return int(text) if len(text.lstrip("-")) <= MAX_INTEGER_DIGITS else float(text)


def _nesting_depth(value):
    """The depth of nested lists and objects of parsed JSON, without recursion."""
    if not isinstance(value, (list, dict)):
        return 0
    deepest, stack = 1, [(value, 1)]
    while stack:
        item, depth = stack.pop()
        deepest = max(deepest, depth)
        if depth > MAX_NESTING:
            break
        for child in (item.values() if isinstance(item, dict) else item):
            if isinstance(child, (list, dict)):
                stack.append((child, depth + 1))
    return deepest


def load_json(path):
    """The parsed JSON of ``path``; raises ProjectError on unreadable, oversized or malformed text.

    Only a regular file of at most :func:`max_input_bytes` is read; integers
    of any length, nesting deeper than MAX_NESTING and duplicate keys are
    errors naming the file, never a crash.
    """
    path = Path(path)
    text = _read_input(path)
    too_deep = f"{path}: lists and objects nested deeper than {MAX_NESTING} levels (a project needs 5)"
    try:
        data = json.loads(text, object_pairs_hook=_no_duplicate_keys, parse_int=_parse_int)
    except _DuplicateKey as exc:
        raise ProjectError(path, [f"{path}: {exc}"]) from None
    except json.JSONDecodeError as exc:
        raise ProjectError(path, [f"{path}: not valid JSON: {exc.msg} at line {exc.lineno}, "
                                  f"column {exc.colno}"]) from None
    except RecursionError:
        raise ProjectError(path, [too_deep]) from None
    except (ValueError, MemoryError) as exc:
        raise ProjectError(path, [f"{path}: cannot parse the JSON: {type(exc).__name__}: {str(exc)[:200]}"]) from None
    if _nesting_depth(data) > MAX_NESTING:
        raise ProjectError(path, [too_deep])
    return data


class _DuplicateKey(ValueError):
    pass


def _no_duplicate_keys(pairs):
    out = {}
    for key, value in pairs:
        if key in out:
            near = json.dumps(dict(pairs[:4]), ensure_ascii=True, default=str)[:80] if len(pairs) < 10_000 else ""
            raise _DuplicateKey(f"field {key!r} appears twice in the same object" + (f" (near {near})" if near else ""))
        out[key] = value
    return out


def read_project(path):
    """Read and validate a ``photolib-project`` file -> :class:`Project`."""
    return validate_project(load_json(path), source=str(path))


def read_model(path):
    """Read and validate a ``photolib-model`` file -> :class:`ModelProject`."""
    return validate_model(load_json(path), source=str(path))


def read_any(path):
    """A :class:`Project` or :class:`ModelProject`, by the file's ``format`` field."""
    data = load_json(path)
    if isinstance(data, dict) and data.get("format") == MODEL_FORMAT:
        return validate_model(data, source=str(path))
    return validate_project(data, source=str(path))


# ---------------------------------------------------------------------------
# Writing: complete or not at all
# ---------------------------------------------------------------------------

def write_text_atomic(path, text):
    """Write ``text`` to ``path`` completely or not at all (see :func:`write_outputs`)."""
    return write_outputs({path: text})[0]


def format_json(data):
    """JSON text of a dict, one line per top-level field and per entry of a list section.

    Small and readable (one photo, point or measurement per line) and still
    plain JSON; NaN and infinity are refused (ValueError).
    """
    def one(value):
        return json.dumps(value, allow_nan=False, ensure_ascii=False)

    lines = []
    for key, value in data.items():
        if isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            body = ",\n".join(f"  {one(v)}" for v in value)
            lines.append(f" {one(key)}: [\n{body}\n ]")
        else:
            lines.append(f" {one(key)}: {one(value)}")
    return "{\n" + ",\n".join(lines) + "\n}\n"


def write_outputs(outputs, protect=()):
    """Write several files all together or none: {path: str or bytes}.

    The paths are checked first (photolib.output_files.plan_outputs: new or
    regular files, no two the same, none in ``protect``, the input files:
    an OutputError, a ValueError, before anything is written); each file is
    written to a temporary file in its own folder and all are renamed into
    place only when all are complete.
    """
    from .output_files import plan_outputs, write_planned
    named = {str(path): content for path, content in outputs.items()}
    plan = plan_outputs({name: name for name in named}, protect=protect)
    return write_planned(plan, named)


def write_json_atomic(path, data):
    """Write ``data`` as JSON (:func:`format_json`), completely or not at all (NaN is refused)."""
    return write_text_atomic(path, format_json(data))


# ---------------------------------------------------------------------------
# Back to the file form (SI -> the units of the file)
# ---------------------------------------------------------------------------

def _control_to_dict(item, units):
    """One control item in the file's units (the inverse of :func:`_control_item`)."""
    out = {"type": item.kind, "points": list(item.points)}
    if item.kind == "control_point":
        out["value"] = [None if c is None else c / units.to_m for c in item.value]
        if item.sigma is not None:
            sig = item.sigma if isinstance(item.sigma, (tuple, list)) else (item.sigma,) * 3
            out["sigma"] = [None if s is None else s / units.to_m for s in sig]
    else:
        factor = units.to_m if item.kind in LENGTH_VALUED else units.to_rad
        if item.value is not None:
            out["value"] = float(item.value) / factor
        if item.sigma is not None:
            out["sigma"] = float(item.sigma) / factor
    if item.name and item.name != f"{item.kind}({', '.join(map(str, item.points))})":
        out["name"] = item.name
    if item.axis:
        out["axis"] = item.axis
    return out


def _point_control_to_dict(item, units):
    raw = _control_to_dict(item, units)
    out = dict(zip("XYZ", raw["value"]))
    if "sigma" in raw:
        sig = raw["sigma"]
        out["sigma"] = sig[0] if len(set(sig)) == 1 else sig
    return out


def _own_control_points(items):
    """{point id: item} of the control points that go into their point's ``control`` field.

    A control point keeps its own entry in ``control`` when it has a name of
    its own (e.g. "apex_origin"), so that the name survives the round trip.
    """
    own = {}
    for c in items:
        if c.kind == "control_point" and c.name in (f"control point {c.points[0]}", f"control_point({c.points[0]})"):
            own.setdefault(c.points[0], c)
    return own


def _sigma_to_file(sigma, factor):
    values = [float(s) / factor for s in sigma]
    return values[0] if len(set(values)) == 1 else values


def project_to_dict(project):
    """The JSON-ready ``photolib-project`` dict of a :class:`Project`, in ``project.units``.

    Control points go into their point's ``control`` field; every other item
    into ``control``.  ``validate_project(project_to_dict(p))`` gives ``p``
    back (to round-off of the unit conversion).
    """
    u = project.units
    own = _own_control_points(project.control)
    photos = []
    for p in project.photos:
        entry = {"id": p.id, "focal_length": p.focal_length / u.photo_to_m,
                 "principal_point": [c / u.photo_to_m for c in p.principal_point]}
        if p.exterior is not None:
            entry["exterior"] = {k: p.exterior[k] / (u.to_rad if k in EXTERIOR_ANGLES else u.to_m)
                                 for k in EXTERIOR_ANGLES + EXTERIOR_POSITION}
        photos.append(entry)
    points = []
    for p in project.points:
        entry = {"id": p.id}
        if p.approximate is not None:
            entry["approximate"] = [c / u.to_m for c in p.approximate]
        if p.id in own:
            entry["control"] = _point_control_to_dict(own[p.id], u)
        points.append(entry)
    observations = [{"photo": o.photo, "point": o.point, "x": o.xy[0] / u.photo_to_m, "y": o.xy[1] / u.photo_to_m,
                     "sigma": _sigma_to_file(o.sigma, u.photo_to_m)} for o in project.photo_coordinates]
    out = {"format": PROJECT_FORMAT, "version": VERSION}
    if project.title:
        out["title"] = project.title
    out.update({"units": {"length": u.length, "photo_length": u.photo_length, "angle": u.angle},
                "photos": photos, "points": points, "photo_coordinates": observations,
                "control": [_control_to_dict(c, u) for c in project.control
                            if not (c.kind == "control_point" and own.get(c.points[0]) is c)],
                "options": _options_to_dict(project.options)})
    return out


def _options_to_dict(options):
    out = {k: options[k] for k in ("max_iterations", "tolerance") if k in options}
    out["datum"] = options.get("datum", DatumChoice()).as_dict()
    return out


def model_to_dict(model):
    """The JSON-ready ``photolib-model`` dict of a :class:`ModelProject`."""
    u = model.units
    own = _own_control_points(model.control)
    out = {"format": MODEL_FORMAT, "version": VERSION}
    if model.title:
        out["title"] = model.title
    out["units"] = {"length": u.length, "angle": u.angle}
    out["sigma"] = model.sigma / u.to_m
    points, cameras = [], []
    for p in model.model_points:
        entry = {"id": p.id, "x": p.xyz[0] / u.to_m, "y": p.xyz[1] / u.to_m, "z": p.xyz[2] / u.to_m}
        if p.id in own and not p.camera_station:
            entry["control"] = _point_control_to_dict(own[p.id], u)
        (cameras if p.camera_station else points).append(entry)
    out["model_points"] = points
    if cameras:
        out["camera_stations"] = cameras
    out["control"] = [_control_to_dict(c, u) for c in model.control
                      if not (c.kind == "control_point" and own.get(c.points[0]) is c)]
    if model.options.get("up") is not None:
        out["options"] = {"up": list(model.options["up"])}
    return out


def project_from_mission(mission, control=None, title="", units=None, options=None, exterior=None,
                         approximate=None):
    """A :class:`Project` holding a simulated :class:`photolib.mission.Mission`.

    ``control`` the items to keep (default all of ``mission.control``);
    ``exterior`` optional {photo_id: (omega, phi, kappa, X, Y, Z)} approximate
    exterior orientations and ``approximate`` {point_id: (X, Y, Z)} approximate
    point coordinates to write (default none: the adjustment finds its
    own).  Photo coordinates carry ``mission.sigma_photo``.
    """
    units = units or Units("m", "mm", "deg")
    photos = []
    for k, pid in enumerate(mission.photo_ids):
        f, x0, y0 = (float(v) for v in mission.photos[pid].interior)
        ext = None
        if exterior is not None and pid in exterior:
            ext = dict(zip(EXTERIOR_ANGLES + EXTERIOR_POSITION, (float(v) for v in exterior[pid])))
        photos.append(Photo(pid, f, (x0, y0), ext, index=k))
    approximate = approximate or {}
    points = [ObjectPoint(j, None if j not in approximate else tuple(float(c) for c in approximate[j]), index=i)
              for i, j in enumerate(mission.point_ids)]
    sigma = (float(mission.sigma_photo),) * 2
    observations = [PhotoCoordinate(mission.photo_ids[k], mission.point_ids[j], (float(x), float(y)), sigma, index=n)
                    for n, (k, j, (x, y)) in enumerate(zip(mission.photo_index, mission.point_index, mission.xy))]
    items = list(mission.control if control is None else control)
    return Project(source="<simulated>", units=units, photos=photos, points=points, photo_coordinates=observations,
                   control=items, control_origin=[f"control[{i}]" for i in range(len(items))],
                   options={**DEFAULT_OPTIONS, **(options or {})}, title=title)


def model_from_stereo(stereo, title="", units=None, up=None):
    """A :class:`ModelProject` holding a simulated :class:`photolib.simulate.StereoModel`.

    Every model coordinate carries ``stereo.sigma`` (which must be > 0);
    camera stations used by the control are written too.
    """
    units = units or Units("m", "m", "deg")
    if not stereo.sigma > 0:
        raise ValueError("model_from_stereo: the stereo model has no noise (sigma 0); "
                         "a model file needs a positive standard deviation")
    points = [ModelPoint(pid, tuple(float(c) for c in xyz), float(stereo.sigma), index=i)
              for i, (pid, xyz) in enumerate(stereo.model_points.items())]
    points += [ModelPoint(pid, tuple(float(c) for c in xyz), float(stereo.sigma), camera_station=True, index=i)
               for i, (pid, xyz) in enumerate(stereo.camera_stations.items())]
    items = list(stereo.items)
    return ModelProject(source="<simulated>", units=units, model_points=points, control=items,
                        control_origin=[f"control[{i}]" for i in range(len(items))],
                        options={**DEFAULT_MODEL_OPTIONS, "up": up}, title=title, sigma=float(stereo.sigma))


# ---------------------------------------------------------------------------
# To the systems
# ---------------------------------------------------------------------------

def to_bundle(project):
    """A :class:`photolib.bundle.Bundle` holding a validated :class:`Project` (SI units)."""
    from .bundle import Bundle
    bundle = Bundle()
    for p in project.photos:
        exterior = None if p.exterior is None else [p.exterior[k] for k in EXTERIOR_ANGLES + EXTERIOR_POSITION]
        bundle.add_photo(p.id, p.focal_length, p.principal_point, exterior=exterior)
    for q in project.points:
        bundle.add_point(q.id, q.approximate)
    obs = project.photo_coordinates
    if obs:
        bundle.add_observations([o.photo for o in obs], [o.point for o in obs],
                                [o.xy for o in obs], [o.sigma for o in obs])
    for item in project.control:
        bundle.add_control(item)
    return bundle


def bundle_datum(choice):
    """The ``datum`` argument of :meth:`photolib.bundle.Bundle.adjust` for a :class:`DatumChoice`."""
    from . import datum
    if choice.method == "inner":
        return "inner" if choice.points is None else datum.InnerConstraints(points=list(choice.points))
    holds = []
    for what, ids, parts in choice.holds:
        if what == "point":
            holds.append(datum.hold_point(ids[0], "".join(parts)))
        elif what == "photo":
            names = {"X": "Xc", "Y": "Yc", "Z": "Zc"}
            holds.append(datum.hold_photo(ids[0], tuple(names.get(p, p) for p in parts)))
        else:
            holds.append(datum.hold_distance(*ids))
    return holds
