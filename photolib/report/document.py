"""Readable reports of an adjustment: plain text for the terminal, Markdown or HTML for a file.

A :class:`Report` is a list of blocks (headings, paragraphs, tables) built
once and rendered as text, Markdown or one self-contained HTML page (figures
embedded as data URIs, readable offline), so they always say the same thing.  :func:`bundle_report` and :func:`orientation_report` build
the report of the simultaneous and the sequential system from a validated
project and the result of its adjustment; all values are shown in the units
of the input file.
"""
import base64
import html
import math

import numpy as np

__all__ = ["Report", "format_value"]


class Report:
    """Headings, paragraphs and tables, rendered as text or Markdown."""

    def __init__(self, title):
        self.title = title
        self.blocks = []

    def heading(self, text):
        self.blocks.append(("heading", text))
        return self

    def paragraph(self, text):
        self.blocks.append(("paragraph", text))
        return self

    def bullets(self, items):
        self.blocks.append(("bullets", list(items)))
        return self

    def table(self, header, rows, align=None):
        """A table; ``align`` one of 'l'/'r' per column (numbers right by default, :func:`numeric_alignment`)."""
        rows = [[str(c) for c in row] for row in rows]
        if align is None:
            align = [numeric_alignment([r[k] for r in rows]) for k in range(len(header))]
        self.blocks.append(("table", (list(header), rows, list(align))))
        return self

    # -- rendering ----------------------------------------------------------

    def to_text(self):
        out = [self.title, "=" * len(self.title)]
        for kind, content in self.blocks:
            out.append("")
            if kind == "heading":
                out += [content, "-" * len(content)]
            elif kind == "paragraph":
                out += _wrap(content, 88)
            elif kind == "bullets":
                for item in content:
                    lines = _wrap(item, 84)
                    out += ["  - " + lines[0]] + ["    " + line for line in lines[1:]]
            else:
                out += _text_table(*content)
        return "\n".join(out) + "\n"

    def to_markdown(self):
        out = [f"# {self.title}"]
        for kind, content in self.blocks:
            out.append("")
            if kind == "heading":
                out.append(f"## {content}")
            elif kind == "paragraph":
                out.append(content)
            elif kind == "bullets":
                out += [f"- {item}" for item in content]
            else:
                header, rows, align = content
                out.append("| " + " | ".join(_md_cell(h) for h in header) + " |")
                out.append("|" + "|".join("---:" if a == "r" else "---" for a in align) + "|")
                out += ["| " + " | ".join(_md_cell(c) for c in row) + " |" for row in rows]
        return "\n".join(out) + "\n"


    def to_html(self, figures=None):
        """One self-contained HTML page: the same blocks as :meth:`to_markdown`, then ``figures``
        ({file name: PNG bytes}) embedded as data URIs, so the page reads offline."""
        out = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
               f"<title>{html.escape(self.title)}</title>", f"<style>{HTML_STYLE}</style></head><body>",
               f"<h1>{html.escape(self.title)}</h1>"]
        for kind, content in self.blocks:
            if kind == "heading":
                out.append(f"<h2>{html.escape(content)}</h2>")
            elif kind == "paragraph":
                out.append(f"<p>{html.escape(content)}</p>")
            elif kind == "bullets":
                out.append("<ul>" + "".join(f"<li>{html.escape(item)}</li>" for item in content) + "</ul>")
            else:
                out.append(_html_table(*content))
        if figures:
            out.append("<h2>Figures</h2>")
            for name, png in figures.items():
                data = base64.b64encode(png).decode("ascii")
                out.append(f'<figure><img alt="{html.escape(name)}" src="data:image/png;base64,{data}">'
                           f"<figcaption>{html.escape(name)}</figcaption></figure>")
        out.append("</body></html>")
        return "\n".join(out) + "\n"


HTML_STYLE = ("body{font-family:sans-serif;max-width:60em;margin:2em auto;padding:0 1em;line-height:1.4}"
              "table{border-collapse:collapse;margin:0.5em 0;font-size:0.9em}"
              "th,td{border:1px solid #ccc;padding:0.2em 0.5em}th{background:#f3f3f3}"
              "td.r{text-align:right;font-variant-numeric:tabular-nums}"
              "img{max-width:100%}figure{margin:1em 0}figcaption{color:#555;font-size:0.85em}")


def _html_table(header, rows, align):
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f'<td class="{a}">{html.escape(c)}</td>' for c, a in zip(row, align)) + "</tr>"
                   for row in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def numeric_alignment(column):
    """'r' for a column of texts that all look like numbers, otherwise 'l' (an empty column: 'l')."""
    return "r" if column and all(_looks_numeric(c) for c in column) else "l"


def _looks_numeric(text):
    text = text.strip()
    if text in ("", "-", "free", "n/a"):
        return True
    try:
        float(text.split()[0].replace("*", ""))
        return True
    except ValueError:
        return False


def _md_cell(text):
    return str(text).replace("|", "\\|")


def _wrap(text, width):
    words, lines, line = text.split(), [], ""
    for word in words:
        if line and len(line) + 1 + len(word) > width:
            lines.append(line)
            line = word
        else:
            line = f"{line} {word}" if line else word
    return lines + [line] if line else [""]


def _text_table(header, rows, align):
    cells = [header] + rows
    widths = [max(len(r[k]) for r in cells) for k in range(len(header))]

    def line(row):
        return "  ".join(c.rjust(w) if a == "r" else c.ljust(w) for c, w, a in zip(row, widths, align)).rstrip()

    return [line(header), "  ".join("-" * w for w in widths)] + [line(r) for r in rows]


def format_value(value, digits=6):
    """A float with ``digits`` significant figures; '-' for None, 'nan' kept visible."""
    if value is None:
        return "-"
    value = float(value)
    if not math.isfinite(value):
        return str(value)
    if value == 0.0:
        return "0"
    magnitude = math.floor(math.log10(abs(value)))
    if -4 <= magnitude < 7:
        decimals = max(0, digits - 1 - magnitude)
        return f"{value:.{decimals}f}"
    return f"{value:.{digits - 1}e}"


def format_values(values, digits=6):
    """:func:`format_value` of every value of a float array, the common fixed-point case vectorized."""
    values = np.asarray(values, dtype=float).reshape(-1)
    out = [None] * len(values)
    with np.errstate(divide="ignore", invalid="ignore"):
        exponent = np.log10(np.abs(values))
        near = np.flatnonzero(np.abs(exponent - np.round(exponent)) < 1e-9)   # next to a power of ten:
    magnitude = np.floor(exponent)
    magnitude[near] = [math.floor(math.log10(abs(v))) if v and math.isfinite(v) else m   # as format_value
                       for v, m in zip(values[near].tolist(), magnitude[near].tolist())]
    fixed = np.isfinite(magnitude) & (magnitude >= -4) & (magnitude < 7)
    decimals = np.maximum(0, digits - 1 - np.where(fixed, magnitude, 0)).astype(int)
    for i, value, d in zip(np.flatnonzero(fixed).tolist(), values[fixed].tolist(), decimals[fixed].tolist()):
        out[i] = f"{value:.{d}f}"
    for i in np.flatnonzero(~fixed).tolist():
        out[i] = format_value(values[i], digits)
    return out


class Display:
    """Conversion of SI values to the units of the input file, for reports and results."""

    def __init__(self, units):
        self.units = units

    def length(self, metres):
        return None if metres is None else float(metres) / self.units.to_m

    def photo(self, metres):
        return None if metres is None else float(metres) / self.units.photo_to_m

    def angle(self, radians):
        return None if radians is None else float(radians) / self.units.to_rad

    def convert(self, unit, value):
        """``unit`` one of "length", "photo", "angle", "" (no unit)."""
        return {"length": self.length, "photo": self.photo, "angle": self.angle}.get(unit, float)(value)

    def name(self, unit):
        return {"length": self.units.length, "photo": self.units.photo_length, "angle": self.units.angle}.get(unit, "")
