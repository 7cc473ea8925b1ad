"""The points and photo coordinates of a project file checked as columns: the common, valid case in one pass.

A network of 200,000 photo coordinates checked field by field
(photolib.project.validate) spends seconds on the checks alone.
:func:`photo_coordinates` checks the whole section at once (every entry an
object of known fields, known photo and point ids, numbers of the allowed
magnitude, standard deviations in :data:`SIGMA_RANGE`, no measurement
twice) and returns the validated measurements, :func:`points` the same for
the object points (valid unique ids, approximations of three numbers);
if anything at all is unusual they return None, and the field-by-field
validation runs instead, which names every problem.  Both give the same
content.
"""
import numpy as np

from .checks import COMMENT_KEYS, MAX_ID_LENGTH, MAX_MAGNITUDE, SIGMA_RANGE
from .format import PHOTO_COORDINATE_FIELDS, POINT_FIELDS, ObjectPoint, PhotoCoordinate

__all__ = ["photo_coordinates", "points"]

NUMBER_TYPES = {int, float}
ALLOWED_FIELDS = frozenset(PHOTO_COORDINATE_FIELDS + COMMENT_KEYS)
ALLOWED_POINT_FIELDS = frozenset(POINT_FIELDS + COMMENT_KEYS)


def points(raw, to_m):
    """(ObjectPoints, {id: position}, [(position, entry) with control]) of a valid section, or None.

    The ``control`` of a point is left to the caller (photolib.project.control_fields
    checks it field by field: control points are few).
    """
    if not isinstance(raw, list) or not raw:
        return None
    if not all(type(r) is dict for r in raw) or not all(r.keys() <= ALLOWED_POINT_FIELDS for r in raw):
        return None
    try:
        ids = [r["id"] for r in raw]
    except KeyError:
        return None
    if not _valid_ids(ids) or len(set(ids)) != len(ids):
        return None
    given = [r.get("approximate") for r in raw]
    listed = [a for a in given if a is not None]
    if not all(type(a) is list and len(a) == 3 for a in listed):
        return None
    approximate = _numbers([c for a in listed for c in a]) if listed else np.zeros(0)
    if approximate is None:
        return None
    coordinates = iter((approximate.reshape(-1, 3) * to_m).tolist())
    out = [ObjectPoint(pid, None if a is None else tuple(next(coordinates)), i)
           for i, (pid, a) in enumerate(zip(ids, given))]
    with_control = [(i, r) for i, r in enumerate(raw) if r.get("control") is not None]
    return out, {pid: i for i, pid in enumerate(ids)}, with_control


def _valid_ids(ids):
    """True when every id is a non-empty printable string of at most MAX_ID_LENGTH (checks.id_problem)."""
    return (all(type(i) is str for i in ids) and all(map(str.isprintable, ids))
            and 0 < min(map(len, ids)) and max(map(len, ids)) <= MAX_ID_LENGTH)


def photo_coordinates(raw, photo_to_m, photo_ids, point_ids):
    """The list of PhotoCoordinate of a valid section ``raw``, or None when any entry needs the full checks.

    ``photo_ids``, ``point_ids`` the valid ids of the file ({id: position}).
    """
    if not isinstance(raw, list) or not raw:
        return None
    if not all(type(r) is dict for r in raw) or not all(r.keys() <= ALLOWED_FIELDS for r in raw):
        return None
    try:
        photos = [r["photo"] for r in raw]
        points = [r["point"] for r in raw]
        x, y = _numbers([r["x"] for r in raw]), _numbers([r["y"] for r in raw])
        sigma = _sigmas([r["sigma"] for r in raw])
        known = set(photos) <= photo_ids.keys() and set(points) <= point_ids.keys()
    except (KeyError, TypeError):              # a missing field, or an id that is a list or an object
        return None
    if not known or x is None or y is None or sigma is None or len(set(zip(photos, points))) != len(raw):
        return None
    sigma_m = sigma * photo_to_m
    if not (np.all(sigma > 0) and np.all(sigma_m >= SIGMA_RANGE[0]) and np.all(sigma_m <= SIGMA_RANGE[1])):
        return None
    columns = zip(photos, points, (x * photo_to_m).tolist(), (y * photo_to_m).tolist(), sigma_m[:, 0].tolist(),
                  sigma_m[:, 1].tolist())
    return [PhotoCoordinate(photo, point, (x_m, y_m), (sx, sy), i)
            for i, (photo, point, x_m, y_m, sx, sy) in enumerate(columns)]


def _numbers(values):
    """A float array of JSON numbers (no true/false) of at most MAX_MAGNITUDE, or None."""
    if not {type(v) for v in values} <= NUMBER_TYPES:
        return None
    try:
        array = np.array(values, dtype=float)
    except OverflowError:                      # an integer beyond 1e308
        return None
    return array if np.all(np.abs(array) <= MAX_MAGNITUDE) else None     # NaN and Infinity fail here


def _sigmas(values):
    """(N, 2) standard deviations: one number for both coordinates, or a list of two; else None."""
    kinds = {type(v) for v in values}
    if kinds <= NUMBER_TYPES:
        single = _numbers(values)
        return None if single is None else np.repeat(single[:, None], 2, axis=1)
    if kinds <= NUMBER_TYPES | {list} and all(len(v) == 2 for v in values if type(v) is list):
        pairs = _numbers([c for v in values for c in (v if type(v) is list else (v, v))])
        return None if pairs is None else pairs.reshape(-1, 2)
    return None
