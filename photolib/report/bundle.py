"""The report and the JSON result of a bundle adjustment: datum, start, iterations, variance test,
control, blunders, photos, shapes and points."""
import math

import numpy as np

from ..model.kinds import KIND_TABLE
from ..simultaneous.bundle_terms import PHOTO_COORDINATES
from ..simultaneous.calibration import CAMERA_KIND
from ..simultaneous.datum import MinimalConstraints
from ..simultaneous.shapes import radius as shape_radius
from ..project.json_rows import JsonTable, plain
from .calibration import calibration_dict, calibration_section
from .document import Display, Report, format_value, format_values, numeric_alignment

__all__ = ["bundle_report", "bundle_result_dict", "bundle_result_sections"]


def value_unit(kind):
    """The unit ("length" or "angle") of a control kind's observed value: the kinds table's ``unit``
    (photolib.model.kinds; coordinates are lengths)."""
    unit = KIND_TABLE[kind].unit if kind in KIND_TABLE else None
    return "angle" if unit == "angle" else "length"


def is_photo_coordinates(observation):
    """True for the photo coordinates (collinearity, or brown_collinearity through a calibrated camera)."""
    return observation.kind == PHOTO_COORDINATES


def observation_unit(observation, component):
    """The unit ("photo", "length", "angle") of an observed component of an observation group
    (photolib.leastsquares.statistics): photo coordinates; an observed exterior orientation's angles, then
    lengths; every other the value unit of its control kind (:func:`value_unit`)."""
    if is_photo_coordinates(observation):
        return "photo"
    if observation.condition == "observed_exterior":
        index = int(component.rsplit("[", 1)[1].rstrip("]")) if "[" in component else 3
        return "angle" if index < 3 else "length"
    return value_unit(observation.kind)


EXTERIOR_NAMES = ("omega", "phi", "kappa", "X", "Y", "Z")


def count_kinds(items):
    counts = {}
    for item in items:
        counts[item.kind] = counts.get(item.kind, 0) + 1
    return ", ".join(f"{n} {k.replace('_', ' ')}" for k, n in counts.items()) or "none"


def bundle_report(project, result, largest=10, start=None):
    """The :class:`Report` of a bundle adjustment of a :class:`photolib.project.format.Project`.

    ``start`` the report of :meth:`photolib.simultaneous.bundle.Bundle.initial_values`
    when the approximations were found the paper's way.
    """
    show = Display(project.units)
    u = project.units
    title = f"Bundle adjustment of {project.source}"
    report = Report(title)
    if project.title:
        report.paragraph(project.title)
    report.paragraph(
        f"{len(project.photos)} photos, {len(project.points)} object points, "
        f"{len(project.photo_coordinates)} photo coordinates; relative control: {count_kinds(project.control)}. "
        f"Units: lengths in {u.length}, photo coordinates in {u.photo_length}, angles in {u.angle}.")
    _datum_section(report, result, project.options.get("datum"))
    if start is not None:
        _start_section(report, start)
    _iterations_section(report, result)
    _variance_section(report, result)
    _control_section(report, project, result, show)
    _blunder_section(report, project, result, show, largest)
    _photos_section(report, result, show)
    calibration_section(report, project, result)
    _shapes_section(report, result, show)
    _points_section(report, result, show)
    return report


def _holds_words(datum):
    """The holds of a minimal-constraints DatumChoice in words."""
    words = []
    for what, ids, parts in datum.holds:
        if what == "distance":
            words.append(f"the distance {ids[0]}-{ids[1]}")
        else:
            words.append(f"{what} {ids[0]} {', '.join(parts)}")
    return "; ".join(words)


def _datum_section(report, result, datum=None):
    report.heading("Datum: what the relative control determines")
    analysis = result.datum
    if analysis is None:
        report.paragraph("No datum analysis was made.")
        return
    report.paragraph(
        "Collinearity is unchanged by a similarity transformation of the whole of object space (scale, three "
        "rotations, three translations). The table says which of the seven the observations and the relative "
        f"control fix; the datum defect they leave is {analysis.defect} of 7.")
    rows = [[name, status] for name, status in analysis.status.items()]
    report.table(["transformation", "by the observations and the control"], rows, align=["l", "l"])
    if analysis.free:
        report.paragraph("Free (combinations, in the object frame): " + "; ".join(analysis.free) + ".")
    report.paragraph("Singular values of the scaled Jacobian times the similarity transformations: "
                     + " ".join(f"{s:.2e}" for s in analysis.singular_values)
                     + f" (a transformation is free below {analysis.tolerance:.1e}).")
    method = result.datum_method
    if analysis.defect:
        how = {"inner constraints": "inner constraints (free-network adjustment): the estimates and their "
                                    "covariances do not depend on an arbitrary choice of fixed values",
               "minimal constraints": "the minimal constraints of the project file, holding at their "
                                      "approximations: " + (_holds_words(datum) if datum is not None else "?")
               }.get(method, method)
        rows = f"; datum rows: {datum_fixing_rows(result)}" if datum_fixing_rows(result) else ""
        report.paragraph(f"The {analysis.defect} free transformation{'s are' if analysis.defect != 1 else ' is'} "
                         f"fixed by {how}{rows}.")
    else:
        report.paragraph("The control fixes the whole datum: no datum constraints are needed.")
    if getattr(result, "surplus_constraints", 0) > 0:
        report.paragraph(f"The holds give {result.surplus_constraints} more constraint rows than the defect: "
                         "they act as absolute control.")


def stalled(result):
    """True when the iterations stopped on stalled corrections (photolib.leastsquares.iterate.iterate)."""
    return bool(getattr(getattr(result, "iteration", None), "stalled", False))


def datum_fixing_rows(result):
    """Constraint rows that fix the datum: inner-constraint rows plus the rows of the options' holds."""
    terms = getattr(getattr(result, "iteration", None), "linearization", None)
    holds = sum(lt.F.size for lt in terms.terms if lt.term.kind == MinimalConstraints.KIND) if terms else 0
    return int(result.datum_rows + holds)


def _start_section(report, start):
    report.heading("Approximations, the paper's way")
    lines = []
    if start.get("pair"):
        lines.append(f"relative orientation of the pair {start['pair'][0]}-{start['pair'][1]} from photo "
                     "coordinates alone (the left photo held fixed, the base of unit length)")
    if start.get("resected"):
        lines.append(f"resection of the further photos {', '.join(start['resected'])} in that model frame")
    lines.append(f"intersection of the points ({start.get('intersected', 0)}), the whole block in one model frame")
    orientation = start.get("absolute_orientation")
    if orientation is not None:
        determined = [p for p, v in orientation.status.items() if v == "determined"]
        held = [p for p, v in orientation.status.items() if v == "held"]
        lines.append(f"one sequential absolute orientation of the whole block with all the control it holds "
                     f"({len(start.get('absolute_orientation_items', []))} items; control points bring the "
                     f"block onto their coordinates): determined {', '.join(determined) or 'nothing'}"
                     + (f"; held at defaults {', '.join(held)}" if held else ""))
    if start.get("scale_from_distances"):
        lines.append(f"the scale corrected from the known distances by the factor {start['scale_from_distances']:.6f}")
    report.bullets(lines)


def _iterations_section(report, result):
    report.heading("Iterations")
    rows = [[h["iteration"], f"{h['max_correction']:.3e}", f"{h['sigma0']:.6f}"] for h in result.history]
    report.table(["iteration", "largest correction", "s0"], rows)
    verdict = "converged" if result.converged else "did NOT converge"
    report.paragraph(f"The adjustment {verdict} in {result.iterations} iterations (corrections: angles in "
                     "radians, lengths relative to the size of the network).")
    if stalled(result):
        report.paragraph("The corrections stopped decreasing at round-off level before they fell below the "
                         "tolerance of the options: the adjustment converged to the attainable precision of "
                         f"double-precision arithmetic (last correction {result.history[-1]['max_correction']:.1e}).")


def _variance_section(report, result):
    report.heading("Redundancy and the variance factor")
    st = result.statistics
    report.paragraph(
        f"Redundancy r = n - u + c = {result.n_observations} - {result.n_unknowns} + {result.n_constraints} "
        f"= {result.redundancy} (n observed condition rows, u unknowns, c constraint rows of which "
        f"{datum_fixing_rows(result)} fix the datum). The redundancy numbers of all observations sum to "
        f"{st.redundancy_number_sum:.3f}.")
    test = st.variance
    verdict = "accepted" if test.passed else "REJECTED"
    report.table(["quantity", "value"], [
        ["a posteriori s0", f"{test.sigma0:.4f}"],
        ["variance factor s0^2", f"{test.sigma0 ** 2:.4f}"],
        ["v'Pv", f"{test.statistic:.2f}"],
        [f"chi-square interval (alpha = {test.alpha})", f"[{test.lower:.2f}, {test.upper:.2f}]"],
        ["test of s0 = 1", verdict],
    ], align=["l", "r"])
    if not test.passed:
        report.paragraph("The variance factor differs significantly from 1: the standard deviations given in the "
                         "file do not match the residuals (look at the largest residuals and the flagged "
                         "observations below).")
    report.paragraph("Standard deviations below are a priori (the sigmas of the file taken as absolute); "
                     f"multiply by s0 = {test.sigma0:.4f} for the a posteriori values.")


def _component_index(component):
    return int(component.rsplit("[", 1)[1].rstrip("]")) if "[" in component else None


def real_components(project, o):
    """Mask (N, k) of the observed components that are real measurements.

    A partial control point enters as a block of all its coordinates (three
    for a point, six for a camera station's exterior orientation); only the
    known coordinates are observations, the others are left out here.
    """
    mask = np.ones(o.residuals.shape, dtype=bool)
    if o.condition not in ("point_coordinates", "observed_exterior"):
        return mask
    items = {item.name: item for item in project.control}
    shift = 3 if o.condition == "observed_exterior" else 0
    for i, label in enumerate(o.labels):
        item = items.get(label)
        if item is None or item.kind != "control_point":
            continue
        for c, component in enumerate(o.components):
            k = _component_index(component)
            coordinate = None if k is None else k - shift
            mask[i, c] = coordinate is not None and 0 <= coordinate < 3 and item.value[coordinate] is not None
    return mask


def observed_control(project, result):
    """(observation group, instance i, component c, its label, its component name) of every observed
    control component that is a real measurement (:func:`real_components`), photo coordinates left out."""
    for o in result.statistics.observations:
        if is_photo_coordinates(o) or o.kind == CAMERA_KIND:    # camera parameters: the calibration section
            continue
        real = real_components(project, o)
        for i, label in enumerate(o.labels):
            for c, component in enumerate(o.components):
                if real[i, c]:
                    yield o, i, c, label, component


def _control_section(report, project, result, show):
    report.heading("Relative control after the adjustment")
    observed = {}
    for o, i, c, label, component in observed_control(project, result):
        observed.setdefault(label, []).append((o, i, c, component))
    rows = []
    for item in project.control:
        points = _point_list(item.points)
        if item.name in observed:
            for o, i, c, component in observed[item.name]:
                unit = observation_unit(o, component)
                rows.append([item.name, item.kind, points, with_unit(show, unit, o.observed[i, c]),
                             with_unit(show, unit, o.residuals[i, c], 3), f"{o.redundancy_numbers[i, c]:.3f}",
                             f"{o.w[i, c]:+.2f}"])
        if item.name in result.misclosures:
            rows.append([item.name, item.kind, points, "constraint",
                         f"misclosure {_misclosure(show, result.misclosures[item.name])}", "-", "-"])
    if rows:
        report.table(["item", "type", "points", "observed", "residual", "redundancy number", "w"], rows,
                     align=["l", "l", "l", "r", "r", "r", "r"])
        report.paragraph("Constraints (planes, lines, spheres, circles, exact values) hold exactly; the misclosure "
                         "is the largest distance of a point from its condition after the adjustment.")
    else:
        report.paragraph("The project has no relative control.")


ROUND_OFF = 1e-12          # metres: misclosures below this are round-off


def _misclosure(show, metres):
    """A constraint misclosure in the file's unit; round-off shown as such."""
    if metres < ROUND_OFF:
        return f"< {show.length(ROUND_OFF):.0e} {show.units.length} (round-off)"
    return f"{show.length(metres):.2e} {show.units.length}"


def with_unit(show, unit, value, digits=6):
    return f"{format_value(show.convert(unit, value), digits)} {show.name(unit)}".strip()


def _point_list(ids, shown=4):
    ids = list(ids)
    return ", ".join(ids) if len(ids) <= shown else ", ".join(ids[:shown - 1]) + f", ... ({len(ids)} points)"


def _blunder_section(report, project, result, show, largest):
    st = result.statistics
    rows = []
    for o in st.observations:
        w = np.where(real_components(project, o), np.abs(o.w), -1.0)
        for i, c in zip(*np.unravel_index(np.argsort(-w, axis=None)[:largest], o.w.shape)):
            if w[i, c] >= 0:
                rows.append((w[i, c], o, i, c))
    rows.sort(key=lambda r: -r[0])
    report.heading("Largest residuals and data snooping")
    report.paragraph(f"Baarda's w-test: w = v / sigma_v, critical value {st.critical_w:.2f} (alpha0 = {st.alpha0}); "
                     f"MDB = minimal detectable bias at power {st.beta0}.")
    table = []
    for _, o, i, c in rows[:largest]:
        unit = observation_unit(o, o.components[c])
        flag = "BLUNDER?" if abs(o.w[i, c]) > st.critical_w else ""
        table.append([o.kind, o.labels[i], o.components[c], with_unit(show, unit, o.residuals[i, c], 3),
                      with_unit(show, unit, o.sigma[i, c], 3), f"{o.redundancy_numbers[i, c]:.3f}",
                      f"{o.w[i, c]:+.2f}", with_unit(show, unit, o.mdb[i, c], 3), flag])
    report.table(["observation", "label", "component", "residual", "sigma", "redundancy number", "w", "MDB", ""],
                 table, align=["l", "l", "l", "r", "r", "r", "r", "r", "l"])
    flagged = st.flagged()
    if flagged:
        report.paragraph(f"Flagged by data snooping ({len(flagged)}): " + "; ".join(
            f"{kind} {label} {component} (w = {w:+.2f})" for kind, label, component, w in flagged[:20])
            + (" ..." if len(flagged) > 20 else "") + ". Check these measurements; remove or re-measure the "
            "largest one first and adjust again.")
    else:
        report.paragraph("No observation is flagged by data snooping.")


def _photos_section(report, result, show):
    report.heading("Exterior orientation of the photos")
    covariances = result.photo_covariances()
    rows = []
    for k, (pid, e) in enumerate(result.photos.items()):
        s = list(np.sqrt(np.clip(np.diagonal(covariances[k]), 0.0, None)))
        if pid in result.gimbal_lock():               # omega, kappa not separately defined: no sigma
            s[0] = s[2] = None
        rows.append([pid] + [f"{format_value(show.angle(e[i]))} ± "
                             f"{format_value(None if s[i] is None else show.angle(s[i]), 2)}" for i in range(3)]
                    + [f"{format_value(show.length(e[i]))} ± {format_value(show.length(s[i]), 2)}"
                       for i in range(3, 6)])
    u = show.units
    report.table(["photo", f"omega ({u.angle})", f"phi ({u.angle})", f"kappa ({u.angle})",
                  f"X ({u.length})", f"Y ({u.length})", f"Z ({u.length})"], rows,
                 align=["l"] + ["r"] * 6)
    locked = result.gimbal_lock_words()
    if locked:
        report.paragraph("Near gimbal lock (phi = +-90 degrees: the camera looks along +-X) omega and kappa are "
                         "not separately defined and their standard deviations are not meaningful; the "
                         "adjustment carries the rotation matrix R = R_kappa R_phi R_omega itself, given here:")
        report.bullets(locked)


def _shapes_section(report, result, show):
    if not result.shapes:
        return
    report.heading("Shapes")
    rows = []
    for name, params in result.shapes.items():
        s = np.sqrt(np.clip(np.diag(result.covariance(name)), 0.0, None))
        kind = result.shape_kinds[name]
        shape = KIND_TABLE[kind].shape                # its parameters, position and radius rule
        radius = format_value(show.length(shape_radius(kind, params)))
        if shape.radius_of in shape.names:           # the radius is a parameter: its sigma
            radius += f" ± {format_value(show.length(s[shape.names.index(shape.radius_of)]), 2)}"
        rows.append([name, kind, "(" + ", ".join(format_value(show.length(v)) for v in params[:3]) + ")", radius,
                     f"{shape.position} ± " + ", ".join(format_value(show.length(v), 2) for v in s[:3])])
    report.table(["shape", "type", f"centre ({show.units.length})", f"radius ({show.units.length})",
                  "standard deviations"], rows, align=["l", "l", "l", "r", "l"])


def _shape_parameters(params, units, show, to_m):
    """Shape parameters in the file's units: lengths, squared lengths (the d of Eq. (50)), pure numbers."""
    return [show.length(v) if unit == "length" else float(v) / to_m ** 2 if unit == "length^2" else float(v)
            for v, unit in zip(params, units)]


def _points_section(report, result, show):
    report.heading("Object points")
    to_m = show.units.to_m
    sigma = np.sqrt(np.clip(np.diagonal(result.point_covariances(), axis1=1, axis2=2), 0.0, None)) / to_m
    X = np.asarray(result.parameters.points, dtype=float).reshape(-1, 3) / to_m
    ids = [str(pid) for pid in result.points]
    columns = [format_values(X[:, k]) for k in range(3)] + [format_values(sigma[:, k], 2) for k in range(3)]
    u = show.units.length
    report.table(["point", f"X ({u})", f"Y ({u})", f"Z ({u})", "sX", "sY", "sZ"],
                 [list(row) for row in zip(ids, *columns)], align=[numeric_alignment(ids)] + ["r"] * 6)


def _finite_or_none(value):
    value = float(value)
    return value if math.isfinite(value) else None


def bundle_result_dict(project, result):
    """The ``photolib-result`` dict of a bundle adjustment (see docs/project-format.md)."""
    return plain(bundle_result_sections(project, result))


def bundle_result_sections(project, result):
    """The ``photolib-result`` dict with its points and photo coordinates as columns (JsonTable).

    What ``--out`` writes (photolib.project.files.format_json encodes the
    columns in one pass); :func:`bundle_result_dict` is the same as plain dicts.
    """
    show = Display(project.units)
    st = result.statistics
    test = st.variance
    out = {"format": "photolib-result", "version": 1, "source": str(project.source), "system": "simultaneous",
           "units": project.units.as_dict(), "converged": bool(result.converged),
           "stalled": stalled(result), "iterations": result.iterations,
           "history": [{"iteration": h["iteration"], "max_correction": h["max_correction"],
                        "sigma0": _finite_or_none(h["sigma0"])} for h in result.history],
           "statistics": {"observations": result.n_observations, "unknowns": result.n_unknowns,
                          "constraints": result.n_constraints, "datum_rows": datum_fixing_rows(result),
                          "redundancy": result.redundancy, "sigma0": _finite_or_none(test.sigma0),
                          "variance_factor": _finite_or_none(test.sigma0 ** 2), "vtpv": test.statistic,
                          "chi_square_interval": [_finite_or_none(test.lower), _finite_or_none(test.upper)],
                          "alpha": test.alpha, "variance_test_passed": bool(test.passed),
                          "redundancy_number_sum": st.redundancy_number_sum,
                          "critical_w": st.critical_w, "alpha0": st.alpha0, "beta0": st.beta0,
                          "standard_deviations": "a priori"}}
    if result.datum is not None:
        out["datum"] = {"method": result.datum_method, "defect": result.datum.defect,
                        "status": dict(result.datum.status), "free": list(result.datum.free),
                        "singular_values": [float(s) for s in result.datum.singular_values]}
    photo_cov = result.photo_covariances()
    in_file_units = np.array([show.angle(1.0)] * 3 + [show.length(1.0)] * 3)   # omega phi kappa X Y Z
    photo_cov_file = symmetric(photo_cov * in_file_units[:, None] * in_file_units[None, :])
    locked = set(result.gimbal_lock())
    out["photos"] = []
    for k, (pid, e) in enumerate(result.photos.items()):
        s = np.sqrt(np.clip(np.diagonal(photo_cov[k]), 0.0, None))
        convert = [show.angle] * 3 + [show.length] * 3
        photo = {"id": pid, "exterior": {n: f(v) for n, f, v in zip(EXTERIOR_NAMES, convert, e)},
                 "sigma": {n: _finite_or_none(f(v)) for n, f, v in zip(EXTERIOR_NAMES, convert, s)},
                 "covariance": [[_finite_or_none(v) for v in row] for row in photo_cov_file[k]]}
        if pid in locked:
            photo["gimbal_lock"] = True
            photo["rotation_matrix"] = [[float(v) for v in row] for row in result.rotations[pid]]
        out["photos"].append(photo)
    calibration = calibration_dict(project, result)
    if calibration is not None:
        out["calibration"] = calibration
    out["points"] = _point_rows(result, project.units.to_m)
    out["shapes"] = [{"name": name, "type": result.shape_kinds[name],
                      "parameters": _shape_parameters(params, KIND_TABLE[result.shape_kinds[name]].shape.units,
                                                      show, project.units.to_m)}
                     for name, params in result.shapes.items()]
    out["photo_coordinates"], out["control"] = _observation_rows(project, result, show)
    out["flagged"] = [{"observation": kind, "label": label, "component": component, "w": w}
                      for kind, label, component, w in st.flagged()]
    return out


def _point_rows(result, to_m):
    """The adjusted points, their a priori standard deviations and 3 x 3 covariances, in the file's length unit."""
    covariance = result.point_covariances()
    sigma = np.sqrt(np.clip(np.diagonal(covariance, axis1=1, axis2=2), 0.0, None))
    X = np.asarray(result.parameters.points, dtype=float).reshape(-1, 3) / to_m
    return JsonTable([("id", list(result.points), "value"), ("X", X[:, 0], "number"), ("Y", X[:, 1], "number"),
                      ("Z", X[:, 2], "number"), ("sigma", sigma / to_m, "number"),
                      ("covariance", symmetric(covariance) / to_m**2, "number")])


def symmetric(covariances):
    """(C + C^T) / 2 of a stack of covariance matrices: the cofactor blocks are symmetric but for round-off."""
    return (covariances + np.swapaxes(covariances, -1, -2)) / 2


def _photo_coordinate_rows(project, observations, to_photo):
    """Residuals (in the file's photo unit), redundancy numbers, w and MDB of every photo coordinate.

    ``observations`` the collinearity ObservationStatistics; their labels are "POINT on PHOTO";
    ``index`` the position of the measurement in the file's photo_coordinates.
    """
    index = {(o.point, o.photo): o.index for o in project.photo_coordinates}
    photos, points = [], []
    for o in observations:
        for label in o.labels:
            point, photo = label.split(" on ", 1)
            points.append(point)
            photos.append(photo)
    components = observations[0].components if observations else ("x", "y")

    def stacked(name):
        arrays = [getattr(o, name) for o in observations]
        return np.concatenate(arrays) if arrays else np.zeros((0, len(components)))

    v, mdb = stacked("residuals") / to_photo, stacked("mdb") / to_photo
    fields = [("photo", photos, "value"), ("point", points, "value")]
    fields += [(f"v{component}", v[:, c], "number") for c, component in enumerate(components)]
    fields += [("redundancy_number", stacked("redundancy_numbers"), "number"), ("w", stacked("w"), "number"),
               ("mdb", mdb, "number_or_null"),
               ("index", [index.get(key) for key in zip(points, photos)], "optional")]
    return JsonTable(fields)


def _observation_rows(project, result, show):
    """Residuals, redundancy numbers, w and MDB of photo coordinates and of the observed control."""
    control_rows = []
    collinearity = [o for o in result.statistics.observations if is_photo_coordinates(o)]
    photo_rows = _photo_coordinate_rows(project, collinearity, project.units.photo_to_m)
    for o, i, c, label, component in observed_control(project, result):
        unit = observation_unit(o, component)
        control_rows.append({"name": label, "type": o.kind, "component": component,
                             "observed": show.convert(unit, o.observed[i, c]),
                             "residual": show.convert(unit, o.residuals[i, c]),
                             "sigma": show.convert(unit, o.sigma[i, c]),
                             "redundancy_number": float(o.redundancy_numbers[i, c]),
                             "w": float(o.w[i, c]),
                             "mdb": show.convert(unit, o.mdb[i, c]) if np.isfinite(o.mdb[i, c]) else None})
    for name, misclosure in result.misclosures.items():
        control_rows.append({"name": name, "type": "constraint", "misclosure": show.length(misclosure)})
    return photo_rows, control_rows
