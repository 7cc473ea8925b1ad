"""The report and the JSON result of a sequential absolute orientation."""
import numpy as np

from ..leastsquares.statistics import variance_test
from ..generated.sequential import absolute_control
from ..model.geometry import PARAMETERS
from .bundle import count_kinds, value_unit, with_unit
from .document import Display, Report, format_value

__all__ = ["orientation_report"]

PARAMETER_UNITS = {"s": "", "omega": "angle", "phi": "angle", "kappa": "angle",
                   "Cx": "length", "Cy": "length", "Cz": "length"}
STATUS_WORDS = {"determined": "determined by the control", "conditional": "solved, given the held ones",
                "held": "HELD at its default: not determined", "free": "NOT determined (initial value kept)"}


def transformed_points(model, result):
    """{id: (X (3,), covariance (3, 3))}: Eq. (1) X = s R x + C of every model point and camera station.

    The covariance propagates the parameter covariance and the model-coordinate
    sigma through the generated Jacobians of Eq. (1) (``absolute_control``),
    neglecting the correlation between the parameters and the point's own
    model coordinates (exact for points that carry no control).
    """
    ids = [p.id for p in model.model_points]
    x = np.array([p.xyz for p in model.model_points]).reshape(-1, 3)
    orientation = np.tile([result.parameters[p] for p in PARAMETERS], (len(x), 1))
    F, J = absolute_control(orientation, x, np.zeros_like(x))
    Jo, Jm = J["orientation"], J["model_point"]
    cov = (np.einsum("nij,jk,nlk->nil", Jo, np.asarray(result.covariance), Jo)
           + model.sigma ** 2 * np.einsum("nij,nlj->nil", Jm, Jm))
    return {pid: (F[n], cov[n]) for n, pid in enumerate(ids)}


def _label_unit(model, label):
    """Unit of an observed-value residual labelled ``name`` or ``name.X``: its kind's (report.bundle.value_unit)."""
    kinds = {item.name: item.kind for item in model.control}
    return value_unit(kinds.get(label, kinds.get(label.rsplit(".", 1)[0], "distance")))


def orientation_report(model, result, largest=10, critical=3.29):
    """The :class:`Report` of an absolute orientation of a :class:`photolib.project.format.ModelProject`."""
    show = Display(model.units)
    u = model.units
    report = Report(f"Absolute orientation of {model.source}")
    if model.title:
        report.paragraph(model.title)
    n_cameras = sum(p.camera_station for p in model.model_points)
    report.paragraph(
        f"{len(model.model_points) - n_cameras} model points and {n_cameras} camera stations, model-coordinate "
        f"standard deviation {format_value(show.length(model.sigma))} {u.length}; relative control: "
        f"{count_kinds(model.control)}. X = s R x + C, Eq. (1), R = R_kappa R_phi R_omega; lengths in "
        f"{u.length}, angles in {u.angle}.")

    report.heading("What the relative control determines")
    det = result.determinability
    rows = []
    for p in PARAMETERS:
        unit = PARAMETER_UNITS[p]
        value = show.convert(unit, result.parameters[p])
        std = result.std[p]
        rows.append([p, format_value(value), "-" if not np.isfinite(std) else format_value(show.convert(unit, std), 3),
                     show.name(unit), STATUS_WORDS.get(result.status[p], result.status[p])])
    report.table(["parameter", "value", "std", "unit", "status"], rows, align=["l", "r", "r", "l", "l"])
    report.paragraph(f"Rank of the conditions with respect to the seven parameters: {det.rank} of 7. "
                     f"Determined: {', '.join(det.determined) or 'none'}. "
                     f"Free: {'; '.join(det.free) or 'none'}.")
    report.paragraph("Singular values: " + " ".join(f"{v:.3e}" for v in det.singular_values) + ".")
    if result.held:
        report.paragraph("Held: " + ", ".join(f"{p} = {format_value(show.convert(PARAMETER_UNITS[p], v))}"
                                              for p, v in result.held.items())
                         + f". Rule: {result.rule}.")
    for note in result.notes:
        report.paragraph(f"Note: {note}")

    report.heading("Redundancy and the variance factor")
    r = int(result.redundancy)
    s0 = float(result.sigma0)
    report.paragraph(f"{result.conditions} conditions, redundancy r = {r}, {result.iterations} iterations; "
                     f"standard deviations {result.std_basis}.")
    if r > 0 and np.isfinite(s0):
        test = variance_test(s0 ** 2 * r, r)
        report.table(["quantity", "value"], [
            ["a posteriori s0", f"{s0:.4f}"], ["v'Pv", f"{test.statistic:.3f}"],
            [f"chi-square interval (alpha = {test.alpha})", f"[{test.lower:.3f}, {test.upper:.3f}]"],
            ["test of s0 = 1", "accepted" if test.passed else "REJECTED"]], align=["l", "r"])
    else:
        report.paragraph("No redundancy: the variance factor cannot be estimated (the unique case).")

    ids = {p.id for p in model.model_points}
    observed = [(k, v) for k, v in result.residuals.items() if k not in ids]
    report.heading("Relative control: residuals of the observed values")
    if observed:
        report.table(["item", "residual"], [[k, with_unit(show, _label_unit(model, k), float(np.ravel(v)[0]), 3)]
                                            for k, v in observed], align=["l", "r"])
    else:
        report.paragraph("No observed values (distances, angles, radii, coordinates): the control is made of "
                         "conditions only.")

    report.heading("Largest model-coordinate residuals")
    sigma = model.sigma
    residual_rows = []
    for pid, v in result.residuals.items():
        if pid in ids:
            v = np.asarray(v, float).reshape(-1)
            for axis, value in zip("xyz", v):
                residual_rows.append((abs(value) / sigma, pid, axis, value))
    residual_rows.sort(key=lambda t: -t[0])
    flagged = [t for t in residual_rows if t[0] > critical]
    report.table(["point", "coordinate", "residual", "v / sigma", ""],
                 [[pid, axis, with_unit(show, "length", value, 3), f"{ratio:.2f}", "BLUNDER?" if ratio > critical else ""]
                  for ratio, pid, axis, value in residual_rows[:largest]], align=["l", "l", "r", "r", "l"])
    report.paragraph(f"|v| / sigma never exceeds Baarda's |w| = |v| / sigma_v (sigma_v <= sigma), so a residual "
                     f"above {critical} is flagged by the w-test too. Flagged: "
                     + (", ".join(f"{pid} {axis}" for _, pid, axis, _ in flagged) if flagged else "none") + ".")

    if result.shape_parameters:
        report.heading("Shapes")
        report.table(["shape", "parameters (object space)"],
                     [[name, ", ".join(f"{k} = {format_value(show.length(v)) if k != 'd' else format_value(v)}"
                                       for k, v in params.items())] for name, params in result.shape_parameters.items()],
                     align=["l", "l"])

    report.heading("Object coordinates of the model points, X = s R x + C")
    rows = []
    for pid, (X, cov) in transformed_points(model, result).items():
        s = np.sqrt(np.clip(np.diag(cov), 0.0, None))
        rows.append([pid] + [format_value(show.length(v)) for v in X] + [format_value(show.length(v), 2) for v in s])
    report.table(["point", f"X ({u.length})", f"Y ({u.length})", f"Z ({u.length})", "sX", "sY", "sZ"], rows)
    if result.held:
        report.paragraph("These coordinates depend on the held parameters: only what the control determines "
                         "is meaningful (for example heights differences when the model is levelled).")
    return report


def orientation_result_dict(model, result):
    """The ``photolib-result`` dict of an absolute orientation."""
    show = Display(model.units)
    det = result.determinability
    r, s0 = int(result.redundancy), float(result.sigma0)
    parameters = {}
    for p in PARAMETERS:
        unit = PARAMETER_UNITS[p]
        std = result.std[p]
        parameters[p] = {"value": show.convert(unit, result.parameters[p]),
                         "sigma": show.convert(unit, std) if np.isfinite(std) else None,
                         "status": result.status[p]}
    ids = {p.id for p in model.model_points}
    cameras = {p.id for p in model.model_points if p.camera_station}
    points = []
    for pid, (X, cov) in transformed_points(model, result).items():
        entry = {"id": pid, "X": show.length(X[0]), "Y": show.length(X[1]), "Z": show.length(X[2]),
                 "sigma": [show.length(v) for v in np.sqrt(np.clip(np.diag(cov), 0.0, None))]}
        if pid in cameras:
            entry["camera_station"] = True
        if pid in result.residuals:
            entry["residual"] = [show.length(v) for v in np.asarray(result.residuals[pid], float).reshape(-1)]
        points.append(entry)
    return {"format": "photolib-result", "version": 1, "source": str(model.source), "system": "sequential",
            "units": {"length": model.units.length, "angle": model.units.angle},
            "iterations": int(result.iterations),
            "parameters": parameters, "held": {p: show.convert(PARAMETER_UNITS[p], v) for p, v in result.held.items()},
            "rule": result.rule if result.held else None, "notes": list(result.notes),
            "determinability": {**det.as_dict(), "singular_values": [float(v) for v in det.singular_values]},
            "statistics": {"conditions": int(result.conditions), "redundancy": r,
                           "sigma0": s0 if np.isfinite(s0) else None, "standard_deviations": result.std_basis},
            "control": [{"label": k, "residual": show.convert(_label_unit(model, k), float(np.ravel(v)[0]))}
                        for k, v in result.residuals.items() if k not in ids],
            "shapes": {name: {k: float(v) for k, v in params.items()} for name, params in result.shape_parameters.items()},
            "points": points}
