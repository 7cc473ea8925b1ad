"""The Python API: read a project file, adjust it exactly as ``photolib adjust`` does, and read the result.

The shortest script that reproduces the command (README, kept true by tests/test_api.py)::

    import photolib
    adjustment = photolib.adjust(photolib.read_project("examples/surface.json"))
    print(adjustment.report().to_text())
    adjustment.points["xyz"]        # (M, 3) adjusted coordinates in the file's length unit
    adjustment.points["covariance"] # (M, 3, 3) their covariances

:func:`adjust` honours the file's options (datum, iterations, tolerance) through
the same run as the command (photolib.project.adjustment).  The tables are in
the file's units, with the numbers of the ``--out`` result file.
"""
import numpy as np

from .project.adjustment import adjust_project
from .project.files import read_project
from .project.json_rows import plain
from .report.review import project_report, project_result

__all__ = ["read_project", "adjust", "Adjustment"]

EXTERIOR = ("omega", "phi", "kappa", "X", "Y", "Z")


def adjust(project, progress=None):
    """The :class:`Adjustment` of a project read by :func:`read_project`, with the file's options."""
    result, start = adjust_project(project, progress=progress)
    return Adjustment(project, result, start)


class Adjustment:
    """A finished adjustment: ``result`` (photolib.simultaneous.bundle_result.BundleResult), the report,
    the result dict of ``--out`` and its tables as plain arrays."""

    def __init__(self, project, result, start=None):
        self.project, self.result, self.start = project, result, start
        self._dict = None

    def report(self):
        """The report (photolib.report.document.Report: ``to_text()``, ``to_markdown()``)."""
        return project_report(self.project, self.result, self.start)

    def to_dict(self):
        """The ``photolib-result`` dict, the content of ``photolib adjust --out``."""
        if self._dict is None:
            self._dict = plain(project_result(self.project, self.result))
        return self._dict

    @property
    def points(self):
        """{"id": [...], "xyz": (M, 3), "sigma": (M, 3), "covariance": (M, 3, 3)} in the file's length unit."""
        rows = self.to_dict()["points"]
        return {"id": [r["id"] for r in rows], "xyz": _array([[r["X"], r["Y"], r["Z"]] for r in rows], 3),
                "sigma": _array([r["sigma"] for r in rows], 3),
                "covariance": _array([r["covariance"] for r in rows], 9).reshape(-1, 3, 3)}

    @property
    def photos(self):
        """{"id": [...], "exterior": (P, 6) omega, phi, kappa, X, Y, Z, "sigma": (P, 6), "covariance": (P, 6, 6)}
        in the file's units (NaN where the result file has null)."""
        rows = self.to_dict()["photos"]
        return {"id": [r["id"] for r in rows],
                "exterior": _array([[r["exterior"][n] for n in EXTERIOR] for r in rows], 6),
                "sigma": _array([[_number(r["sigma"][n]) for n in EXTERIOR] for r in rows], 6),
                "covariance": _array([[_number(v) for row in (r.get("covariance") or [[None] * 6] * 6) for v in row]
                                      for r in rows], 36).reshape(-1, 6, 6)}

    @property
    def residuals(self):
        """Photo-coordinate residuals: {"photo", "point": [...], "v", "redundancy_number", "w": (n, 2)}."""
        rows = self.to_dict()["photo_coordinates"]
        return {"photo": [r["photo"] for r in rows], "point": [r["point"] for r in rows],
                "v": _array([[r["vx"], r["vy"]] for r in rows], 2),
                "redundancy_number": _array([r["redundancy_number"] for r in rows], 2),
                "w": _array([r["w"] for r in rows], 2)}


def _number(value):
    return np.nan if value is None else value


def _array(rows, width):
    return np.array(rows, dtype=float).reshape(-1, width)
