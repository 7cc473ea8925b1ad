"""Image measurements as CSV plus a camera block (JSON): the form most measuring tools write, as a project.

The CSV has a header row; its columns (any order, names case-insensitive):

    photo, point, x, y          required: the photo and point ids and the measured coordinates
    unit                        optional: "px" (pixel coordinates: u right, v down, the centre of the
                                top-left pixel at (0, 0)) or the photo_length of the cameras file
                                (photo coordinates: x right, y up, from the image centre)
    sigma | sigma_x, sigma_y    optional: standard deviation(s) in the row's unit
    comment                     optional, ignored

The cameras file is a JSON object with ``cameras`` (the project format's camera blocks),
optional ``units`` (default m, mm, deg), optional ``photos`` ([{"id", "camera", "exterior"}]:
which camera took which photo; with a single camera every photo may be left out) and optional
``title``, ``points``, ``control`` and ``options`` copied into the project as they are.  A row
in pixels on a camera in photo_length (or the other way round) is converted by the pixel
convention when the camera gives its pixel pitch and image size.
"""
import csv
import io
from pathlib import Path

import numpy as np

from .cameras import pixels_to_photo
from .colmap_convert import photo_to_pixels
from .format import LENGTH_UNITS, PROJECT_FORMAT, VERSION

__all__ = ["CsvFileError", "COLUMNS", "CAMERAS_SECTIONS", "project_from_csv"]

COLUMNS = ("photo", "point", "x", "y", "unit", "sigma", "sigma_x", "sigma_y", "comment")
CAMERAS_SECTIONS = ("units", "cameras", "photos", "title", "points", "control", "options", "comment",
                    "description")
DEFAULT_UNITS = {"length": "m", "photo_length": "mm", "angle": "deg"}


class CsvFileError(ValueError):
    """Measurements or a cameras file that cannot be read; the message names the file and the line."""


def _rows(path):
    """[(line number, {column: text})] of the CSV file, header checked."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as error:
        raise CsvFileError(f"{path}: cannot read: {getattr(error, 'strerror', None) or error}") from None
    reader = csv.reader(io.StringIO(text))
    try:
        header = next(reader)
    except StopIteration:
        raise CsvFileError(f"{path}: empty: expected a header row with photo, point, x, y") from None
    names = [h.strip().lower() for h in header]
    unknown = [h for h in names if h not in COLUMNS]
    missing = [c for c in ("photo", "point", "x", "y") if c not in names]
    if unknown or missing or len(set(names)) != len(names):
        problem = (f"unknown column {unknown[0]!r}" if unknown else f"missing column {missing[0]!r}" if missing
                   else "a column appears twice")
        raise CsvFileError(f"{path}: line 1: {problem}; the columns are {', '.join(COLUMNS)} "
                           "(photo, point, x, y required)")
    rows = []
    for row in reader:
        line = reader.line_num
        if not row or all(not cell.strip() for cell in row):
            continue
        if len(row) != len(names):
            raise CsvFileError(f"{path}: line {line}: {len(row)} columns, the header has {len(names)}")
        rows.append((line, {n: cell.strip() for n, cell in zip(names, row)}))
    return path, rows


def _number(where, name, text, positive=False):
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not np.isfinite(value) or (positive and value <= 0):
        raise CsvFileError(f"{where}: {name}: {text!r} is not a {'positive' if positive else 'finite'} number")
    return value


def _pitch(camera):
    if isinstance(camera.get("pixel_pitch"), (int, float)):
        return float(camera["pixel_pitch"])
    size = camera.get("sensor_size")
    if isinstance(size, list) and size and isinstance(camera.get("width"), int):
        return float(size[0]) / camera["width"]
    return None


def _convert(where, camera, unit, xy, sigma):
    """(xy, sigma) in the unit of ``camera`` ("px" or photo_length) from a row in ``unit``."""
    camera_unit = "px" if camera.get("unit") == "px" else "photo_length"
    row_unit = "px" if unit == "px" else "photo_length"
    if camera_unit == row_unit:
        return xy, sigma
    pitch, width, height = _pitch(camera), camera.get("width"), camera.get("height")
    if pitch is None or not isinstance(width, int) or not isinstance(height, int):
        raise CsvFileError(f"{where}: the row is in {unit}, camera {camera.get('id')!r} in "
                           f"{camera_unit}: converting needs its pixel_pitch (or sensor_size), width and height")
    if row_unit == "px":
        return tuple(pixels_to_photo(xy, width, height, pitch)), [s * pitch for s in sigma]
    return tuple(photo_to_pixels(xy, width, height, pitch)), [s / pitch for s in sigma]


def _cameras_file(data, source):
    if not isinstance(data, dict):
        raise CsvFileError(f"{source}: expected a JSON object with 'cameras' (and optional units, photos)")
    unknown = [k for k in data if k not in CAMERAS_SECTIONS]
    if unknown:
        raise CsvFileError(f"{source}: unknown section {unknown[0]!r}; known: {', '.join(CAMERAS_SECTIONS)}")
    cameras = data.get("cameras")
    if not isinstance(cameras, list) or not cameras or not all(isinstance(c, dict) for c in cameras):
        raise CsvFileError(f"{source}: 'cameras' must be a non-empty list of camera objects")
    photos = data.get("photos") or []
    if not isinstance(photos, list) or not all(isinstance(p, dict) and "id" in p for p in photos):
        raise CsvFileError(f"{source}: 'photos' must be a list of objects with 'id' and 'camera'")
    return {str(c.get("id")): c for c in cameras}, {str(p["id"]): dict(p) for p in photos}


def _sigma(where, row, default, unit):
    if row.get("sigma_x") or row.get("sigma_y"):
        return [_number(where, name, row.get(name, ""), positive=True) for name in ("sigma_x", "sigma_y")]
    if row.get("sigma"):
        return [_number(where, "sigma", row["sigma"], positive=True)] * 2
    if default is None and unit != "px":
        raise CsvFileError(f"{where}: no sigma for a row in {unit}: add a sigma column or give --sigma")
    return [1.0 if default is None else default] * 2


def project_from_csv(path, cameras_data, cameras_source="cameras", unit=None, sigma=None):
    """The ``photolib-project`` dict of a measurements CSV and the parsed cameras file (module docstring).

    ``unit`` the unit of rows without one (default px), ``sigma`` the standard deviation of rows without one
    (default 1 px; required for rows in photo_length).
    """
    cameras, photos = _cameras_file(cameras_data, cameras_source)
    units = dict(cameras_data.get("units") or DEFAULT_UNITS)
    photo_unit = units.get("photo_length", units.get("length"))
    path, rows = _rows(path)
    measured, point_ids = [], {}
    for line, row in rows:
        where = f"{path}: line {line}"
        for name in ("photo", "point"):
            if not row[name]:
                raise CsvFileError(f"{where}: empty {name} id")
        row_unit = row.get("unit") or unit or "px"
        if row_unit not in ("px", photo_unit):
            known = "px" + (f" or {photo_unit}" if photo_unit in LENGTH_UNITS else "")
            raise CsvFileError(f"{where}: unit {row_unit!r}: the cameras file's photo_length is {photo_unit!r}; "
                               f"a row is in {known}")
        photo = photos.setdefault(row["photo"], {"id": row["photo"]})
        if "camera" not in photo:
            if len(cameras) != 1:
                raise CsvFileError(f"{where}: photo {row['photo']!r} is not in the 'photos' of {cameras_source} "
                                   f"and there are {len(cameras)} cameras: say which camera took it")
            photo["camera"] = next(iter(cameras))
        camera = cameras.get(str(photo["camera"]))
        if camera is None:
            raise CsvFileError(f"{cameras_source}: photo {row['photo']!r} names unknown camera {photo['camera']!r}")
        xy = (_number(where, "x", row["x"]), _number(where, "y", row["y"]))
        xy, s = _convert(where, camera, row_unit, xy, _sigma(where, row, sigma, row_unit))
        measured.append({"photo": row["photo"], "point": row["point"], "x": float(xy[0]), "y": float(xy[1]),
                         "sigma": float(s[0]) if s[0] == s[1] else [float(v) for v in s]})
        point_ids.setdefault(row["point"], None)
    points = list(cameras_data.get("points") or [])
    listed = {str(p.get("id")) for p in points if isinstance(p, dict)}
    points += [{"id": q} for q in point_ids if q not in listed]
    project = {"format": PROJECT_FORMAT, "version": VERSION,
               "title": cameras_data.get("title") or f"measurements {path}", "units": units,
               "cameras": list(cameras.values()), "photos": list(photos.values()), "points": points,
               "photo_coordinates": measured}
    for section in ("control", "options"):
        if cameras_data.get(section) is not None:
            project[section] = cameras_data[section]
    return project
