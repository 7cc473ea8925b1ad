"""The sequential cases of scale and planes: known distances Eq. (2)-(4), vertical planes
Eq. (5)-(17), horizontal planes Eq. (18)-(19) and the inclined plane (which determines nothing)."""
import math

import numpy as np

from ..leastsquares.dense import Observations, Term, assemble
from ..leastsquares.statistics import a_posteriori_sigma0
from ..model.control import ControlError, ControlItem
from ..model.rotation import rotation_about_line, rotation_kappa, rotation_omega, rotation_phi
from .closed_forms import (fit_each, level_from_vertical, model_coordinates, parallel_angles, plane_fit, _points,
                           require, trace_angles)
from .result import _adjust, levelled, model_test, _names, pairwise_vertical, repeat_terms

__all__ = ["scale_from_distances", "one_vertical_plane", "vertical_plane_parallel", "vertical_planes",
    "horizontal_planes", "inclined_plane"]


def scale_from_distances(model, items, weighted=False, sigma=None):
    """Scale s from known distances, Eq. (2)-(4).

    Each known distance D (between camera stations, Eq. (3); object points,
    Eq. (4); or a camera station and a point) gives s_i = D / d, d its model
    length, as the generated condition F = s - D/d = 0.  ``weighted=False``
    returns the plain mean of Eq. (2); ``weighted=True`` the weighted mean,
    weights 1 / sigma^2(s_i) from the model sigma and the sigma of D (the
    Gauss-Helmert solution of the conditions).
    """
    items = [items] if isinstance(items, ControlItem) else list(items)
    if not items:
        raise ControlError("scale_from_distances: needs at least one known distance")
    lookup, sigma, cams = model_coordinates(model, sigma)
    obs = Observations(lookup, sigma, cams)
    terms, ratios = [], []
    for item in items:
        require(item, ("distance",))
        P = _points(lookup, item)
        d = float(np.linalg.norm(P[0] - P[1]))
        if d <= 1e-12 * max(np.abs(P).max(), 1.0):
            raise ControlError(f"{item.label}: its two points coincide in the model (model distance 0)")
        ratios.append(item.value / d)
        D = obs.scalar(item.name, item.value, item.sigma)
        idx = obs.points(item.points, item)
        terms.append(Term("scale_from_distance", item, {
            "orientation": ("vector", [("x", 0)]), "model_r": ("points", idx[None, 0]),
            "model_t": ("points", idx[None, 1]), "known_distance": ("vector", [("l", D)])}))
    mean = float(np.mean(ratios))
    kind = "weighted mean" if weighted else "plain mean, Eq. (2)"
    result, adj = _adjust("scale_from_distances", "2-4", items, obs, terms, ["s"], [mean],
                          f"the scale s ({kind})", {"s": mean}, lambda p: np.eye(3))
    if not weighted:       # Eq. (2) itself, with the variance of the mean propagated
        F, A, B, _ = assemble(terms, np.array([mean]), obs.values)
        # covariance of the s_i = D_i / d_i: distances that share a point are correlated
        cov_ratios = (A * obs.variances) @ A.T
        resid = mean - np.array(ratios)
        n = len(items)
        sigma0 = float(a_posteriori_sigma0(resid @ np.linalg.solve(cov_ratios, resid), n - 1))
        factor = 1.0 if sigma is not None else sigma0
        result.parameters["s"] = mean
        result.std["s"] = float(math.sqrt(cov_ratios.sum()) / n * factor)
        result.covariance = np.array([[result.std["s"] ** 2]])
        result.sigma0 = sigma0
        result.residuals.update({item.name: float(r) for item, r in zip(items, resid)})
        result.notes.append("plain mean of Eq. (2); residuals by item: s - D_i/d_i")
    result.scale = result.parameters["s"]
    result.seven = {"s": result.scale}
    result.constants["ratios"] = ratios
    return result


def one_vertical_plane(model, item, sigma=None):
    """One vertical plane by the rotation alpha about its trace at azimuth beta, Eq. (5)-(12).

    The directed line through the origin parallel to the plane's trace in
    the model xy-plane has direction cosines (cos beta, sin beta, 0), Eq. (7);
    the rotation alpha about it, Eq. (8), makes the plane vertical.  Each
    point i >= 2 gives Eq. (12).  Three points (two conditions) are the
    unique case, solved in closed form from the plane's normal; more points
    are adjusted by least squares.  The plane becomes vertical but the model
    is not levelled: this fixes one rotation only.

    Accepts a vertical_plane or a vertical_angle item (the paper: a known
    vertical angle is equivalent to a known vertical plane).
    """
    require(item, ("vertical_plane", "vertical_angle"), 3)
    lookup, sigma, cams = model_coordinates(model, sigma)
    P = _points(lookup, item)
    normal, _ = plane_fit(P, item, sigma)      # three points: the exact plane (unique case)
    alpha, beta = trace_angles(normal)
    obs = Observations(lookup, sigma, cams)
    idx = obs.points(item.points, item)
    term = repeat_terms("vertical_plane_trace", item, idx, [("x", 0), ("x", 1)])
    result, _ = _adjust("one_vertical_plane", "5-12", [item], obs, [term], ["alpha", "beta"], [alpha, beta],
                        "one rotation: the plane made vertical by alpha about its trace; the model is NOT levelled",
                        {"alpha": alpha, "beta": beta}, _trace_rotation)
    a, b = trace_angles(np.array([math.cos(result.parameters["alpha"]) * math.sin(result.parameters["beta"]),
                                   -math.cos(result.parameters["alpha"]) * math.cos(result.parameters["beta"]),
                                   math.sin(result.parameters["alpha"])]))
    result.parameters.update(alpha=a, beta=b)
    result.rotation = _trace_rotation(result.parameters)
    return result


def _trace_rotation(p):
    """Eq. (8): rotation by alpha about the directed line (cos beta, sin beta, 0)."""
    return rotation_about_line((math.cos(p["beta"]), math.sin(p["beta"]), 0.0), p["alpha"])


def vertical_plane_parallel(model, item, axis=None, sigma=None):
    """A vertical plane parallel to the XZ-plane (omega, kappa) or the YZ-plane (phi, kappa), Eq. (13)-(14).

    XZ: R = R_kappa R_omega, Eq. (13), and y'_i - y'_1 = 0, Eq. (14).  YZ:
    R = R_kappa R_phi and x'_i - x'_1 = 0 (derived; the paper says "similar").
    Three points are the unique case (closed form from the plane's normal,
    which is the second (first) row of R); more are adjusted.  The rotation
    about the plane's normal stays free.
    """
    require(item, ("vertical_plane",), 3)
    axis = (axis or item.axis or "").upper()
    if axis not in ("XZ", "YZ"):
        raise ControlError(f"{item.label}: say which plane it is parallel to: axis 'XZ' or 'YZ', got {axis!r}")
    lookup, sigma, cams = model_coordinates(model, sigma)
    P = _points(lookup, item)
    normal, _ = plane_fit(P, item, sigma)
    a, kappa = parallel_angles(normal, axis)
    first = "omega" if axis == "XZ" else "phi"
    obs = Observations(lookup, sigma, cams)
    idx = obs.points(item.points, item)
    term = repeat_terms(f"vertical_plane_parallel_{axis}", item, idx, [("x", 0), ("x", 1)])

    def rotation_of(p):
        first_rotation = rotation_omega(p["omega"]) if axis == "XZ" else rotation_phi(p["phi"])
        return rotation_kappa(p["kappa"]) @ first_rotation

    result, _ = _adjust(f"vertical_plane_parallel_{axis}", "13-14", [item], obs, [term], [first, "kappa"],
                        [a, kappa], f"{first} and kappa with R = R_kappa R_{first}: the plane's normal becomes "
                        f"the object {'Y' if axis == 'XZ' else 'X'} axis; the rotation about it stays free",
                        {first: a, "kappa": kappa}, rotation_of)
    row = result.rotation[1 if axis == "XZ" else 0]
    result.parameters[first], result.parameters["kappa"] = parallel_angles(row, axis)
    result.rotation = rotation_of(result.parameters)
    result.constants["axis"] = axis
    return result


def vertical_planes(model, items, up=None, sigma=None):
    """Two or more vertical planes, not all parallel: omega and phi, Eq. (15)-(17).

    R = R_phi R_omega, Eq. (15); every point i >= 3 of a plane gives Eq. (16)
    with the plane's own points 1 and 2 (x', y' by Eq. (17)).  Two planes of
    three points are the unique case, solved in closed form: the vertical is
    the cross product of the two plane normals.
    """
    items = [items] if isinstance(items, ControlItem) else list(items)
    if len(items) < 2:
        raise ControlError(f"vertical_planes: needs at least two vertical planes, got {_names(items)} "
                           "(one plane cannot level the model: use one_vertical_plane)")
    lookup, sigma, cams = model_coordinates(model, sigma)
    normals, noise = fit_each(items, ("vertical_plane", "vertical_angle"), 3, plane_fit, lookup, sigma)
    vertical = pairwise_vertical(normals, [i.name for i in items], noise, "the vertical planes")
    omega0, phi0 = level_from_vertical(vertical, up)
    R0 = rotation_phi(phi0) @ rotation_omega(omega0)
    for item in items:   # Eq. (16) needs points 1 and 2 apart in plan after levelling
        P = _points(lookup, item)[:2] @ R0.T
        if np.linalg.norm(P[1, :2] - P[0, :2]) <= 1e-6 * np.linalg.norm(P[1] - P[0]):
            raise ControlError(f"{item.label}: its points 1 and 2 lie on one vertical; Eq. (16) needs them "
                               "apart in plan (reorder the points)")
    return levelled("vertical_planes", "15-17", "vertical_planes_level", items, (lookup, sigma, cams), vertical, up)


def horizontal_planes(model, items, up=None, sigma=None):
    """One or more horizontal planes: omega and phi, Eq. (18)-(19).

    z'_i - z'_1 = 0 with z' = r3 (x, y, z), r3 the third row of Eq. (15);
    each plane uses its own first point.  One plane of three points is the
    unique case (closed form: its normal is the vertical).  Accepts
    horizontal_angle items too (a known horizontal angle is equivalent to a
    horizontal plane).
    """
    items = [items] if isinstance(items, ControlItem) else list(items)
    if not items:
        raise ControlError("horizontal_planes: needs at least one horizontal plane")
    lookup, sigma, cams = model_coordinates(model, sigma)
    normals, noise = fit_each(items, ("horizontal_plane", "horizontal_angle"), 3, plane_fit, lookup, sigma)
    vertical = normals[int(np.argmin(noise))]                    # the best-determined plane
    return levelled("horizontal_planes", "18-19", "horizontal_plane_level", items, (lookup, sigma, cams), vertical,
                    up)


def inclined_plane(model, item, sigma=None):
    """An inclined (general) plane: determines none of the seven parameters.

    The same points lie on a plane in the model (relative orientation keeps
    shapes), so the plane's conditions, Eq. (37), only test the model: every
    point i >= 4 gives one, the redundancy is n - 3 and sigma0 says how flat
    the model's plane is.
    """
    require(item, ("plane",), 4)

    return model_test("inclined_plane", "37", item, "general_plane", plane_fit, sigma, model,
                      "nothing: an inclined plane fixes none of the seven parameters")
