"""A list section of a JSON result held as columns: written in one formatted pass, or as dicts on request.

A result file has a line per object point and per photo coordinate: on a
network of 20,000 points and 200,000 photo coordinates, building a dict per
line and encoding each with ``json.dumps`` is slower than the adjustment
itself.  :class:`JsonTable` keeps the columns (numpy arrays of numbers,
lists of ids) and encodes each column at once; a row is then one ``%``
format of strings.  The text is the same, character for character, as
``json.dumps`` of the row's dict (photolib.project.files.format_json):
the same keys in the same order, floats by ``float.__repr__``, strings by
the encoder of ``json.dumps(..., ensure_ascii=False)``.
"""
from json.encoder import encode_basestring

import numpy as np

__all__ = ["JsonTable", "plain"]


def plain(sections):
    """A result dict with its :class:`JsonTable` sections as lists of dicts (what ``json.loads`` gives)."""
    return {key: value.dicts() if isinstance(value, JsonTable) else value for key, value in sections.items()}


class JsonTable:
    """Rows of a list section as columns (see the module docstring).

    ``fields``: (key, values, kind) in the order of the keys of a row;
    ``values`` a float array (N,), (N, k) or (N, k, m) (a number, a list of k
    numbers or k lists of m numbers per row) or a list of N ids or integers; ``kind``:

    * ``"number"``: a non-finite value is refused (ValueError, as ``json.dumps``
      with ``allow_nan=False``);
    * ``"number_or_null"``: a non-finite value is written as null;
    * ``"value"``: ids (strings) or integers;
    * ``"optional"``: ids or integers, a row whose value is None has no such key.
    """

    def __init__(self, fields):
        self.fields = [(key, values, kind) for key, values, kind in fields]
        sizes = {len(values) for _, values, _ in self.fields}
        if len(sizes) > 1:
            raise ValueError(f"JsonTable: columns of different lengths {sorted(sizes)}")
        self.n_rows = sizes.pop() if sizes else 0
        if self.fields and self.fields[0][2] == "optional":
            raise ValueError("JsonTable: the first key of a row cannot be optional")

    def __len__(self):
        return self.n_rows

    def lines(self, start=0, stop=None):
        """The rows ``start:stop`` as JSON text, one string per row."""
        template, columns = [], []
        for n, (key, values, kind) in enumerate(self.fields):
            values = values[start:stop]
            prefix = (", " if n else "") + encode_basestring(key) + ": "
            if kind == "optional":
                template.append("%s")
                columns.append(["" if v is None else prefix + _encode_value(v) for v in values])
            else:
                template.append(prefix.replace("%", "%%") + "%s")
                columns.append(_encoded(values, kind))
        row = "{" + "".join(template) + "}"
        return [row % values for values in zip(*columns)]

    def dicts(self):
        """The rows as dicts (what ``json.loads`` of :meth:`lines` gives)."""
        columns = []
        for key, values, kind in self.fields:
            if isinstance(values, np.ndarray):
                plain = values.tolist()
                if kind == "number_or_null" and not np.isfinite(values).all():
                    finite = np.isfinite(values).tolist()
                    plain = [_nulls(v, f) for v, f in zip(plain, finite)]
                columns.append(plain)
            else:
                columns.append(list(values))
        keys = [(key, kind == "optional") for key, _, kind in self.fields]
        return [{key: v for (key, optional), v in zip(keys, row) if not (optional and v is None)}
                for row in zip(*columns)]


def _nulls(value, finite):
    if isinstance(value, list):
        return [v if f else None for v, f in zip(value, finite)]
    return value if finite else None


def _encode_value(value):
    return encode_basestring(value) if isinstance(value, str) else int.__repr__(int(value))


def _encoded(values, kind):
    """A column as a list of JSON texts."""
    if not isinstance(values, np.ndarray):           # ids repeat (a photo's on every line): each encoded once
        texts = {v: _encode_value(v) for v in set(values)}
        return list(map(texts.__getitem__, values))
    values = np.asarray(values, dtype=float)
    finite = np.isfinite(values)
    if kind == "number" and not finite.all():
        raise ValueError("Out of range float values are not JSON compliant")
    return _nested(values, finite)


def _nested(values, finite):
    """A column of numbers (N,), lists (N, k) or lists of lists (N, k, m) as JSON texts."""
    if values.ndim == 1:
        return _numbers(values, finite)
    parts = [_nested(values[:, c], finite[:, c]) for c in range(values.shape[1])]
    return ["[" + ", ".join(t) + "]" for t in zip(*parts)] if parts else ["[]"] * len(values)


def _numbers(column, finite):
    text = list(map(float.__repr__, column.tolist()))
    if not finite.all():
        for i in np.flatnonzero(~finite).tolist():
            text[i] = "null"
    return text
