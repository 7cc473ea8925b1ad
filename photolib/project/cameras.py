"""The ``cameras`` block of a project file: digital cameras in pixels, with lens distortion.

A photo names its camera (``"camera": "C1"``) instead of giving ``focal_length`` and
``principal_point``; several photos share one camera.  Before the rest of the file is validated,
:func:`expand_cameras` turns each such photo into the per-photo form (the camera's principal
distance and principal point in the file's ``photo_length``) and its photo coordinates into
ideal photo coordinates in ``photo_length``: pixels to photo coordinates by the pixel convention
below, then the camera's known distortion removed (Newton on the generated Brown model,
photolib/symbolic/cameras.py).  The rest of photolib sees a pinhole camera per photo.

Pixel convention (docs/project-format.md): pixel coordinates (u, v) have u to the right along a
row and v down a column; the centre of the first (top-left) pixel is (0, 0), so the image spans
-0.5 .. width - 0.5.  Photo coordinates have their origin at the image centre
((width - 1)/2, (height - 1)/2), x to the right and y up:
    x = (u - (width - 1)/2) pitch,    y = -(v - (height - 1)/2) pitch.

Models: ``pinhole``; ``brown`` (k1, k2, k3, p1, p2 in photo units about the principal point);
``opencv`` (k1, k2, p1, p2, k3 on normalized coordinates, converted to Brown:
k1_B = k1/f^2, k2_B = k2/f^4, k3_B = k3/f^6, p1_B = p2/f, p2_B = -p1/f).
A parameter is a number (known), ``{"value": v, "free": true}`` (estimated from v) or
``{"value": v, "sigma": s}`` (v observed with the a priori sigma s).  A camera with a free or
observed parameter is *calibrated*: its photos keep the camera (``CALIBRATED`` in the returned
data: {camera id: {"values": Brown (8,) in photo_length, "free": names, "sigma": {name: s}},
"photos": {photo id: camera id}}) and their photo coordinates are only converted from pixels;
the bundle estimates its parameters (self-calibration, photolib.simultaneous.calibration).
"""
import numpy as np

from ..generated.cameras import brown_collinearity
from .checks import check_number, id_field, number_field, object_list, quote, short, type_name, unknown_fields, _label

__all__ = ["CAMERA_FIELDS", "MODELS", "CALIBRATED", "expand_cameras", "pixels_to_photo", "undistort"]

CAMERA_FIELDS = ("id", "model", "unit", "width", "height", "pixel_pitch", "sensor_size", "principal_distance",
                 "principal_point", "distortion")
MODELS = {"pinhole": (), "brown": ("k1", "k2", "k3", "p1", "p2"), "opencv": ("k1", "k2", "p1", "p2", "k3")}
UNITS = ("px", "photo_length")
NEWTON_STEPS = 30
CALIBRATED = "_calibrated_cameras"        # the key of the calibrated cameras in expand_cameras's data
BROWN = ("f", "x0", "y0", "k1", "k2", "k3", "p1", "p2")


def pixels_to_photo(uv, width, height, pitch):
    """Photo coordinates (x right, y up, origin at the image centre) of pixel coordinates (u right, v down)."""
    uv = np.asarray(uv, dtype=float)
    return np.stack([(uv[..., 0] - (width - 1) / 2) * pitch, -(uv[..., 1] - (height - 1) / 2) * pitch], axis=-1)


def brown_of_opencv(f, k1, k2, p1, p2, k3):
    """OpenCV's coefficients as Brown's (photolib/symbolic/cameras.py), f the principal distance in photo units."""
    return k1 / f**2, k2 / f**4, k3 / f**6, p2 / f, -p1 / f


def undistort(xy, f, principal_point, brown):
    """Ideal photo coordinates x0 + xb of measured ones x = x0 + xb + Delta(xb) (Brown, Newton's method).

    The ray (xb, yb, -f) in the camera frame projects to xb by Eq. (26), so the generated
    brown_collinearity at the identity attitude gives F = x - (x0 + xb + Delta(xb)) and its
    Jacobian with respect to xb (the object point's first two coordinates).  Returns
    (ideal coordinates, converged flags).
    """
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    n = len(xy)
    camera = np.broadcast_to(np.r_[f, principal_point, brown], (n, 8))
    exterior, attitude = np.zeros((n, 6)), np.broadcast_to(np.eye(3).ravel(), (n, 9))
    ideal = xy - principal_point
    for _ in range(NEWTON_STEPS):
        ray = np.column_stack([ideal, np.full(n, -f)])
        F, J = brown_collinearity(exterior, ray, xy, camera, attitude)
        ideal = ideal - np.linalg.solve(J["object_point"][:, :, :2], F[..., None])[..., 0]
    F, _ = brown_collinearity(exterior, np.column_stack([ideal, np.full(n, -f)]), xy, camera, attitude)
    converged = np.all(np.abs(F) <= 1e-9 * f, axis=1)
    return ideal + principal_point, converged


def _parameter(errors, where, raw, key, required=True, positive=False, states=None, name=None):
    """A camera parameter's value: a number (known), or free / with an a priori sigma (``states[name]`` set to
    "free" or the sigma, in the parameter's own unit)."""
    if key not in raw or raw[key] is None:
        if required:
            errors.add(where, f"missing field {key!r}")
        return None
    value = raw[key]
    if isinstance(value, dict):
        unknown_fields(errors, f"{where} {key}", value, ("value", "free", "sigma"))
        if value.get("free") is not True and "sigma" not in value or (value.get("free") and "sigma" in value):
            errors.add(where, f"field {key!r} must be a number, {{\"value\": v, \"free\": true}} or "
                       f"{{\"value\": v, \"sigma\": s}}, got {short(value, 60)}")
            return None
        number = check_number(errors, where, f"field {key!r} value", value.get("value"), positive=positive)
        sigma = None if value.get("free") else check_number(errors, where, f"field {key!r} sigma", value["sigma"],
                                                             positive=True)
        if not value.get("free") and sigma is None:
            return None
        if states is not None:
            states[name or key] = "free" if value.get("free") else sigma
        return number
    return check_number(errors, where, f"field {key!r}", value, positive=positive)


def _pitch(errors, where, raw, width, height):
    if ("pixel_pitch" in raw) == ("sensor_size" in raw):
        errors.add(where, "give exactly one of 'pixel_pitch' (photo_length per pixel) or 'sensor_size' "
                   "([width, height] in photo_length)")
        return None
    if "pixel_pitch" in raw:
        return number_field(errors, where, raw, "pixel_pitch", positive=True)
    size = raw["sensor_size"]
    if not isinstance(size, list) or len(size) != 2:
        errors.add(where, f"field 'sensor_size' must be [width, height] in photo_length, got {short(size)}")
        return None
    w, h = (check_number(errors, where, f"sensor_size[{k}]", v, positive=True) for k, v in enumerate(size))
    if None in (w, h, width, height):
        return None
    if abs(w / width - h / height) > 1e-3 * w / width:
        errors.add(where, f"sensor_size {size} and {width} x {height} pixels give non-square pixels "
                   f"({w / width:.6g} x {h / height:.6g}); only square pixels are supported")
        return None
    return w / width


def _camera(errors, where, raw):
    """{id, unit, width, height, pitch, f, principal_point, brown} in the file's photo_length, or None."""
    unknown_fields(errors, where, raw, CAMERA_FIELDS)
    cid = id_field(errors, where, raw)
    model = raw.get("model", "pinhole")
    if model not in MODELS:
        errors.add(where, f"unknown model {short(model)}; known: {', '.join(MODELS)}")
        return cid, None
    unit = raw.get("unit", "photo_length")
    if unit not in UNITS:
        errors.add(where, f"field 'unit' must be \"px\" or \"photo_length\", got {short(unit)}")
        return cid, None
    width = number_field(errors, where, raw, "width", required=unit == "px", positive=True, integer=True)
    height = number_field(errors, where, raw, "height", required=unit == "px", positive=True, integer=True)
    pitch = _pitch(errors, where, raw, width, height) if unit == "px" or "pixel_pitch" in raw or "sensor_size" in raw \
        else None
    states = {}
    f = _parameter(errors, where, raw, "principal_distance", positive=True, states=states, name="f")
    pp_raw = raw.get("principal_point")
    pp = None
    if pp_raw is not None and (not isinstance(pp_raw, list) or len(pp_raw) != 2):
        errors.add(where, f"field 'principal_point' must be a list of 2 numbers, got {short(pp_raw, 60)}")
    elif pp_raw is not None:
        pp = [_parameter(errors, where, {"principal_point": v}, "principal_point", states=states, name=n)
              for v, n in zip(pp_raw, ("x0", "y0"))]
    distortion = raw.get("distortion") or {}
    if not isinstance(distortion, dict):
        errors.add(where, f"field 'distortion' must be an object, got {type_name(distortion)}")
        distortion = {}
    unknown_fields(errors, f"{where} distortion", distortion, MODELS[model])
    if model == "pinhole" and distortion:
        errors.add(where, "a pinhole camera has no distortion; use model \"brown\" or \"opencv\"")
    coefficients = [_parameter(errors, f"{where} distortion", distortion, k, required=False, states=states) or 0.0
                    for k in MODELS[model]]
    if f is None or (unit == "px" and pitch is None) or (pp is not None and None in pp):
        return cid, None
    if unit == "px":                 # principal distance in px, principal point as pixel coordinates (u, v)
        f = f * pitch
        pp = (0.0, 0.0) if pp is None else tuple(pixels_to_photo(pp, width, height, pitch))
    pp = (0.0, 0.0) if pp is None else tuple(float(c) for c in pp)
    brown = brown_of_opencv(f, *coefficients) if model == "opencv" else tuple(coefficients) or (0.0,) * 5
    return cid, {"unit": unit, "width": width, "height": height, "pitch": pitch, "f": f,
                 "principal_point": pp, "brown": np.array(brown, dtype=float),
                 "states": _brown_states(states, model, f, pitch if unit == "px" else 1.0)}


def _brown_states(states, model, f, pitch):
    """{Brown name: "free" or sigma in photo_length units} of a camera's free and observed parameters.

    Pixels to photo_length: f, x0, y0 times the pitch.  OpenCV to Brown (module docstring):
    k_n / f^2n, p1 <-> p2 swapped, divided by f (the sign does not change a sigma).
    """
    lengths = {"f": pitch, "x0": pitch, "y0": pitch}
    opencv = {"k1": ("k1", f ** -2), "k2": ("k2", f ** -4), "k3": ("k3", f ** -6), "p1": ("p2", 1 / f),
              "p2": ("p1", 1 / f)}
    out = {}
    for name, state in states.items():
        brown, factor = opencv[name] if model == "opencv" and name in opencv else (name, lengths.get(name, 1.0))
        out[brown] = state if state == "free" else state * factor
    return out


def _cameras(errors, data):
    cameras = {}
    for i, raw in object_list(errors, data, "cameras"):
        where = _label("cameras", i, raw, "id")
        cid, camera = _camera(errors, where, raw)
        if cid is not None and cid in cameras:
            errors.add(where, f"duplicate id {quote(cid)}")
        elif cid is not None:
            cameras[cid] = camera
            if camera is not None:
                camera["id"] = cid
    return cameras


def _is_number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool) and bool(np.isfinite(value))


def _photos(errors, data, cameras):
    """The photos with a camera in the per-photo form, and {photo id: camera}."""
    photos, camera_of = [], {}
    raw_photos = data.get("photos")
    if not isinstance(raw_photos, list):
        return raw_photos, camera_of
    for i, raw in enumerate(raw_photos):
        if not isinstance(raw, dict) or "camera" not in raw:
            photos.append(raw)
            continue
        where = _label("photos", i, raw, "id")
        raw = dict(raw)
        cid = raw.pop("camera")
        if "focal_length" in raw or "principal_point" in raw:
            errors.add(where, "give either 'camera' or 'focal_length'/'principal_point', not both")
        if not isinstance(cid, (str, int)) or isinstance(cid, bool) or str(cid) not in cameras:
            known = ", ".join(map(quote, cameras)) or "none: the file has no 'cameras' section"
            errors.add(where, f"unknown camera {short(cid)} (known: {known})")
            cid = None
        camera = cameras.get(str(cid)) if cid is not None else None
        if camera is not None:
            raw["focal_length"], raw["principal_point"] = camera["f"], list(camera["principal_point"])
            if "id" in raw and isinstance(raw["id"], (str, int)):
                camera_of[str(raw["id"])] = camera
        else:
            raw.setdefault("focal_length", 1.0)          # the camera's own error is reported already
        photos.append(raw)
    return photos, camera_of


def _photo_coordinates(errors, data, camera_of):
    """Photo coordinates of photos with a camera as ideal photo coordinates in photo_length."""
    raw_list = data.get("photo_coordinates")
    if not isinstance(raw_list, list) or not camera_of:
        return raw_list
    out = list(raw_list)
    groups = {}
    for i, raw in enumerate(raw_list):
        if isinstance(raw, dict) and isinstance(raw.get("photo"), (str, int)) and str(raw["photo"]) in camera_of \
                and _is_number(raw.get("x")) and _is_number(raw.get("y")):
            groups.setdefault(id(camera_of[str(raw["photo"])]), []).append(i)
    for indices in groups.values():
        camera = camera_of[str(raw_list[indices[0]]["photo"])]
        xy = np.array([[raw_list[i]["x"], raw_list[i]["y"]] for i in indices], dtype=float)
        scale = 1.0
        if camera["unit"] == "px":
            xy, scale = pixels_to_photo(xy, camera["width"], camera["height"], camera["pitch"]), camera["pitch"]
        converged = np.ones(len(xy), bool)
        if np.any(camera["brown"]) and not camera["states"]:     # a calibrated camera's distortion is adjusted
            xy, converged = undistort(xy, camera["f"], np.array(camera["principal_point"]), camera["brown"])
        for k, i in enumerate(indices):
            raw = dict(raw_list[i])
            if not converged[k]:
                errors.add(_label("photo_coordinates", i, raw, "photo", "point"),
                           "the camera's distortion cannot be inverted at this point (is it outside the "
                           "calibrated image area, or are the coefficients in the wrong units?)")
            raw["x"], raw["y"] = float(xy[k, 0]), float(xy[k, 1])
            sigma = raw.get("sigma")
            if isinstance(sigma, list) and all(_is_number(s) for s in sigma):
                raw["sigma"] = [s * scale for s in sigma]
            elif _is_number(sigma):
                raw["sigma"] = sigma * scale
            out[i] = raw
    return out


def _calibrated(camera):
    """A calibrated camera for photolib.simultaneous.bundle.Bundle.add_camera (photo_length units)."""
    values = [camera["f"], *camera["principal_point"], *camera["brown"]]
    states = camera["states"]
    return {"values": [float(v) for v in values], "free": [n for n in BROWN if states.get(n) == "free"],
            "sigma": {n: float(s) for n, s in states.items() if s != "free"}}


def expand_cameras(errors, data):
    """``data`` with its ``cameras`` block applied (a shallow copy), problems added to ``errors``.

    Without a ``cameras`` section the data is returned as it is (a photo naming a camera is an error).
    """
    if not isinstance(data, dict):
        return data
    if data.get("cameras") is None:
        named = [i for i, p in enumerate(data.get("photos") or []) if isinstance(p, dict) and "camera" in p]
        if named and isinstance(data.get("photos"), list):
            errors.add(f"photos[{named[0]}]", "names a camera, but the file has no 'cameras' section")
        return data
    photos, camera_of = _photos(errors, data, _cameras(errors, data))
    out = {k: v for k, v in data.items() if k != "cameras"}
    calibrated = {pid: c for pid, c in camera_of.items() if c["states"]}
    if calibrated:
        out[CALIBRATED] = {"photos": {pid: c["id"] for pid, c in calibrated.items()},
                           "cameras": {c["id"]: _calibrated(c) for c in calibrated.values()}}
    if "photos" in data:
        out["photos"] = photos
    if "photo_coordinates" in data:
        out["photo_coordinates"] = _photo_coordinates(errors, data, camera_of)
    return out
