"""The sequential cases of lines, angles and shapes: vertical lines Eq. (20)-(21), horizontal lines
Eq. (22), the horizontal angle and azimuth Eq. (23)-(25), inclined lines, known angles, and the
spheres and circles of Eq. (50)-(54)."""
import math

import numpy as np

from ..leastsquares.dense import Chain, Observations, Term
from ..model.control import ControlError, ControlItem
from ..model.rotation import rotation_about_line, rotation_omega, rotation_opk, rotation_phi
from .closed_forms import (_check_angle, circle_fit, fit_each, level_from_vertical, line_fit, model_coordinates,
                           plane_fit, _points, require, sphere_fit, _wrap)
from .result import (_adjust, levelled, model_test, _names, _nothing, pairwise_vertical, pattern_blocks,
                     repeat_terms)

__all__ = ["vertical_lines", "one_horizontal_line", "horizontal_lines", "inclined_line", "known_angle",
    "horizontal_angle_azimuth", "shapes"]


def vertical_lines(model, items, up=None, sigma=None):
    """One or more vertical lines: omega and phi, Eq. (20)-(21).

    x'_i - x'_1 = 0, y'_i - y'_1 = 0 with x', y' of Eq. (17).  One line of two
    points is the unique case (closed form: the line is the vertical).
    """
    items = [items] if isinstance(items, ControlItem) else list(items)
    if not items:
        raise ControlError("vertical_lines: needs at least one vertical line")
    lookup, sigma, cams = model_coordinates(model, sigma)
    directions, noise = fit_each(items, ("vertical_line",), 2, line_fit, lookup, sigma)
    vertical = directions[int(np.argmin(noise))]                 # the best-determined line
    return levelled("vertical_lines", "20-21", "vertical_line_level", items, (lookup, sigma, cams), vertical, up)


def one_horizontal_line(model, item, sigma=None):
    """One horizontal line: the single rotation tau of Eq. (22).

    The rotation is about the line through the origin perpendicular to the
    line's projection on the model xy-plane (azimuth beta_0 of that
    projection, held constant from points 1 and 2); z'_i - z'_1 = 0 for every
    point i >= 2.  Two points are the unique case: tan(tau) = dz / h, h the
    plan length of P2 - P1.  A line parallel to the model z axis gives
    tau = +-90 degrees about the model y axis.  Only this one rotation is
    determined (as by one vertical plane, the one perpendicular to the line).
    """
    require(item, ("horizontal_line",), 2)
    lookup, sigma, cams = model_coordinates(model, sigma)
    P = _points(lookup, item)
    d = P[1] - P[0]
    if np.linalg.norm(d) <= 1e-12 * max(np.abs(P).max(), 1.0):
        raise ControlError(f"{item.label}: its points 1 and 2 coincide and do not define a line")
    beta0 = math.atan2(d[1], d[0]) if math.hypot(d[0], d[1]) > 1e-12 * np.linalg.norm(d) else 0.0
    tau = math.atan2(d[2], d[0] * math.cos(beta0) + d[1] * math.sin(beta0))
    obs = Observations(lookup, sigma, cams)
    term = repeat_terms("horizontal_line_single_rotation", item, obs.points(item.points, item), [("x", 0)],
                         {"trace_azimuth": ("const", beta0)})
    axis = (-math.sin(beta0), math.cos(beta0), 0.0)
    result, _ = _adjust("one_horizontal_line", "22", [item], obs, [term], ["tau"], [tau],
                        "one rotation tau (about the horizontal perpendicular to the line); the model is "
                        "NOT levelled", {"tau": tau}, lambda p: rotation_about_line(axis, p["tau"]))
    result.constants["trace_azimuth"] = beta0
    result.constants["rotation_axis"] = np.array(axis)
    return result


def horizontal_lines(model, items, up=None, sigma=None):
    """Two or more horizontal lines, not all parallel: omega and phi, Eq. (22) with Eq. (15).

    z'_i - z'_1 = 0 for the points of each line, each line with its own
    point 1.  Two lines of two points are the unique case (closed form: the
    vertical is the cross product of their directions).
    """
    items = [items] if isinstance(items, ControlItem) else list(items)
    if len(items) < 2:
        raise ControlError(f"horizontal_lines: needs at least two horizontal lines, got {_names(items)} "
                           "(one line gives a single rotation: use one_horizontal_line)")
    lookup, sigma, cams = model_coordinates(model, sigma)
    dirs, noise = fit_each(items, ("horizontal_line",), 2, line_fit, lookup, sigma)
    vertical = pairwise_vertical(dirs, [i.name for i in items], noise, "the horizontal lines")
    return levelled("horizontal_lines", "22", "horizontal_lines_level", items, (lookup, sigma, cams), vertical, up)


def inclined_line(model, item, sigma=None):
    """An inclined (general) line: determines none of the seven parameters.

    Its conditions, Eq. (44)-(46) (two independent rows per point i >= 3),
    only test the straightness of the model's line: redundancy 2 (n - 2).
    """
    require(item, ("line",), 3)
    return model_test("inclined_line", "44-46", item, "general_line", line_fit, sigma, model,
                      "nothing: an inclined line fixes none of the seven parameters")


def known_angle(model, item, sigma=None):
    """A known angle alone: determines nothing (Eq. (1) is conformal; angles survive relative orientation).

    The cosine law, Eq. (47), tests the model's angle against the known value
    (redundancy 1).
    """
    require(item, ("angle", "horizontal_angle", "vertical_angle"))
    if item.value is None:
        raise ControlError(f"{item.label}: a known angle needs its value")

    def terms(obs, lookup):
        _check_angle(_points(lookup, item), item)
        idx = obs.points(item.points, item)
        theta = obs.scalar(item.name, item.value, item.sigma)
        return [Term("angle", item, {"point_1": ("points", idx[None, 0]), "point_2": ("points", idx[None, 1]),
                                     "point_3": ("points", idx[None, 2]), "theta": ("vector", [("l", theta)])})]
    return _nothing("known_angle", "47-49", item, terms, sigma, model,
                    "nothing: a known angle fixes none of the seven parameters")


def horizontal_angle_azimuth(model, item, axis=None, scale=None, apex_origin=True, up=None, sigma=None):
    """A known horizontal angle with one side along the Y- (or X-) axis: omega, phi, kappa (+ C), Eq. (23)-(25).

    The model is first levelled by the plane of the angle (Eq. (18)-(19),
    closed form from its three points); then kappa of Eq. (23) turns the side
    from the apex (point 1) to point 2 onto the +Y axis (X'_2 - X'_1 = 0,
    Eq. (24); Eq. (25) tan(kappa) = -(x'2 - x'1)/(y'2 - y'1)) or onto +X.
    Eq. (25) has two roots kappa and kappa + pi; the one that makes the side
    point along +axis is taken.  With ``apex_origin`` the apex becomes the
    origin: C = -s R x_apex, s = ``scale`` (default 1: the angle does not
    give the scale).  Six conditions, six unknowns: the unique case; the
    joint adjustment propagates the standard deviations.
    """
    require(item, ("horizontal_angle",))
    axis = (axis or item.axis or "").upper()
    if axis not in ("X", "Y"):
        raise ControlError(f"{item.label}: say which axis its side (apex -> point 2) runs along: 'X' or 'Y'")
    s = 1.0 if scale is None else float(scale)
    if not (np.isfinite(s) and s > 0):
        raise ControlError(f"{item.label}: the scale must be positive, got {scale}")
    lookup, sigma, cams = model_coordinates(model, sigma)
    P = _points(lookup, item)
    _check_angle(P, item)
    normal, _ = plane_fit(P, item, sigma)
    omega, phi = level_from_vertical(normal, up)
    d = (rotation_phi(phi) @ rotation_omega(omega) @ (P[1] - P[0]))
    azimuth = math.atan2(d[1], d[0])
    kappa = _wrap(azimuth - math.pi / 2 if axis == "Y" else azimuth)   # the root with the side along +axis
    R = rotation_opk(omega, phi, kappa)
    C = -s * R @ P[0]
    names = ["omega", "phi", "kappa"] + (["Cx", "Cy", "Cz"] if apex_origin else [])
    x0 = [omega, phi, kappa] + (list(C) if apex_origin else [])
    obs = Observations(lookup, sigma, cams)
    idx = obs.points(item.points, item)
    terms = [repeat_terms("horizontal_plane_level", item, idx, [("x", 0), ("x", 1)])]
    leveled = Chain([("c", 1.0), ("x", 0), ("x", 1), ("c", 0.0), ("c", 0.0), ("c", 0.0), ("c", 0.0)])
    terms.append(Term(f"azimuth_side_along_{axis}", item, {
        "orientation": ("vector", [("x", 2)]), "leveled_1": ("points", idx[None, 0]),
        "leveled_i": ("points", idx[None, 1])}, chain=leveled))
    if apex_origin:
        origin = ControlItem("control_point", (item.points[0],), value=(0.0, 0.0, 0.0), name=f"{item.name}: apex")
        terms.append(Term("absolute_control", origin, {
            "orientation": ("vector", [("c", s), ("x", 0), ("x", 1), ("x", 2), ("x", 3), ("x", 4), ("x", 5)]),
            "model_point": ("points", idx[None, 0]), "control_point": ("const", np.zeros(3))}))
    result, _ = _adjust("horizontal_angle_azimuth", "18-19, 23-25", [item], obs, terms, names, x0,
                        "omega, phi (levelled by the angle's plane) and kappa (the side along +"
                        f"{axis}){'; Cx, Cy, Cz with the apex as origin' if apex_origin else ''}",
                        dict(zip(names, x0)), lambda p: rotation_opk(p["omega"], p["phi"], p["kappa"]))
    result.parameters["kappa"] = _wrap(result.parameters["kappa"])
    result.seven = dict(result.parameters)
    result.constants.update(axis=axis, scale=s)
    if apex_origin:
        result.translation = np.array([result.parameters[c] for c in ("Cx", "Cy", "Cz")])
        result.scale = s if scale is not None else None
        if scale is None:
            result.notes.append("scale held at s = 1 (not determined): C = -R x_apex is at model scale")
    if item.value is not None:
        model_angle = math.acos(np.clip((P[1] - P[0]) @ (P[2] - P[0]) /
                                        (np.linalg.norm(P[1] - P[0]) * np.linalg.norm(P[2] - P[0])), -1, 1))
        result.notes.append(f"the angle's value is not used (it fixes nothing); model angle {model_angle:.6f} "
                            f"rad vs known {item.value:.6f}")
    return result


def shapes(model, items, sigma=None):
    """Known shapes (spheres, circles): nothing, or the scale s when a dimension is known.

    Shapes survive relative orientation, so a sphere (Eq. (50) with its
    a, b, c, d) or a circle (Eq. (53)-(54) with centre and radius) of unknown
    size only tests the model.  A known radius R gives the scale: the
    conditions are written on the scaled model points s x (Eq. (1) with
    R = I, C = 0) with R observed: Eq. (53) for a sphere's points, Eq. (53)
    and (54) for a circle's.  Closed form: algebraic fit, s = R / r_model
    (the mean over the sized shapes).  The shapes' own parameters are in
    ``shape_parameters`` (centres of sized shapes in the scaled frame).
    """
    items = [items] if isinstance(items, ControlItem) else list(items)
    if not items:
        raise ControlError("shapes: needs at least one sphere or circle")
    lookup, sigma, cams = model_coordinates(model, sigma)
    fits = {}
    for item in items:
        require(item, ("sphere", "circle"))
        P = _points(lookup, item)
        fits[item.name] = sphere_fit(P, item) if item.kind == "sphere" else circle_fit(P, item, sigma)[:2]
    ratios = [i.value / fits[i.name][1] for i in items if i.value is not None]
    sized = bool(ratios)
    s0 = float(np.mean(ratios)) if sized else 1.0
    names, x0 = (["s"], [s0]) if sized else ([], [])
    obs = Observations(lookup, sigma, cams)
    terms, shape_cols = [], {}
    for item in items:
        idx = obs.points(item.points, item)
        centre, radius = fits[item.name]
        col = len(names)
        if item.kind == "sphere" and item.value is None:            # Eq. (50) with a, b, c, d
            labels = ("a", "b", "c", "d")
            x0 += list(centre) + [radius ** 2 - centre @ centre]
            terms.append(Term("sphere", item, {"point_j": ("points", idx),
                                               "sphere": ("vector", [("x", col + k) for k in range(4)])}))
        elif item.value is None:                                     # circle of unknown radius
            labels = ("X0", "Y0", "Z0", "R")
            x0 += list(centre) + [radius]
            circle = [("x", col + k) for k in range(4)]
            terms += _circle_terms(item, idx, circle, None)
        else:                                                        # known radius: scale by Eq. (53)
            labels = ("X0", "Y0", "Z0")
            x0 += list(s0 * centre)
            circle = [("x", col), ("x", col + 1), ("x", col + 2), ("l", obs.scalar(item.name, item.value, item.sigma))]
            terms += _circle_terms(item, idx, circle, Chain([("x", 0)] + [("c", 0.0)] * 6))
        names += [f"{item.name}.{c}" for c in labels]
        shape_cols[item.name] = (col, labels)
    n_main = 1 if sized else 0
    determines = "the scale s (a known dimension)" if sized else "nothing: shapes fix none of the seven parameters"
    result, adj = _adjust("shapes", "50-54", items, obs, terms, names[:n_main], x0, determines,
                          {"s": s0} if sized else {}, lambda p: np.eye(3), extra_names=names[n_main:])
    for name, (col, labels) in shape_cols.items():
        result.shape_parameters[name] = {lab: float(adj.parameters[col + k]) for k, lab in enumerate(labels)}
    if sized:
        result.scale = result.parameters["s"]
        result.seven = {"s": result.scale}
    return result


def _circle_terms(item, idx, circle, chain):
    """Eq. (53) for every point; for a circle also Eq. (54) for every point i >= 3."""
    terms = [Term("circle_point", item, {"point_j": ("points", idx), "circle": ("vector", circle)}, chain=chain)]
    if item.kind == "circle":
        terms.append(Term("circle_plane", item, {**pattern_blocks("circle_plane", idx),
                                                 "circle": ("vector", circle)}, chain=chain))
    return terms
