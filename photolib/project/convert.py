"""Validated project files to and from the systems: a Project as a Bundle (datum choice included), a
model file as the sequential model, simulated missions and stereo models as project files."""
from ..simultaneous import datum
from ..simultaneous.bundle import Bundle
from .format import (DEFAULT_MODEL_OPTIONS, DEFAULT_OPTIONS, EXTERIOR_ANGLES, EXTERIOR_POSITION,
                     LENGTH_VALUED, MODEL_FORMAT, PROJECT_FORMAT, VERSION, DatumChoice, ModelPoint,
                     ModelProject, ObjectPoint, Photo, PhotoCoordinate, Project, Units)

__all__ = ["project_to_dict", "model_to_dict", "project_from_mission", "model_from_stereo", "to_bundle",
    "bundle_datum"]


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
    """A :class:`Project` holding a simulated :class:`photolib.simulation.mission.Mission`.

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
    """A :class:`ModelProject` holding a simulated :class:`photolib.simulation.stereo.StereoModel`.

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


def to_bundle(project):
    """A :class:`photolib.simultaneous.bundle.Bundle` holding a validated :class:`Project` (SI units)."""
    bundle = Bundle()
    for cid, c in project.cameras.items():              # self-calibration (photolib.simultaneous.calibration)
        v = c["values"]
        bundle.add_camera(cid, v[0], v[1:3], dict(zip(("k1", "k2", "k3", "p1", "p2"), v[3:])), c["free"], c["sigma"])
    for p in project.photos:
        exterior = None if p.exterior is None else [p.exterior[k] for k in EXTERIOR_ANGLES + EXTERIOR_POSITION]
        if p.camera is not None:
            bundle.add_photo(p.id, exterior=exterior, camera=p.camera)
        else:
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
    """The ``datum`` argument of :meth:`photolib.simultaneous.bundle.Bundle.adjust` for a :class:`DatumChoice`."""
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
