"""The self-calibration section of a bundle report and of its JSON result.

Each calibration parameter of a camera (photolib.simultaneous.calibration) in the file's photo
units -- f, x0, y0 in photo_length, k_n in photo_length^-2n, p1, p2 in photo_length^-1 -- with
its a priori standard deviation and determinability; the correlation matrix of the estimated
parameters, their large correlations with the exterior orientations, and the warnings
(|rho| > 0.95, not determinable).
"""
import numpy as np

from ..simultaneous.calibration import PARAMETERS, RHO_LARGE
from .document import format_value

__all__ = ["calibration_dict", "calibration_section", "photo_unit_factors"]

POWERS = (1, 1, 1, -2, -4, -6, -1, -1)        # each Brown parameter is a photo length to this power


def photo_unit_factors(units):
    """Factors from metres of the photo to the file's photo_length, per Brown parameter."""
    s = units.photo_to_m
    return {name: s ** -power for name, power in zip(PARAMETERS, POWERS)}


def calibration_dict(project, result):
    """The ``calibration`` section of the photolib-result (None without calibrated cameras)."""
    report = result.calibration
    if report is None:
        return None
    factor = photo_unit_factors(project.units)
    cameras = {}
    for cid, entry in report["cameras"].items():
        cameras[str(cid)] = {name: {k: (v * factor[name] if k in ("value", "sigma") else v) for k, v in e.items()}
                             for name, e in entry.items()}
    return {"units": {name: _unit(project.units.photo_length, power) for name, power in zip(PARAMETERS, POWERS)},
            "cameras": cameras, "parameters": [[str(c), n] for c, n in report["parameters"]],
            "correlation": report["correlation"], "exterior_correlations": report["exterior_correlations"],
            "warnings": report["warnings"], "standard_deviations": "a priori"}


def _unit(name, power):
    return name if power == 1 else f"{name}^{power}"


def calibration_section(report, project, result):
    """The report's "Camera calibration" section (nothing without calibrated cameras)."""
    out = calibration_dict(project, result)
    if out is None:
        return
    report.heading("Camera calibration")
    rows = []
    for cid, entry in out["cameras"].items():
        for name in PARAMETERS:
            e = entry[name]
            sigma = format_value(e["sigma"], 2) if "sigma" in e else "-"
            determinability = f"{e['determinability']:.1e}" if "determinability" in e else "-"
            rows.append([cid, name, format_value(e["value"]), sigma, e["state"], determinability, out["units"][name]])
    report.table(["camera", "parameter", "value", "sigma", "state", "determinability", "unit"], rows,
                 align=["l", "l", "r", "r", "l", "r", "l"])
    names = [f"{n} ({c})" for c, n in out["parameters"]]
    if names:
        report.paragraph("Correlations of the calibration parameters:")
        rho = np.array(out["correlation"])
        report.table([""] + names, [[names[a]] + [f"{v:+.3f}" for v in rho[a]] for a in range(len(names))],
                     align=["l"] + ["r"] * len(names))
    large = out["exterior_correlations"]
    if large:
        report.paragraph(f"{len(large)} correlations with the exterior orientations reach |rho| >= {RHO_LARGE}; the largest: "
                         + "; ".join(f"{e['parameter']} ({e['camera']}) with {e['exterior']} of {e['photo']}: "
                                     f"{e['rho']:+.3f}" for e in sorted(large, key=lambda e: -abs(e["rho"]))[:5]))
    if out["warnings"]:
        report.paragraph("Warnings:")
        report.bullets(out["warnings"])
