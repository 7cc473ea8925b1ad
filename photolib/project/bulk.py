"""The photo coordinates of a project file checked as columns: the common, valid case in one pass.

A network of 200,000 photo coordinates checked field by field
(photolib.project.validate) spends seconds on the checks alone.
:func:`photo_coordinates` checks the whole section at once (every entry an
object of known fields, known photo and point ids, numbers of the allowed
magnitude, standard deviations in :data:`SIGMA_RANGE`, no measurement
twice) and returns the validated measurements; if anything at all is
unusual it returns None, and the field-by-field validation runs instead,
which names every problem.  Both give the same measurements.
"""
import numpy as np

from .checks import COMMENT_KEYS, MAX_MAGNITUDE, SIGMA_RANGE
from .format import PHOTO_COORDINATE_FIELDS, PhotoCoordinate

__all__ = ["photo_coordinates"]

NUMBER_TYPES = {int, float}
ALLOWED_FIELDS = frozenset(PHOTO_COORDINATE_FIELDS + COMMENT_KEYS)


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
    xy = (np.column_stack([x, y]) * photo_to_m).tolist()
    return [PhotoCoordinate(photo, point, tuple(c), tuple(s), i)
            for i, (photo, point, c, s) in enumerate(zip(photos, points, xy, sigma_m.tolist()))]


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
