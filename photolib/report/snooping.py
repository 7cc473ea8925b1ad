"""Iterative data snooping (Baarda 1968): remove the largest |w| beyond its critical value, re-adjust, repeat.

Each round adjusts the project as its file asks (photolib.project.adjustment),
takes the single observation with the largest |w| over all real observations,
and removes it when |w| exceeds the critical value of the *largest* of the n
w-tests of that round: with the family-wise level alpha (5 %), each test is at
alpha_n = 1 - (1 - alpha)^(1/n) (Sidak), so that a clean network of a thousand
photo coordinates loses nothing to chance (the per-observation critical value
of the report, alpha0 = 0.1 %, is exceeded by about one clean observation in
a thousand).  A photo coordinate is removed as a whole image point (x and y),
an observed control item as a whole item.  Snooping stops when the largest
|w| is below its critical value, or when a removal would leave the
adjustment unable to go on (said by name).
"""
from dataclasses import dataclass, replace
import math

import numpy as np

from ..leastsquares.errors import AdjustmentError
from ..leastsquares.statistics import normal_quantile
from ..project.adjustment import adjust_project
from .bundle import is_photo_coordinates, observation_unit, real_components

__all__ = ["Removal", "Snooping", "SnoopingError", "largest_w_critical", "snoop"]

#: the family-wise level of the test of the largest |w| of a round
FAMILY_ALPHA = 0.05


class SnoopingError(AdjustmentError):
    """A removal left the adjustment unable to go on; the message names the removed observation."""


@dataclass
class Removal:
    """One removed observation: its round, kind, label, component with the largest |w|, w, MDB (SI) and
    the critical value it exceeded."""
    round: int
    kind: str
    label: str
    component: str
    w: float
    mdb: float
    unit: str            # the unit of the MDB: "photo", "length", "angle" or "" (report.bundle.observation_unit)
    critical: float


@dataclass
class Snooping:
    """The final adjustment after snooping, with what was removed and the last round's critical value."""
    project: object      # the project without the removed observations
    result: object       # its BundleResult
    start: object        # its start report, or None
    removals: list
    critical: float
    tested: int          # the number of w-tests of the last round


def largest_w_critical(n, alpha=FAMILY_ALPHA):
    """Critical |w| for the largest of ``n`` w-tests at the family-wise level ``alpha`` (Sidak)."""
    if n < 1:
        return math.inf
    alpha_each = -math.expm1(math.log1p(-alpha) / n)
    return normal_quantile(1.0 - alpha_each / 2.0)


def _largest(project, result):
    """(w-tests counted, (observation statistics, instance, component) of the largest |w|, or None)."""
    tested, best, best_w = 0, None, -1.0
    for o in result.statistics.observations:
        mask = real_components(project, o) & np.isfinite(o.w)
        tested += int(mask.sum())
        if mask.any():
            w = np.where(mask, np.abs(o.w), -1.0)
            i, c = np.unravel_index(np.argmax(w), w.shape)
            if w[i, c] > best_w:
                best, best_w = (o, int(i), int(c)), float(w[i, c])
    return tested, best


def _without(project, o, i):
    """The project without the observation of instance ``i`` of ``o`` (a whole image point or control item)."""
    label = o.labels[i]
    if is_photo_coordinates(o):
        point, photo = label.split(" on ", 1)
        kept = [p for p in project.photo_coordinates if not (p.point == point and p.photo == photo)]
        return replace(project, photo_coordinates=kept)
    keep = [k for k, item in enumerate(project.control) if item.name != label]
    origin = [project.control_origin[k] for k in keep] if len(project.control_origin) == len(project.control) \
        else project.control_origin
    return replace(project, control=[project.control[k] for k in keep], control_origin=origin)


def snoop(project, alpha=FAMILY_ALPHA, max_removals=50, progress=None, stage=None):
    """:class:`Snooping` of ``project``: remove the largest |w| beyond its critical value until none is left."""
    removals = []
    current = project
    while True:
        try:
            result, start = adjust_project(current, progress=progress, stage=stage)
        except AdjustmentError as exc:
            if not removals:
                raise
            last = removals[-1]
            raise SnoopingError(f"data snooping: after removing {last.label} ({last.component}, w = {last.w:.1f}) "
                                f"the adjustment cannot go on: {exc}") from exc
        tested, found = _largest(current, result)
        critical = largest_w_critical(tested, alpha)
        if found is None or abs(found[0].w[found[1], found[2]]) <= critical or len(removals) >= max_removals:
            return Snooping(current, result, start, removals, critical, tested)
        o, i, c = found
        removals.append(Removal(len(removals) + 1, o.kind, o.labels[i], o.components[c], float(o.w[i, c]),
                                float(o.mdb[i, c]), observation_unit(o, o.components[c]), critical))
        current = _without(current, o, i)


def snooping_section(report, snooping, show):
    """Add the removals of ``snooping`` to ``report`` (photolib.report.document.Report), in the file's units."""
    report.heading("Data snooping: observations removed")
    report.paragraph(f"Iterative data snooping removed {len(snooping.removals)} observation(s): in each round the "
                     "largest |w| over all observations, when beyond the critical value of the largest of that "
                     f"round's w-tests (family-wise level {FAMILY_ALPHA:g}); the last round tested "
                     f"{snooping.tested} w-values against {snooping.critical:.2f}, and the results above are those "
                     "of the adjustment without the removed observations.")
    if snooping.removals:
        report.table(["round", "observation", "kind", "component", "w", "critical", "MDB"],
                     [[r.round, r.label, r.kind, r.component, f"{r.w:.2f}", f"{r.critical:.2f}",
                       _mdb_words(r, show)] for r in snooping.removals])


def snooping_dict(snooping, show):
    """The ``snooping`` part of the result file."""
    return {"family_alpha": FAMILY_ALPHA, "critical_w": snooping.critical, "tested": snooping.tested,
            "removed": [{"round": r.round, "observation": r.label, "kind": r.kind, "component": r.component,
                         "w": r.w, "critical_w": r.critical, "mdb": _mdb_value(r, show)} for r in snooping.removals]}


def _mdb_value(removal, show):
    if not math.isfinite(removal.mdb):
        return None
    return show.convert(removal.unit, removal.mdb)


def _mdb_words(removal, show):
    value = _mdb_value(removal, show)
    return "-" if value is None else f"{value:.4g} {show.name(removal.unit)}".rstrip()
