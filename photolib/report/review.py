"""The whole report and result file of a project's adjustment: the bundle's, plus what was left out.

:func:`project_report` and :func:`project_result` are what ``photolib adjust``
writes and what :class:`photolib.api.Adjustment` returns: the bundle report
(photolib.report.bundle), the entries excluded by ``"use": false``, the check
distances (adjusted minus known, with the standard deviation of the
difference), and the removals of data snooping (photolib.report.snooping).
"""
import math

from .bundle import bundle_report, bundle_result_sections
from .document import Display, format_value
from .snooping import snooping_dict, snooping_section

__all__ = ["project_report", "project_result", "check_distances"]


def check_distances(project, result):
    """[dict] of each check distance: name, points, known, adjusted, difference, sigma, ratio (SI units)."""
    rows = []
    for item, where in zip(project.checks, project.check_origin):
        adjusted, sigma_adjusted = result.distance(*item.points)
        sigma_known = item.sigma or 0.0
        sigma = math.hypot(sigma_adjusted, sigma_known)
        difference = adjusted - item.value
        rows.append({"name": item.name or where, "where": where, "points": list(item.points), "known": item.value,
                     "adjusted": adjusted, "difference": difference, "sigma": sigma,
                     "ratio": difference / sigma if sigma > 0 else math.inf})
    return rows


def project_report(project, result, start=None, snooping=None):
    """The report of ``photolib adjust``: the bundle report, the check distances, exclusions, snooping."""
    report = bundle_report(project, result, start=start)
    show = Display(project.units)
    if project.checks:
        report.heading("Check distances (not adjusted)")
        report.paragraph("Distances marked \"check\": true are kept out of the adjustment; the difference of the "
                         "adjusted from the known length is a test of the scale and the shape. sigma combines "
                         "the adjusted distance's standard deviation with the known one's.")
        unit = project.units.length
        report.table(["check", "points", f"known ({unit})", f"adjusted ({unit})", f"adjusted - known ({unit})",
                      f"sigma ({unit})", "difference / sigma"],
                     [[c["name"], " - ".join(c["points"]), format_value(show.length(c["known"])),
                       format_value(show.length(c["adjusted"])), format_value(show.length(c["difference"]), 3),
                       format_value(show.length(c["sigma"]), 3), f"{c['ratio']:.2f}"]
                      for c in check_distances(project, result)])
    if project.excluded:
        report.heading("Excluded (\"use\": false)")
        report.bullets([f"{e.what}: {e.where}" for e in project.excluded])
    if snooping is not None:
        snooping_section(report, snooping, show)
    return report


def project_result(project, result, snooping=None):
    """The ``photolib-result`` dict of ``photolib adjust --out``: the bundle's, plus checks, exclusions, snooping."""
    out = bundle_result_sections(project, result)
    show = Display(project.units)
    if project.checks:
        out["checks"] = [{**c, **{k: show.length(c[k]) for k in ("known", "adjusted", "difference", "sigma")}}
                         for c in check_distances(project, result)]
    if project.excluded:
        out["excluded"] = [{"where": e.where, "what": e.what} for e in project.excluded]
    if snooping is not None:
        out["snooping"] = snooping_dict(snooping, show)
    return out
