"""The tables of a ``photolib-result`` as CSV and PLY, for spreadsheets, GIS and point-cloud viewers.

``export csv RESULT.json DIR`` writes, in the result's units (lengths, photo_length, angle):

* ``points.csv``     id, X, Y, Z, sX, sY, sZ
* ``points.ply``     ASCII PLY: x y z and the standard deviations sx sy sz as extra vertex properties
* ``photos.csv``     id, omega, phi, kappa, X, Y, Z and their standard deviations somega ... sZ
* ``residuals.csv``  photo, point, vx, vy, the redundancy numbers rx, ry and Baarda's wx, wy

Numbers are written with Python's shortest round-trip text (``repr``): reading them back gives
the values of the result file bit for bit.  Standard deviations are a priori, as in the result.
"""
import csv
import io

__all__ = ["result_tables", "TABLES"]

TABLES = ("points.csv", "points.ply", "photos.csv", "residuals.csv")
EXTERIOR = ("omega", "phi", "kappa", "X", "Y", "Z")


def _text(value):
    return "" if value is None else repr(float(value)) if isinstance(value, (int, float)) else str(value)


def _csv(header, rows):
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(header)
    writer.writerows([[_text(v) for v in row] for row in rows])
    return out.getvalue()


def _points(result):
    return [[p["id"], p["X"], p["Y"], p["Z"], *p["sigma"]] for p in result["points"]]


def _ply(result, units):
    points = _points(result)
    header = ["ply", "format ascii 1.0",
              f"comment photolib adjusted points of {result.get('source', '')}; lengths in {units['length']}; "
              "sx sy sz: a priori standard deviations",
              f"element vertex {len(points)}", "property double x", "property double y", "property double z",
              "property double sx", "property double sy", "property double sz", "end_header"]
    return "\n".join(header + [" ".join(_text(v) for v in row[1:]) for row in points]) + "\n"


def _photos(result):
    rows = []
    for photo in result["photos"]:
        e, s = photo["exterior"], photo.get("sigma") or {}
        rows.append([photo["id"], *(e[k] for k in EXTERIOR), *(s.get(k) for k in EXTERIOR)])
    return rows


def _residuals(result):
    rows = []
    for r in result["photo_coordinates"]:
        rows.append([r["photo"], r["point"], r["vx"], r["vy"], *r["redundancy_number"], *r["w"]])
    return rows


def result_tables(result):
    """{file name: text} of the four tables of a ``photolib-result`` dict of the simultaneous system."""
    if result.get("format") != "photolib-result" or result.get("system") != "simultaneous":
        raise ValueError("expected the photolib-result of a bundle adjustment (photolib adjust --out)")
    return {"points.csv": _csv(["id", "X", "Y", "Z", "sX", "sY", "sZ"], _points(result)),
            "points.ply": _ply(result, result["units"]),
            "photos.csv": _csv(["id", *EXTERIOR, *(f"s{k}" for k in EXTERIOR)], _photos(result)),
            "residuals.csv": _csv(["photo", "point", "vx", "vy", "rx", "ry", "wx", "wy"], _residuals(result))}
