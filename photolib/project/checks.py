"""Checking the fields of a project file: the collector of problems and the checks of each kind of field.

Every check records what is wrong (the item and the problem) in an
:class:`Errors` instead of raising, so that the whole file is checked
and every problem reported together as one :class:`ProjectError`, grouped
and bounded (a problem that repeats is one line).  Used by
photolib.project for both forms of file.
"""
import json
import math

__all__ = ["ProjectError", "COMMENT_KEYS", "MAX_ID_LENGTH", "MAX_MAGNITUDE", "SIGMA_RANGE"]

COMMENT_KEYS = ("comment", "description")

#: at most this many distinct problems are listed; the rest are counted ("... and N more")
SHOWN_PROBLEMS = 20
#: items named per problem when one problem repeats (a typo used 36 times is one line)
SHOWN_ITEMS = 3


class ProjectError(ValueError):
    """A project file that cannot be used; ``errors`` lists the problems found.

    Each entry of ``errors`` is one line ``FILE: ITEM: PROBLEM``; a problem
    that repeats is one line naming its first items and the count
    (``FILE: ITEM, ITEM, ITEM and 33 more: PROBLEM``).  ``count`` is the
    number of problems; ``hidden`` the distinct problems not listed.
    """

    def __init__(self, source, errors, count=None, hidden=0):
        self.source = str(source)
        self.errors = list(errors)
        self.count = len(self.errors) if count is None else int(count)
        self.hidden = int(hidden)
        n = self.count
        head = f"{self.source}: {n} error{'s' if n != 1 else ''} in the project file"
        lines = [f"  - {e}" for e in self.errors]
        if self.hidden:
            lines.append(f"  ... and {self.hidden} more distinct problem{'s' if self.hidden != 1 else ''} "
                         "(fix these first)")
        super().__init__(head + "\n" + "\n".join(lines))


class Errors:
    """The problems found, grouped by their text and bounded in memory and in output.

    A problem that repeats (one typo used by 36 items, a million unseen
    points) is kept once with its count and its first SHOWN_ITEMS items;
    after SHOWN_PROBLEMS distinct problems the rest are only counted.
    """

    def __init__(self, source):
        self.source = source
        self.problems = {}          # problem -> [count, first items]
        self.count = 0
        self.hidden = set()

    def add(self, where, problem):
        self.count += 1
        entry = self.problems.get(problem)
        if entry is None:
            if len(self.problems) >= SHOWN_PROBLEMS:
                if len(self.hidden) < 100_000:
                    self.hidden.add(problem)
                return
            entry = self.problems[problem] = [0, []]
        entry[0] += 1
        if len(entry[1]) < SHOWN_ITEMS:
            entry[1].append(where)

    @property
    def messages(self):
        out = []
        for problem, (count, items) in self.problems.items():
            more = f" and {count - len(items)} more" if count > len(items) else ""
            out.append(f"{self.source}: {', '.join(items)}{more}: {problem}")
        return out

    def raise_if_any(self):
        if self.count:
            raise ProjectError(self.source, self.messages, count=self.count, hidden=len(self.hidden))


def type_name(value):
    return {dict: "an object", list: "a list", str: "a string", bool: "true/false",
            type(None): "null", int: "a number", float: "a number"}.get(type(value), type(value).__name__)


def is_number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool)


#: no number of a file may exceed this magnitude (its square must stay finite)
MAX_MAGNITUDE = 1e100
#: a standard deviation, converted to metres or radians, lies in this range: below it a weight
#: 1/sigma^2 is beyond double precision, above it the observation carries no information
SIGMA_RANGE = (1e-12, 1e12)


def check_number(errors, where, name, value, *, positive=False, integer=False, sigma_factor=None):
    """The value as float, or None after recording what is wrong with it.

    ``sigma_factor`` (metres or radians per file unit) marks a standard
    deviation and checks it against :data:`SIGMA_RANGE`.
    """
    if not is_number(value):
        errors.add(where, f"{name} must be a number, got {type_name(value)} {short(value)}")
        return None
    try:
        number = float(value)
    except OverflowError:
        number = math.inf
    if math.isnan(number):
        errors.add(where, f"{name} is NaN")
        return None
    if not math.isfinite(number) or abs(number) > MAX_MAGNITUDE:
        errors.add(where, f"{name} is too large ({short(value, 24)}; at most {MAX_MAGNITUDE:g} in magnitude)"
                   if math.isfinite(number) or isinstance(value, int)
                   else f"{name} is not finite ({value}: infinity, or a number beyond 1e308)")
        return None
    if integer and number != int(number):
        errors.add(where, f"{name} must be a whole number, got {value}")
        return None
    if positive and number <= 0:
        if "sigma" in name:
            errors.add(where, f"{name}: a standard deviation must be positive, got {value}")
        else:
            errors.add(where, f"{name} must be positive, got {value}")
        return None
    if sigma_factor is not None and not SIGMA_RANGE[0] <= number * sigma_factor <= SIGMA_RANGE[1]:
        low, high = (b / sigma_factor for b in SIGMA_RANGE)
        errors.add(where, f"{name}: a standard deviation of {value} is outside the usable range "
                   f"[{low:.3g}, {high:.3g}] in the file's unit ({SIGMA_RANGE[0]:g} to {SIGMA_RANGE[1]:g} m or rad)")
        return None
    return number


def short(value, width=40):
    """At most ``width`` characters of a value's JSON, for messages."""
    try:
        text = json.dumps(value, ensure_ascii=True)
    except (ValueError, TypeError, RecursionError):
        text = type(value).__name__
    return text if len(text) <= width else text[:width - 3] + "..."


def number_field(errors, where, obj, key, *, required=True, positive=False, integer=False, sigma_factor=None):
    if key not in obj or (obj[key] is None and not required):
        if required:
            errors.add(where, f"missing field {key!r}")
        return None
    return check_number(errors, where, f"field {key!r}", obj[key], positive=positive, integer=integer,
                         sigma_factor=sigma_factor)


def vector_field(errors, where, obj, key, size, *, required=False, positive=False, sigma_factor=None):
    """A list of ``size`` numbers as a tuple of floats, or None (null is the same as absent)."""
    if key not in obj or obj[key] is None:
        if required:
            errors.add(where, f"missing field {key!r}")
        return None
    value = obj[key]
    if not isinstance(value, list) or len(value) != size:
        errors.add(where, f"field {key!r} must be a list of {size} numbers, got {short(value, 60)}")
        return None
    numbers = [check_number(errors, where, f"{key}[{k}]", v, positive=positive, sigma_factor=sigma_factor)
               for k, v in enumerate(value)]
    return None if any(n is None for n in numbers) else tuple(numbers)


def sigma_field(errors, where, obj, key, size, factor, *, required=False):
    """A standard deviation: one positive number (used for every component) or ``size`` of them.

    ``factor`` converts the file's unit to metres or radians (for the range check).
    """
    if key not in obj or obj[key] is None:
        if required:
            errors.add(where, f"missing field {key!r}")
        return None
    value = obj[key]
    if isinstance(value, list):
        return vector_field(errors, where, obj, key, size, positive=True, sigma_factor=factor)
    number = check_number(errors, where, f"field {key!r}", value, positive=True, sigma_factor=factor)
    return None if number is None else (number,) * size


#: the longest id accepted (ids label reports, figures and messages)
MAX_ID_LENGTH = 200


def id_problem(value):
    """What is wrong with ``value`` as an id (None when it is a valid one).

    An id is a non-empty string (a number is read as its string) of at most
    MAX_ID_LENGTH printable characters: no control characters, no lone
    surrogates (which no file or terminal can encode).
    """
    if isinstance(value, bool) or not isinstance(value, (str, int)):
        return f"must be a string, got {type_name(value)} {short(value, 24)}"
    text = str(value) if not isinstance(value, int) or abs(value) < 10 ** 30 else ""
    if not text:
        return "must be a non-empty string" if value == "" else "is a number too long for an id"
    if len(text) > MAX_ID_LENGTH:
        return f"is {len(text)} characters long; an id has at most {MAX_ID_LENGTH}"
    if not text.isprintable():
        bad = next(c for c in text if not c.isprintable())
        return f"contains the unprintable character {ascii(bad)} (ids are printable text)"
    return None


def id_field(errors, where, obj, key="id"):
    """The id under ``key`` as a string, or None after recording what is wrong."""
    if key not in obj:
        errors.add(where, f"missing field {key!r}")
        return None
    problem = id_problem(obj[key])
    if problem:
        errors.add(where, f"field {key!r} {problem}")
        return None
    return str(obj[key])


def quote(text, width=60):
    """repr of a name or id, at most ``width`` characters (surrogates and controls escaped)."""
    text = repr(text) if isinstance(text, str) else short(text, width)
    return text if len(text) <= width else text[:width - 4] + "...'"


def text_field(errors, where, obj, key):
    """An optional free text (a title, a name): a string without lone surrogates, "" when absent or null."""
    value = obj.get(key)
    if value is None:
        return ""
    if not isinstance(value, str):
        errors.add(where, f"field {key!r} must be a string, got {type_name(value)} {short(value, 24)}")
        return ""
    try:
        value.encode("utf-8")
    except UnicodeEncodeError:
        errors.add(where, f"field {key!r} contains a lone surrogate (\\ud800-\\udfff), which no file can hold")
        return ""
    if len(value) > 10_000:
        errors.add(where, f"field {key!r} is {len(value)} characters long; at most 10000")
        return ""
    return value


def unknown_fields(errors, where, obj, known):
    for key in obj:
        if key not in known and key not in COMMENT_KEYS:
            errors.add(where, f"unknown field {quote(key)} (known fields: {', '.join(known)})")


def object_list(errors, data, key, *, required=True):
    """The list under ``key`` keeping only its objects (others are reported); null is absent."""
    if key not in data or (data[key] is None and not required):
        if required:
            errors.add(key, f"missing section {key!r}")
        return []
    items = data[key]
    if not isinstance(items, list):
        errors.add(key, f"must be a list, got {type_name(items)}")
        return []
    out = []
    for i, item in enumerate(items):
        if isinstance(item, dict):
            out.append((i, item))
        else:
            errors.add(f"{key}[{i}]", f"must be an object, got {type_name(item)}")
    return out


def _label(section, i, item, *keys):
    """``photos[2] (id 'P3')`` or ``photo_coordinates[17] (photo 'P3', point 'rock_2')``."""
    parts = [f"{k} {quote(item[k], 40)}" for k in keys
             if isinstance(item.get(k), (str, int)) and not isinstance(item.get(k), bool) and not id_problem(item[k])]
    return f"{section}[{i}]" + (f" ({', '.join(parts)})" if parts else "")
