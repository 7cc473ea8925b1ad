"""A COLMAP text model as a photolib project, and a project or its adjusted result as a COLMAP model.

Cameras.  COLMAP's pixel coordinates have the centre of the top-left pixel at (0.5, 0.5)
(models.h), photolib's at (0, 0) (docs/project-format.md, cameras): u = u_colmap - 0.5,
v = v_colmap - 0.5 for principal points and measurements alike.  COLMAP's models map to
photolib cameras in pixels (``"unit": "px"``) exactly:

    SIMPLE_PINHOLE f cx cy                -> pinhole
    PINHOLE fx fy cx cy                   -> opencv without distortion (only if fx == fy)
    SIMPLE_RADIAL f cx cy k               -> opencv {k1}
    RADIAL f cx cy k1 k2                  -> opencv {k1, k2}
    OPENCV fx fy cx cy k1 k2 p1 p2        -> opencv {k1, k2, p1, p2} (only if fx == fy)
    FULL_OPENCV ... k3 k4 k5 k6           -> opencv {k1, k2, p1, p2, k3} (only if fx == fy, k4 = k5 = k6 = 0)

photolib's cameras have one principal distance (square pixels) and a polynomial radial
distortion: fx != fy or the rational terms k4..k6 are refused, never approximated.  The
exporter writes each camera back as the smallest COLMAP model that holds the distortion
coefficients it names (so the table above is read backwards).

Poses.  COLMAP: x_cam = R_c X + t, the camera looks along +z, y down.  photolib (Eq. (26)): the
camera frame is R (X - Xc), looking along -z, y up.  So R = diag(1, -1, -1) R_c and
Xc = -R_c^T t; back: R_c = diag(1, -1, -1) R, t = -R_c Xc.
"""
import math

import numpy as np

from ..generated.cameras import opencv_collinearity
from ..model.rotation import opk_from_matrix, rotation_opk
from .colmap import ColmapCamera, ColmapFileError, ColmapImage, ColmapModel, ColmapPoint, \
    quaternion_from_rotation, rotation_from_quaternion
from .format import ANGLE_UNITS, PROJECT_FORMAT, VERSION

__all__ = ["project_from_colmap", "colmap_from_project", "photo_to_pixels", "FLIP", "DEFAULT_PIXEL_PITCH"]

FLIP = np.diag([1.0, -1.0, -1.0])        # COLMAP's camera frame (y down, +z forward) to photolib's
DEFAULT_PIXEL_PITCH = 0.001               # mm per pixel when the sensor is not known (COLMAP has no pitch)
UNITS = {"length": "m", "photo_length": "mm", "angle": "deg"}
DISTORTION = {"SIMPLE_PINHOLE": (), "PINHOLE": (), "SIMPLE_RADIAL": ("k1",), "RADIAL": ("k1", "k2"),
              "OPENCV": ("k1", "k2", "p1", "p2"), "FULL_OPENCV": ("k1", "k2", "p1", "p2", "k3")}
COEFFICIENTS = ("k1", "k2", "p1", "p2", "k3")


# --- import -------------------------------------------------------------------------------------------------

def _camera_block(camera, pitch, where):
    """The photolib camera (pixels) of a COLMAP camera; ColmapFileError if photolib cannot represent it."""
    p = dict(camera.parameters())
    if "fx" in p and p["fx"] != p["fy"]:
        raise ColmapFileError(f"{where}: camera {camera.id} ({camera.model}) has fx = {p['fx']!r} != fy = "
                              f"{p['fy']!r}: photolib's cameras have one principal distance (square pixels) and "
                              "cannot represent it; refine the model in COLMAP with a single focal length "
                              "(SIMPLE_PINHOLE, SIMPLE_RADIAL, RADIAL)")
    if camera.model == "FULL_OPENCV" and any(p[k] != 0 for k in ("k4", "k5", "k6")):
        raise ColmapFileError(f"{where}: camera {camera.id} (FULL_OPENCV) has the rational terms k4, k5, k6 = "
                              f"{p['k4']!r}, {p['k5']!r}, {p['k6']!r}: photolib's distortion is polynomial and "
                              "cannot represent them")
    if "k" in p:
        p["k1"] = p.pop("k")
    block = {"id": str(camera.id), "model": "pinhole" if camera.model == "SIMPLE_PINHOLE" else "opencv",
             "unit": "px", "width": camera.width, "height": camera.height, "pixel_pitch": pitch,
             "principal_distance": p.get("f", p.get("fx")), "principal_point": [p["cx"] - 0.5, p["cy"] - 0.5]}
    if DISTORTION[camera.model]:
        block["distortion"] = {k: p[k] for k in DISTORTION[camera.model]}
    return block


def _exterior(image):
    """photolib's exterior orientation (degrees, the model's length unit) of a COLMAP image pose."""
    R_c = rotation_from_quaternion(image.quaternion)
    omega, phi, kappa = opk_from_matrix(FLIP @ R_c)
    C = -R_c.T @ np.asarray(image.translation, dtype=float)
    return {"omega": math.degrees(omega), "phi": math.degrees(phi), "kappa": math.degrees(kappa),
            "X": float(C[0]), "Y": float(C[1]), "Z": float(C[2])}


def project_from_colmap(model, sigma=1.0, pixel_pitch=DEFAULT_PIXEL_PITCH, title=None):
    """The ``photolib-project`` dict of a :class:`photolib.project.colmap.ColmapModel`.

    Photos are the images (id = NAME, camera = CAMERA_ID), object points the 3-D points
    (id = POINT3D_ID, their coordinates as approximations), photo coordinates every 2-D point
    with a POINT3D_ID, in photolib's pixels with standard deviation ``sigma`` (pixels).  COLMAP
    has no pixel size: ``pixel_pitch`` (mm) only sets the millimetres the report shows.
    """
    cameras_file = f"{model.folder}/cameras.txt"
    cameras = [_camera_block(c, pixel_pitch, f"{cameras_file}: line {c.line}") for c in model.cameras.values()]
    point_ids = {str(pid) for pid in model.points}
    clash = sorted(i.name for i in model.images.values() if i.name in point_ids)
    if clash:
        raise ColmapFileError(f"{model.folder}/images.txt: image NAME {clash[0]!r} is also a POINT3D_ID; photolib "
                              "needs photo ids distinct from point ids")
    photos = [{"id": i.name, "camera": str(i.camera_id), "exterior": _exterior(i)} for i in model.images.values()]
    points = [{"id": str(p.id), "approximate": [float(v) for v in p.xyz]} for p in model.points.values()]
    measured = [{"photo": i.name, "point": str(pid), "x": x - 0.5, "y": y - 0.5, "sigma": sigma}
                for i in model.images.values() for x, y, pid in i.points2d if pid != -1]
    return {"format": PROJECT_FORMAT, "version": VERSION,
            "title": title or f"COLMAP model {model.folder}", "units": dict(UNITS), "cameras": cameras,
            "photos": photos, "points": points, "photo_coordinates": measured, "options": {"datum": "inner"}}


# --- export -------------------------------------------------------------------------------------------------

class _PixelCamera:
    """A photo's interior orientation in photolib pixels: OpenCV's (f, cx, cy, k1, k2, p1, p2, k3) and the
    distortion coefficients it names, the image size and how its photo coordinates become pixels."""

    def __init__(self, f, cx, cy, coefficients, names, width, height, model, to_pixels):
        self.f, self.cx, self.cy = f, cx, cy
        self.coefficients, self.names = dict(zip(COEFFICIENTS, coefficients)), set(names)
        self.width, self.height, self.model, self.to_pixels = width, height, model, to_pixels

    def colmap_model(self):
        """The smallest COLMAP model holding the coefficients this camera names."""
        if self.model == "pinhole":
            return "SIMPLE_PINHOLE"
        return next(m for m in ("PINHOLE", "SIMPLE_RADIAL", "RADIAL", "OPENCV", "FULL_OPENCV")
                    if self.names <= set(DISTORTION[m]))

    def colmap_params(self):
        model = self.colmap_model()
        f, cx, cy = self.f, self.cx + 0.5, self.cy + 0.5
        head = (f, cx, cy) if model in ("SIMPLE_PINHOLE", "SIMPLE_RADIAL", "RADIAL") else (f, f, cx, cy)
        tail = tuple(self.coefficients[k] for k in DISTORTION[model])
        return head + tail + ((0.0, 0.0, 0.0) if model == "FULL_OPENCV" else ())

    def opencv(self):
        """The 9 parameters of the generated opencv_collinearity (photolib pixels)."""
        c = self.coefficients
        return [self.f, self.f, self.cx, self.cy, c["k1"], c["k2"], c["p1"], c["p2"], c["k3"]]


def _pitch_of(raw):
    if raw.get("pixel_pitch") is not None:
        return float(raw["pixel_pitch"])
    if raw.get("sensor_size") is not None and raw.get("width"):
        return float(raw["sensor_size"][0]) / raw["width"]
    return None


def photo_to_pixels(xy, width, height, pitch):
    """Pixel coordinates (u right, v down) of photo coordinates (x right, y up, from the image centre): the
    inverse of photolib.project.cameras.pixels_to_photo."""
    x, y = xy
    return x / pitch + (width - 1) / 2, -y / pitch + (height - 1) / 2


def _photo_pixels(pitch, width, height):
    def to_pixels(x, y):
        return photo_to_pixels((x, y), width, height, pitch)
    return to_pixels


def _image_size(pitch, measured, image_size):
    """(width, height): given, or the smallest even size whose image about the origin holds every measurement."""
    if image_size is not None:
        return tuple(int(v) for v in image_size)
    extent = np.max(np.abs(np.array(measured, dtype=float).reshape(-1, 2)), axis=0) / pitch if measured else [1, 1]
    return tuple(int(2 * math.ceil(e) + 2) for e in extent)


def _camera_in_pixels(raw, measured, pixel_pitch, image_size, where):
    """The _PixelCamera of a raw camera block (or of a photo's own focal_length / principal_point)."""
    model, unit = raw.get("model", "pinhole"), raw.get("unit", "photo_length")
    distortion = dict(raw.get("distortion") or {})
    f = float(raw["principal_distance"] if "principal_distance" in raw else raw["focal_length"])
    if unit == "px":
        width, height = int(raw["width"]), int(raw["height"])
        cx, cy = raw.get("principal_point") or ((width - 1) / 2, (height - 1) / 2)
        pitch = _pitch_of(raw)
        to_pixels, f_photo = (lambda x, y: (x, y)), f * pitch
    else:
        pitch = _pitch_of(raw) or pixel_pitch
        if pitch is None:
            raise ColmapFileError(f"{where}: the interior orientation is in photo_length, and COLMAP needs "
                                  "pixels: give --pixel-pitch (photo_length per pixel)")
        width, height = (int(raw["width"]), int(raw["height"])) if raw.get("width") and raw.get("height") \
            else _image_size(pitch, measured, image_size)
        to_pixels = _photo_pixels(pitch, width, height)
        cx, cy = to_pixels(*(raw.get("principal_point") or (0.0, 0.0)))
        f_photo, f = f, f / pitch
    if model == "brown":                 # Brown's coefficients in photo units as OpenCV's (docs: cameras)
        fp = f_photo
        k1, k2, k3 = (distortion.get(k, 0.0) * fp ** n for k, n in (("k1", 2), ("k2", 4), ("k3", 6)))
        p1, p2 = -distortion.get("p2", 0.0) * fp, distortion.get("p1", 0.0) * fp
        coefficients = (k1, k2, p1, p2, k3)
        names = [k for k, v in zip(COEFFICIENTS, coefficients) if v != 0]
        model = "opencv" if names else "pinhole"
    else:
        coefficients, names = tuple(float(distortion.get(k, 0.0)) for k in COEFFICIENTS), list(distortion)
    return _PixelCamera(f, float(cx), float(cy), coefficients, names, width, height, model, to_pixels)


def _numbered(ids):
    """{id: COLMAP integer id}: the ids themselves when all are whole numbers >= 1, else 1, 2, ..."""
    if all(isinstance(i, str) and i.isdigit() and int(i) >= 1 and str(int(i)) == i for i in ids):
        return {i: int(i) for i in ids}
    return {i: n for n, i in enumerate(ids, start=1)}


def _cameras_of_photos(data, pixel_pitch, image_size):
    """({photo id: COLMAP camera id}, {COLMAP camera id: _PixelCamera}) of a raw project."""
    blocks = {str(c["id"]): c for c in data.get("cameras") or []}
    measured = {}
    for pc in data["photo_coordinates"]:
        measured.setdefault(str(pc["photo"]), []).append((pc["x"], pc["y"]))
    numbers = _numbered(list(blocks))
    cameras, camera_of, own = {}, {}, {}
    for cid, raw in blocks.items():
        users = [m for p in data["photos"] if str(p.get("camera")) == cid for m in measured.get(str(p["id"]), [])]
        cameras[numbers[cid]] = _camera_in_pixels(raw, users, pixel_pitch, image_size, f"cameras {cid!r}")
    for photo in data["photos"]:
        pid = str(photo["id"])
        if "camera" in photo:
            camera_of[pid] = numbers[str(photo["camera"])]
            continue
        key = (photo["focal_length"], tuple(photo.get("principal_point") or (0.0, 0.0)))
        own.setdefault(key, []).append(pid)
    next_id = max(cameras, default=0) + 1
    for (f, pp), photos in own.items():     # photos with their own interior orientation share a camera per (f, pp)
        raw = {"focal_length": f, "principal_point": list(pp)}
        cameras[next_id] = _camera_in_pixels(raw, [m for p in photos for m in measured.get(p, [])], pixel_pitch,
                                             image_size, f"photos {photos[0]!r}")
        camera_of.update({p: next_id for p in photos})
        next_id += 1
    return camera_of, cameras


def _orientations(data, result):
    """{photo id: (R, Xc)} from the result (adjusted) or the project (approximations), file units."""
    source = result if result is not None else data
    to_rad = ANGLE_UNITS[source["units"]["angle"]]
    out = {}
    for photo in source["photos"]:
        e = photo.get("exterior")
        if e is None:
            raise ColmapFileError(f"photo {photo['id']!r} has no exterior orientation: export the adjusted "
                                  "result (photolib adjust --out) instead of the project")
        R = np.array(photo["rotation_matrix"], dtype=float) if photo.get("rotation_matrix") is not None \
            else rotation_opk(*(e[k] * to_rad for k in ("omega", "phi", "kappa")))
        out[str(photo["id"])] = (R, np.array([e["X"], e["Y"], e["Z"]], dtype=float))
    return out


def _coordinates(data, result):
    """{point id: (X, Y, Z)} adjusted (result) or approximate (project), in the file's length unit."""
    if result is not None:
        return {str(p["id"]): (p["X"], p["Y"], p["Z"]) for p in result["points"]}
    out = {}
    for p in data["points"]:
        if p.get("approximate") is None:
            raise ColmapFileError(f"point {p['id']!r} has no approximate coordinates: export the adjusted "
                                  "result (photolib adjust --out) instead of the project")
        out[str(p["id"])] = tuple(p["approximate"])
    return out


def _reprojection_errors(rows):
    """Pixel distance between each measurement and the projection of its point (generated opencv model)."""
    if not rows:
        return np.zeros(0)
    R, C, X, uv, camera = (np.array(col, dtype=float) for col in zip(*rows))
    exterior = np.column_stack([np.zeros((len(C), 3)), C])
    F, _ = opencv_collinearity(exterior, X, uv, camera, R.reshape(-1, 9))
    return np.hypot(F[:, 0], F[:, 1])


def colmap_from_project(data, result=None, pixel_pitch=None, image_size=None):
    """The :class:`ColmapModel` of a raw ``photolib-project`` dict, with the adjusted orientations and points
    of its ``photolib-result`` dict (``result``) or, without one, its approximations.

    Images are the photos (IMAGE_ID 1, 2, ... in the file's order, NAME the photo id), 2-D points the photo
    coordinates as measured (in COLMAP's pixels), 3-D points the object points with their tracks; ERROR is the
    mean reprojection error (pixels) of the written model.  Photos whose interior orientation is in
    photo_length need ``pixel_pitch`` (photo_length per pixel); ``image_size`` (width, height) defaults to
    the smallest image about the photo's origin that holds its measurements.
    """
    camera_of, cameras = _cameras_of_photos(data, pixel_pitch, image_size)
    orientation, coordinates = _orientations(data, result), _coordinates(data, result)
    point_numbers = _numbered([str(p["id"]) for p in data["points"]])
    photo_ids = [str(p["id"]) for p in data["photos"]]
    images = {}
    for n, pid in enumerate(photo_ids, start=1):
        R, C = orientation[pid]
        R_c = FLIP @ R
        images[n] = ColmapImage(n, quaternion_from_rotation(R_c), tuple(float(v) for v in -R_c @ C),
                                camera_of[pid], pid, [])
    image_of = {pid: images[n] for n, pid in enumerate(photo_ids, start=1)}
    points = {point_numbers[q]: ColmapPoint(point_numbers[q], tuple(float(v) for v in coordinates[q]))
              for q in point_numbers}
    rows, owners = [], []
    for pc in data["photo_coordinates"]:
        photo, q = str(pc["photo"]), str(pc["point"])
        image, camera = image_of[photo], cameras[camera_of[photo]]
        u, v = camera.to_pixels(pc["x"], pc["y"])
        point = points[point_numbers[q]]
        point.track.append((image.id, len(image.points2d)))
        image.points2d.append((u + 0.5, v + 0.5, point.id))
        rows.append((orientation[photo][0].ravel(), orientation[photo][1], coordinates[q], (u, v), camera.opencv()))
        owners.append(point)
    errors = _reprojection_errors(rows)
    for point in points.values():
        point.error = 0.0
    sums = {}
    for point, e in zip(owners, errors):
        sums.setdefault(point.id, []).append(float(e))
    for pid, values in sums.items():
        points[pid].error = float(np.mean(values))
    colmap_cameras = {cid: ColmapCamera(cid, c.colmap_model(), c.width, c.height, c.colmap_params())
                      for cid, c in cameras.items()}
    return ColmapModel(colmap_cameras, images, points)
