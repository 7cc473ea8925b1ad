"""COLMAP's text model (cameras.txt, images.txt, points3D.txt): read and write.

The format (https://colmap.github.io/format.html, "Text Format")::

    cameras.txt    CAMERA_ID MODEL WIDTH HEIGHT PARAMS[]            one line per camera
    images.txt     IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME     two lines per image:
                   X Y POINT3D_ID  X Y POINT3D_ID ...               its 2-D points (POINT3D_ID -1: none)
    points3D.txt   POINT3D_ID X Y Z R G B ERROR TRACK[] as (IMAGE_ID POINT2D_IDX)

Lines starting with ``#`` are comments.  The pose of an image maps world to camera,
x_cam = R(q) X + t with R(q) the rotation of the Hamilton quaternion (qw, qx, qy, qz); the
camera looks along +z with x right and y down.  Pixel coordinates have the centre of the
top-left pixel at (0.5, 0.5) (COLMAP's src/colmap/sensor/models.h).  The parameters of the
camera models read here (models.h, in this order):

    SIMPLE_PINHOLE f cx cy;  PINHOLE fx fy cx cy;  SIMPLE_RADIAL f cx cy k;
    RADIAL f cx cy k1 k2;  OPENCV fx fy cx cy k1 k2 p1 p2;
    FULL_OPENCV fx fy cx cy k1 k2 p1 p2 k3 k4 k5 k6.

Every defect -- a missing file, a wrong number of columns, a non-number, an unknown camera
model, an image naming an unknown camera, a 2-D point naming an unknown 3-D point, a track
that does not match the images -- raises :class:`ColmapFileError` naming the file and line.
"""
from dataclasses import dataclass, field
import math
from pathlib import Path

import numpy as np

from .files import write_outputs

__all__ = ["CAMERA_PARAMETERS", "ColmapFileError", "ColmapCamera", "ColmapImage", "ColmapPoint", "ColmapModel",
           "read_colmap", "colmap_texts", "write_colmap", "rotation_from_quaternion", "quaternion_from_rotation"]

#: the parameters of each camera model photolib reads, in COLMAP's order (models.h)
CAMERA_PARAMETERS = {
    "SIMPLE_PINHOLE": ("f", "cx", "cy"),
    "PINHOLE": ("fx", "fy", "cx", "cy"),
    "SIMPLE_RADIAL": ("f", "cx", "cy", "k"),
    "RADIAL": ("f", "cx", "cy", "k1", "k2"),
    "OPENCV": ("fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2"),
    "FULL_OPENCV": ("fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"),
}
FILES = ("cameras.txt", "images.txt", "points3D.txt")


class ColmapFileError(ValueError):
    """A COLMAP text model that cannot be read; the message names the file and the line."""


@dataclass
class ColmapCamera:
    id: int
    model: str
    width: int
    height: int
    params: tuple
    line: int = 0

    def parameters(self):
        """{name: value} in COLMAP's order."""
        return dict(zip(CAMERA_PARAMETERS[self.model], self.params))


@dataclass
class ColmapImage:
    id: int
    quaternion: tuple            # qw, qx, qy, qz (Hamilton), world to camera
    translation: tuple           # t of x_cam = R X + t
    camera_id: int
    name: str
    points2d: list = field(default_factory=list)     # (x, y, point3d_id or -1), COLMAP pixels
    line: int = 0


@dataclass
class ColmapPoint:
    id: int
    xyz: tuple
    rgb: tuple = (128, 128, 128)
    error: float = 0.0
    track: list = field(default_factory=list)        # (image_id, point2d_idx)
    line: int = 0


@dataclass
class ColmapModel:
    cameras: dict                # id -> ColmapCamera, in file order
    images: dict                 # id -> ColmapImage
    points: dict                 # id -> ColmapPoint
    folder: str = ""


def rotation_from_quaternion(q):
    """The rotation matrix of a Hamilton quaternion (qw, qx, qy, qz), normalized first (COLMAP, Eigen)."""
    w, x, y, z = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def quaternion_from_rotation(R):
    """(qw, qx, qy, qz) with qw >= 0 of a rotation matrix (Shepperd: the largest of 4 qw^2, 4 qx^2, ...)."""
    R = np.asarray(R, dtype=float)
    trace = np.trace(R)
    squares = [1 + trace, 1 + 2 * R[0, 0] - trace, 1 + 2 * R[1, 1] - trace, 1 + 2 * R[2, 2] - trace]
    k = int(np.argmax(squares))
    s = 2.0 * math.sqrt(squares[k])              # 4 times the largest component
    if k == 0:
        q = [s / 4, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    elif k == 1:
        q = [(R[2, 1] - R[1, 2]) / s, s / 4, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s]
    elif k == 2:
        q = [(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, s / 4, (R[1, 2] + R[2, 1]) / s]
    else:
        q = [(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, s / 4]
    q = np.array(q) / np.linalg.norm(q)
    return tuple(float(v) for v in (q if q[0] >= 0 else -q))


def _lines(folder, name):
    """[(line number, text)] of a file of the model; a missing file raises."""
    path = Path(folder) / name
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ColmapFileError(f"{path}: missing: a COLMAP text model is a folder with "
                              f"{', '.join(FILES)}") from None
    except (OSError, UnicodeDecodeError) as error:
        raise ColmapFileError(f"{path}: cannot read: {getattr(error, 'strerror', None) or error}") from None
    return path, [(n, line.strip()) for n, line in enumerate(text.splitlines(), start=1)]


def _data(lines):
    return [(n, line) for n, line in lines if line and not line.startswith("#")]


def _number(where, what, token):
    try:
        value = float(token)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise ColmapFileError(f"{where}: {what}: {token!r} is not a finite number")
    return value


def _integer(where, what, token, minimum=None):
    try:
        value = int(token)
    except ValueError:
        raise ColmapFileError(f"{where}: {what}: {token!r} is not a whole number") from None
    if minimum is not None and value < minimum:
        raise ColmapFileError(f"{where}: {what} must be at least {minimum}, got {value}")
    return value


def _read_cameras(folder):
    path, lines = _lines(folder, "cameras.txt")
    cameras = {}
    for n, line in _data(lines):
        where, tokens = f"{path}: line {n}", line.split()
        if len(tokens) < 4:
            raise ColmapFileError(f"{where}: expected CAMERA_ID MODEL WIDTH HEIGHT PARAMS[], found {len(tokens)} "
                                  "columns")
        cid = _integer(where, "CAMERA_ID", tokens[0])
        model = tokens[1]
        if model not in CAMERA_PARAMETERS:
            raise ColmapFileError(f"{where}: camera {cid}: camera model {model!r} is not supported (photolib's "
                                  f"cameras represent {', '.join(CAMERA_PARAMETERS)})")
        names = CAMERA_PARAMETERS[model]
        if len(tokens) != 4 + len(names):
            raise ColmapFileError(f"{where}: camera {cid}: a {model} camera has {4 + len(names)} columns "
                                  f"(CAMERA_ID MODEL WIDTH HEIGHT {' '.join(names)}), found {len(tokens)}")
        if cid in cameras:
            raise ColmapFileError(f"{where}: CAMERA_ID {cid} appears twice (first on line {cameras[cid].line})")
        width = _integer(where, "WIDTH", tokens[2], minimum=1)
        height = _integer(where, "HEIGHT", tokens[3], minimum=1)
        params = tuple(_number(where, name, t) for name, t in zip(names, tokens[4:]))
        cameras[cid] = ColmapCamera(cid, model, width, height, params, n)
    return cameras


def _read_images(folder, cameras):
    path, lines = _lines(folder, "images.txt")
    images, names = {}, {}
    k = 0
    while k < len(lines):
        n, line = lines[k]
        k += 1
        if not line or line.startswith("#"):
            continue
        where, tokens = f"{path}: line {n}", line.split()
        if len(tokens) != 10:
            raise ColmapFileError(f"{where}: expected IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME (10 columns), "
                                  f"found {len(tokens)}")
        iid = _integer(where, "IMAGE_ID", tokens[0])
        q = tuple(_number(where, c, t) for c, t in zip(("QW", "QX", "QY", "QZ"), tokens[1:5]))
        t = tuple(_number(where, c, t) for c, t in zip(("TX", "TY", "TZ"), tokens[5:8]))
        cid = _integer(where, "CAMERA_ID", tokens[8])
        if iid in images:
            raise ColmapFileError(f"{where}: IMAGE_ID {iid} appears twice (first on line {images[iid].line})")
        if cid not in cameras:
            raise ColmapFileError(f"{where}: image {iid}: unknown CAMERA_ID {cid} (not in cameras.txt)")
        if tokens[9] in names:
            raise ColmapFileError(f"{where}: image {iid}: NAME {tokens[9]!r} appears twice (first on line "
                                  f"{names[tokens[9]]})")
        if abs(np.linalg.norm(q) - 1) > 1e-6:
            raise ColmapFileError(f"{where}: image {iid}: the quaternion has length {np.linalg.norm(q):.9g}, "
                                  "not 1")
        names[tokens[9]] = n
        image = ColmapImage(iid, q, t, cid, tokens[9], [], n)
        # the second line of an image is its 2-D points, even when empty (as COLMAP reads it)
        points_line, points = (lines[k] if k < len(lines) else (n + 1, ""))
        k += 1
        image.points2d = _points2d(f"{path}: line {points_line}", iid, points.split())
        images[iid] = image
    return images


def _points2d(where, iid, tokens):
    if len(tokens) % 3:
        raise ColmapFileError(f"{where}: image {iid}: POINTS2D[] are triples X Y POINT3D_ID, found "
                              f"{len(tokens)} columns")
    return [(_number(where, "X", tokens[j]), _number(where, "Y", tokens[j + 1]),
             _integer(where, "POINT3D_ID", tokens[j + 2], minimum=-1)) for j in range(0, len(tokens), 3)]


def _read_points(folder):
    path, lines = _lines(folder, "points3D.txt")
    points = {}
    for n, line in _data(lines):
        where, tokens = f"{path}: line {n}", line.split()
        if len(tokens) < 8 or (len(tokens) - 8) % 2:
            raise ColmapFileError(f"{where}: expected POINT3D_ID X Y Z R G B ERROR and pairs IMAGE_ID POINT2D_IDX, "
                                  f"found {len(tokens)} columns")
        pid = _integer(where, "POINT3D_ID", tokens[0], minimum=0)
        if pid in points:
            raise ColmapFileError(f"{where}: POINT3D_ID {pid} appears twice (first on line {points[pid].line})")
        xyz = tuple(_number(where, c, t) for c, t in zip("XYZ", tokens[1:4]))
        rgb = tuple(_integer(where, c, t, minimum=0) for c, t in zip("RGB", tokens[4:7]))
        error = _number(where, "ERROR", tokens[7])
        track = [(_integer(where, "IMAGE_ID", tokens[j]), _integer(where, "POINT2D_IDX", tokens[j + 1], minimum=0))
                 for j in range(8, len(tokens), 2)]
        points[pid] = ColmapPoint(pid, xyz, rgb, error, track, n)
    return path, points


def _check_links(folder, images, points_path, points):
    """Every 2-D point names a known 3-D point, and every track names that image's 2-D point."""
    images_path = Path(folder) / "images.txt"
    for image in images.values():
        for idx, (_, _, pid) in enumerate(image.points2d):
            if pid != -1 and pid not in points:
                raise ColmapFileError(f"{images_path}: line {image.line + 1}: image {image.id} ({image.name}): "
                                      f"2-D point {idx} names POINT3D_ID {pid}, which is not in points3D.txt")
    for point in points.values():
        for iid, idx in point.track:
            where = f"{points_path}: line {point.line}: point {point.id}"
            if iid not in images:
                raise ColmapFileError(f"{where}: its track names IMAGE_ID {iid}, which is not in images.txt")
            points2d = images[iid].points2d
            if idx >= len(points2d) or points2d[idx][2] != point.id:
                raise ColmapFileError(f"{where}: its track names 2-D point {idx} of image {iid}, which "
                                      f"{'does not exist' if idx >= len(points2d) else 'names another 3-D point'}")


def read_colmap(folder):
    """The :class:`ColmapModel` of a folder with cameras.txt, images.txt and points3D.txt."""
    if not Path(folder).is_dir():
        raise ColmapFileError(f"{folder}: not a folder: a COLMAP text model is a folder with {', '.join(FILES)}")
    cameras = _read_cameras(folder)
    images = _read_images(folder, cameras)
    points_path, points = _read_points(folder)
    _check_links(folder, images, points_path, points)
    return ColmapModel(cameras, images, points, str(folder))


def _r(value):
    """A number as Python's shortest round-trip text (read back bit for bit)."""
    return repr(float(value))


def colmap_texts(model):
    """{file name: text} of a :class:`ColmapModel` in COLMAP's text format (numbers round-trip exactly)."""
    cameras = ["# Camera list with one line of data per camera:", "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]",
               f"# Number of cameras: {len(model.cameras)}"]
    cameras += [f"{c.id} {c.model} {c.width} {c.height} " + " ".join(map(_r, c.params)) for c in model.cameras.values()]
    n_obs = sum(len(i.points2d) for i in model.images.values())
    images = ["# Image list with two lines of data per image:",
              "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME", "#   POINTS2D[] as (X, Y, POINT3D_ID)",
              f"# Number of images: {len(model.images)}, mean observations per image: "
              f"{n_obs / max(len(model.images), 1):g}"]
    for i in model.images.values():
        images.append(f"{i.id} " + " ".join(map(_r, (*i.quaternion, *i.translation))) + f" {i.camera_id} {i.name}")
        images.append(" ".join(f"{_r(x)} {_r(y)} {pid}" for x, y, pid in i.points2d))
    n_track = sum(len(p.track) for p in model.points.values())
    points = ["# 3D point list with one line of data per point:",
              "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)",
              f"# Number of points: {len(model.points)}, mean track length: {n_track / max(len(model.points), 1):g}"]
    points += [f"{p.id} " + " ".join(map(_r, p.xyz)) + " " + " ".join(str(int(c)) for c in p.rgb) + f" {_r(p.error)} "
               + " ".join(f"{iid} {idx}" for iid, idx in p.track) for p in model.points.values()]
    return {name: "\n".join(lines) + "\n" for name, lines in zip(FILES, (cameras, images, points))}


def write_colmap(folder, model):
    """Write the three files of ``model`` into ``folder`` (created if needed), all together or none."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise ColmapFileError(f"{folder}: exists and is not a folder")
    folder.mkdir(parents=True, exist_ok=True)
    return write_outputs({folder / name: text for name, text in colmap_texts(model).items()})
