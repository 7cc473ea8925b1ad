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

The formats' vocabulary and the validated content live in
photolib.project.format, the validation in photolib.project.validate, the
conversions to and from the systems in photolib.project.convert.
"""
from contextlib import contextmanager
import gc
import json
import os
from pathlib import Path
import stat

import numpy as np

from .checks import ProjectError
from .format import MODEL_FORMAT
from .json_rows import JsonTable
from .outputs import plan_outputs, write_planned
from .validate import validate_model, validate_project

__all__ = ["read_project", "read_model", "read_any", "write_json_atomic", "write_text_atomic",
    "write_outputs", "format_json", "format_json_chunks", "load_json", "collection_paused"]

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


def _nesting_depth(value, text=None):
    """The depth of nested lists and objects of parsed JSON, without recursion.

    From ``text``, the JSON it was parsed from, when it has no backslash (so
    every quote opens or closes a string): its brackets outside strings, counted
    with numpy a block at a time.
    """
    if text is not None and "\\" not in text:
        return _text_depth(text.encode("utf-8"))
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


def _text_depth(data, block=1 << 22):
    """The deepest bracket of JSON bytes ``data`` without backslashes (see :func:`_nesting_depth`)."""
    deepest = depth = 0
    in_string = False
    for start in range(0, len(data), block):
        chunk = np.frombuffer(data, dtype=np.uint8, count=min(block, len(data) - start), offset=start)
        marks = np.flatnonzero((chunk == 34) | (chunk == 91) | (chunk == 93) | (chunk == 123) | (chunk == 125))
        chars = chunk[marks]
        quotes = np.cumsum(chars == 34) + in_string         # quotes so far (odd: inside a string)
        outside = (quotes % 2 == 0) & (chars != 34)
        steps = np.where((chars[outside] == 91) | (chars[outside] == 123), 1, -1)
        levels = depth + np.cumsum(steps)
        deepest = max(deepest, int(levels.max(initial=depth)))
        depth = int(levels[-1]) if len(levels) else depth
        in_string = bool(quotes[-1] % 2) if len(quotes) else in_string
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
    if _nesting_depth(data, text) > MAX_NESTING:
        raise ProjectError(path, [too_deep])
    return data


class _DuplicateKey(ValueError):
    pass


def _no_duplicate_keys(pairs):
    out = dict(pairs)
    if len(out) == len(pairs):
        return out
    seen = set()
    for key, _ in pairs:
        if key in seen:
            near = json.dumps(dict(pairs[:4]), ensure_ascii=True, default=str)[:80] if len(pairs) < 10_000 else ""
            raise _DuplicateKey(f"field {key!r} appears twice in the same object" + (f" (near {near})" if near else ""))
        seen.add(key)
    return out


@contextmanager
def collection_paused():
    """Python's cyclic garbage collection paused (and restored) while a large file becomes objects.

    Reading makes millions of lists and dicts that all stay alive; every collection the
    allocations trigger would traverse all of them again (validating 200,000 photo
    coordinates took three times as long).  Reference counting still frees as usual.
    """
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


def read_project(path):
    """Read and validate a ``photolib-project`` file -> :class:`Project`."""
    with collection_paused():
        return validate_project(load_json(path), source=str(path))


def read_model(path):
    """Read and validate a ``photolib-model`` file -> :class:`ModelProject`."""
    with collection_paused():
        return validate_model(load_json(path), source=str(path))


def read_any(path):
    """A :class:`Project` or :class:`ModelProject`, by the file's ``format`` field."""
    with collection_paused():
        data = load_json(path)
        if isinstance(data, dict) and data.get("format") == MODEL_FORMAT:
            return validate_model(data, source=str(path))
        return validate_project(data, source=str(path))


def write_text_atomic(path, text):
    """Write ``text`` to ``path`` completely or not at all (see :func:`write_outputs`)."""
    return write_outputs({path: text})[0]


def format_json(data):
    """JSON text of a dict, one line per top-level field and per entry of a list section.

    Small and readable (one photo, point or measurement per line) and still
    plain JSON; NaN and infinity are refused (ValueError).  A section held
    as a :class:`photolib.project.json_rows.JsonTable` is written from its
    columns in one pass, with the same text as the list of its dicts.
    """
    return "".join(format_json_chunks(data))


def format_json_chunks(data, rows=20_000):
    """The text of :func:`format_json` in pieces, a JsonTable ``rows`` lines at a time (for large files)."""
    def one(value):
        return json.dumps(value, allow_nan=False, ensure_ascii=False)

    yield "{\n"
    for n, (key, value) in enumerate(data.items()):
        head = (",\n" if n else "") + f" {one(key)}: "
        if isinstance(value, JsonTable):
            if not len(value):
                yield head + "[]"
                continue
            yield head + "[\n  "
            for start in range(0, len(value), rows):
                yield (",\n  " if start else "") + ",\n  ".join(value.lines(start, start + rows))
            yield "\n ]"
        elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            yield head + "[\n" + ",\n".join(f"  {one(v)}" for v in value) + "\n ]"
        else:
            yield head + one(value)
    yield "\n}\n"


def write_outputs(outputs, protect=()):
    """Write several files all together or none: {path: str or bytes}.

    The paths are checked first (photolib.project.outputs.plan_outputs: new or
    regular files, no two the same, none in ``protect``, the input files:
    an OutputError, a ValueError, before anything is written); each file is
    written to a temporary file in its own folder and all are renamed into
    place only when all are complete.
    """
    named = {str(path): content for path, content in outputs.items()}
    plan = plan_outputs({name: name for name in named}, protect=protect)
    return write_planned(plan, named)


def write_json_atomic(path, data):
    """Write ``data`` as JSON (:func:`format_json`), completely or not at all (NaN is refused)."""
    return write_text_atomic(path, format_json(data))
