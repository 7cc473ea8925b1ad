"""``"use": false`` and ``"check": true`` in a project file: what is left out of the adjustment, and why.

``"use": false`` on a photo, a photo coordinate or a control item excludes it
(a photo together with its photo coordinates).  The entry is still checked
like every other (its place in the file keeps its index in every message);
:func:`leave_out` then drops it before the coverage checks, so a point left
on one photo by an exclusion is reported as such.

``"check": true`` on a distance keeps it out of the adjustment as a *check
distance* (Metashape's check scale bars are the model): :func:`leave_out`
moves it from the control to ``checks``, and the report gives the adjusted
minus known difference with its standard deviation.
"""
from collections import namedtuple

from .checks import _label, quote, type_name

__all__ = ["Exclusion", "flags", "leave_out"]

LABEL_KEYS = {"photos": ("id",), "photo_coordinates": ("photo", "point"), "control": ("name", "type")}
WHAT = {"photos": "photo", "photo_coordinates": "photo coordinate", "control": "control item"}


#: (where in the file, what) of one entry left out by ``"use": false``
Exclusion = namedtuple("Exclusion", "where what")


def _flag(errors, where, raw, key):
    """The boolean ``raw[key]`` or None when absent; a non-boolean is an error (None)."""
    if key not in raw:
        return None
    value = raw[key]
    if not isinstance(value, bool):
        errors.add(where, f"field {key!r} must be true or false, got {type_name(value)}")
        return None
    return value


def flags(errors, data):
    """({section: {index: label}} of the entries with ``"use": false``, {control index} with ``"check": true``)."""
    unused, checks = {s: {} for s in LABEL_KEYS}, set()
    if not isinstance(data, dict):
        return unused, checks
    for section, keys in LABEL_KEYS.items():
        rows = data.get(section)
        if not isinstance(rows, list):
            continue
        for i, raw in enumerate(rows):
            if not isinstance(raw, dict) or ("use" not in raw and "check" not in raw):
                continue
            where = _label(section, i, raw, *keys)
            if _flag(errors, where, raw, "use") is False:
                unused[section][i] = where
            if section == "control" and _flag(errors, where, raw, "check"):
                if raw.get("type") != "distance":
                    errors.add(where, f"'check': true applies to distances only, not to a {raw.get('type')!s}")
                else:
                    checks.add(i)
    return unused, checks


def _control_index(where):
    """i of an origin ``control[i]``; None for a point's own control (``points[j].control``)."""
    return int(where[len("control["):-1]) if where.startswith("control[") and where.endswith("]") else None


def leave_out(errors, unused, checks, photos, observations, links, control, origin, datum_ids=()):
    """Drop the unused entries and move the check distances out of the control.

    Returns (photos, observations, links, control, origin, checks as (item, origin) pairs, [Exclusion]).
    A control item or a datum hold naming an excluded photo is an error naming both.
    """
    excluded = [Exclusion(where, WHAT[section])
                for section in LABEL_KEYS for where in unused[section].values()]
    dropped = {p.id for p in photos if p.index in unused["photos"]}
    photos = [p for p in photos if p.index not in unused["photos"]]
    on_dropped = sum(o.photo in dropped for o in observations)
    if on_dropped:
        excluded.append(Exclusion("photo_coordinates", f"{on_dropped} photo coordinates on the excluded photos"))
    left_out = {(o.photo, o.point) for o in observations if o.index in unused["photo_coordinates"]}
    observations = [o for o in observations if o.index not in unused["photo_coordinates"] and o.photo not in dropped]
    links = [link for link in links if link not in left_out and link[0] not in dropped]
    pairs, checked = [], []
    for item, where in zip(control, origin):
        i = _control_index(where)
        if i in unused["control"]:
            continue
        for pid in sorted(set(item.points) & dropped):
            named = f"{where} (name {quote(item.name, 40)})" if item.name else where
            errors.add(named, f"names photo {quote(pid)}, which is excluded (\"use\": false)")
        (checked if i in checks else pairs).append((item, where))
    for pid in set(datum_ids) & dropped:
        errors.add("options.datum", f"holds photo {quote(pid)}, which is excluded (\"use\": false)")
    return (photos, observations, links, [c for c, _ in pairs], [w for _, w in pairs], checked, excluded)
