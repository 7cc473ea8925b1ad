"""The sequential system: absolute orientation from relative control, case by case, Eq. (1)-(25).

A relatively oriented stereo model has arbitrary scale, attitude and
position.  Each function below is one case of the paper; it solves for the
parameters that case determines, in the paper's own parametrisation, with
the generated condition functions (photolib.generated.sequential):

======================================  =====================  ===============================
function                                Eq.                    unknowns
======================================  =====================  ===============================
:func:`scale_from_distances`            (2)-(4)                s (plain or weighted mean)
:func:`one_vertical_plane`              (5)-(12)               alpha, beta (rotation about the trace)
:func:`vertical_plane_parallel`         (13)-(14)              omega, kappa (XZ) / phi, kappa (YZ)
:func:`vertical_planes`                 (15)-(17)              omega, phi (>= 2 non-parallel planes)
:func:`horizontal_planes`               (18)-(19)              omega, phi
:func:`vertical_lines`                  (20)-(21)              omega, phi
:func:`one_horizontal_line`             (22)                   tau (single rotation)
:func:`horizontal_lines`                (22)                   omega, phi (>= 2 non-parallel lines)
:func:`horizontal_angle_azimuth`        (18)-(19), (23)-(25)   omega, phi, kappa (+ Cx, Cy, Cz: apex)
:func:`inclined_plane`, :func:`inclined_line`, :func:`known_angle`   nothing
:func:`shapes`                          (50)-(54)              nothing, or s when a dimension is known
======================================  =====================  ===============================

Model coordinates are the observations (Gauss-Helmert model): a condition
F(parameters, model coordinates) = 0 is linearized A v + B dx + w = 0 with
A = dF/d(observations) and B = dF/d(parameters) taken from the generated
Jacobians, and solved with the weight (A Q A^T)^-1 of the conditions
(:func:`photolib.sequential_adjustment.gauss_helmert`).  The unique case
(as many conditions as unknowns) is solved in closed form; the closed form
is the initial value of the iterations when there is redundancy.

Standard deviations are *a priori* (from the model-coordinate sigma) when a
sigma is known (argument ``sigma`` or ``StereoModel.sigma > 0``), otherwise
*a posteriori* (unit weights scaled by sigma0); ``CaseResult.std_basis``
says which.

Sign conventions that the control cannot decide (stated once):

* levelling finds the vertical only up to its sense; the sense is chosen with
  the ``up`` model vector (default: the model's +z axis) on the upper side;
* a vertical plane's normal has no sign: Eq. (8) gives the same rotation for
  (alpha, beta) and (-alpha, beta + pi); beta in (-pi/2, pi/2] is reported;
* parallel to XZ (YZ): of the two solutions (omega, kappa), (omega + pi,
  -kappa) the one with |omega| <= pi/2 (|phi| <= pi/2) is reported.
"""
from dataclasses import dataclass, field
import math

import numpy as np

from . import conditions, geometry
from .control import ControlError, ControlItem
from .rotation import rotation_about_line, rotation_kappa, rotation_omega, rotation_opk, rotation_phi
# the Gauss-Helmert engine, re-exported here (photolib.absolute_orientation and
# photolib.determinability import it, with _point, _solve_normal and _weight_of_conditions, from here)
from .sequential_adjustment import (LEVEL_FORMS, Adjustment, AdjustmentError, Chain,  # noqa: F401
                                    NotDeterminedError, Observations, Term, _point, _solve_normal,
                                    _weight_of_conditions, assemble, gauss_helmert, independent_rows)

__all__ = [
    "PARAMETERS", "AdjustmentError", "NotDeterminedError", "Observations", "Chain", "Term",
    "Adjustment", "gauss_helmert", "assemble", "independent_rows", "CaseResult", "model_coordinates",
    "scale_from_distances", "one_vertical_plane", "vertical_plane_parallel", "vertical_planes",
    "horizontal_planes", "inclined_plane", "vertical_lines", "one_horizontal_line",
    "horizontal_lines", "inclined_line", "known_angle", "horizontal_angle_azimuth", "shapes",
    "CASE_FUNCTIONS", "solve_case", "case_truth", "level_from_vertical", "plane_fit", "line_fit",
    "sphere_fit", "circle_fit",
]

PARAMETERS = ("s", "omega", "phi", "kappa", "Cx", "Cy", "Cz")
UP = np.array([0.0, 0.0, 1.0])


# --------------------------------------------------------------------------- coordinates

def model_coordinates(model, sigma=None):
    """(lookup, sigma, camera ids) of a StereoModel or a plain mapping id -> (x, y, z).

    ``sigma`` overrides the model's noise sigma; a sigma of 0 or None means
    "unknown" (unit weights, a posteriori standard deviations).
    """
    if hasattr(model, "model_points"):
        cameras = dict(getattr(model, "camera_stations", {}) or {})
        lookup = {**model.model_points, **cameras}
        sigma = getattr(model, "sigma", None) if sigma is None else sigma
    else:
        lookup, cameras = dict(model), {}
    if sigma is not None and not (np.isfinite(sigma) and sigma >= 0):
        raise ControlError(f"model-coordinate sigma must be finite and >= 0, got {sigma}")
    return lookup, (float(sigma) if sigma else None), set(cameras)


def _points(lookup, item, ids=None):
    return np.array([_point(lookup, pid, item) for pid in (item.points if ids is None else ids)])


def _require(item, kinds, min_points=None):
    if not isinstance(item, ControlItem):
        raise ControlError(f"expected a ControlItem, got {type(item).__name__}")
    if item.kind not in kinds:
        raise ControlError(f"{item.label}: this case needs an item of kind {' or '.join(kinds)}")
    if min_points and len(item.points) < min_points:
        raise ControlError(f"{item.label}: too few points for this case: needs at least {min_points}, "
                           f"got {len(item.points)}")


# --------------------------------------------------------------------------- geometry (closed forms)

def plane_fit(P, item, sigma=None):
    """Unit normal of the plane through points P (n, 3), and its angular noise (geometry.fit_plane).

    The normal is the smallest singular vector of the centred points (for
    three points the exact plane through them).  Raises ControlError when the
    points are coincident or collinear (within the noise when sigma is known).
    """
    fit = geometry.fit_plane(P)
    sv = fit.singular_values
    tol = max(1e-9 * sv[0], 3.0 * (sigma or 0.0) * math.sqrt(len(P)))
    if sv[0] <= tol:
        raise ControlError(f"{item.label}: the points coincide and define no plane")
    if sv[1] <= tol:
        raise ControlError(f"{item.label}: the points are collinear and do not define a plane")
    noise = (sigma or 0.0) / sv[1]
    return fit.normal, noise


def line_fit(P, item, sigma=None):
    """Unit direction of the line through points P (n, 3), and its angular noise (geometry.fit_line)."""
    fit = geometry.fit_line(P)
    sv = fit.singular_values
    extent = 1e-12 * np.abs(P).max(initial=0.0)            # round-off, relative: unit-free
    noise = 3.0 * (sigma or 0.0) * math.sqrt(len(P))
    if sv[0] <= max(extent, noise):
        why = "coincide" if sv[0] <= extent else f"are spread less than 3 standard deviations ({sigma:g})"
        raise ControlError(f"{item.label}: the points {why} and do not define a line")
    return fit.direction, (sigma or 0.0) / sv[0]


def sphere_fit(P, item):
    """Centre and radius of the sphere through P (algebraic fit of Eq. (50), geometry.fit_sphere)."""
    try:
        fit = geometry.fit_sphere(P)
    except geometry.GeometryError as error:
        raise ControlError(f"{item.label}: {error}") from None
    return fit.centre, fit.radius


def circle_fit(P, item, sigma=None):
    """Centre, radius and normal of the circle through P (plane fit, then algebraic circle).

    The in-plane frame is right-handed, (e1, normal x e1, normal), where
    :func:`photolib.geometry.fit_circle` takes the first two principal axes:
    the same circle up to rounding; kept so that the sequential system's
    numbers do not change in the last digit.
    """
    normal, _ = plane_fit(P, item, sigma)
    m, _, axes = geometry.principal_axes(P)
    e1 = axes[0]
    e2 = np.cross(normal, e1)
    uv = np.column_stack([(P - m) @ e1, (P - m) @ e2])
    abc = geometry.circle_in_plane(uv)
    radius = math.sqrt(max(abc[2] + abc[:2] @ abc[:2], 0.0))
    return m + abc[0] * e1 + abc[1] * e2, radius, normal


def level_from_vertical(z_model, up=None):
    """(omega, phi) of R = R_phi R_omega, Eq. (15), whose third row is the vertical z_model.

    The third row r3 = (sin phi, -sin omega cos phi, cos omega cos phi) of
    Eq. (15) is the object Z axis seen in the model; its sense is chosen on
    the side of ``up`` (default the model +z axis).
    """
    z = np.asarray(z_model, float) / np.linalg.norm(z_model)
    if z @ (UP if up is None else np.asarray(up, float)) < 0:
        z = -z
    return math.atan2(-z[1], z[2]), math.asin(float(np.clip(z[0], -1.0, 1.0)))


def _trace_angles(u):
    """(alpha, beta) of Eq. (12) from the model normal u = (cos a sin b, -cos a cos b, sin a)."""
    u = u / np.linalg.norm(u)
    alpha, beta = math.asin(float(np.clip(u[2], -1, 1))), math.atan2(u[0], -u[1])
    if not (-math.pi / 2 < beta <= math.pi / 2):      # same rotation as (-alpha, beta -+ pi)
        alpha, beta = -alpha, beta - math.copysign(math.pi, beta)
    return alpha, beta


def _parallel_angles(n, axis):
    """(omega, kappa) for XZ or (phi, kappa) for YZ from the model normal n of the plane."""
    n = n / np.linalg.norm(n)
    if axis == "XZ":          # second row of R_kappa R_omega = (-sk, ck cw, ck sw), |omega| <= pi/2
        n = n if n[1] >= 0 else -n
        return math.atan2(n[2], n[1]), math.atan2(-n[0], math.hypot(n[1], n[2]))
    n = n if n[0] >= 0 else -n  # first row of R_kappa R_phi = (ck cp, sk, -ck sp), |phi| <= pi/2
    return math.atan2(-n[2], n[0]), math.atan2(n[1], math.hypot(n[0], n[2]))


def _wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


# --------------------------------------------------------------------------- results

@dataclass
class CaseResult:
    """What one sequential case determines, with its statistics.

    parameters / std   the case's unknowns in the paper's parametrisation (dict name -> value)
    seven              the Eq. (1) parameters the case fixes individually (name -> value)
    rotation           the rotation x' = R x the solution implies (identity when none)
    scale, translation s and C when the case determines them, else None
    residuals          model-coordinate residuals by point id (3,), observed-value residuals by label
    redundancy, sigma0 conditions minus unknowns; a posteriori sqrt(v^T P v / r) (nan when r = 0)
    closed_form        the closed-form values: the solution of the unique case; with redundancy, the
                       initial values (the same closed form applied to all the item's points)
    std_basis          'a priori' (from the model sigma) or 'a posteriori' (unit weights times sigma0)
    """
    case: str
    equations: str
    items: tuple
    parameters: dict
    std: dict
    covariance: np.ndarray
    closed_form: dict
    redundancy: int
    sigma0: float
    std_basis: str
    residuals: dict
    rotation: np.ndarray
    determines: str
    seven: dict = field(default_factory=dict)
    scale: float = None
    translation: np.ndarray = None
    constants: dict = field(default_factory=dict)
    shape_parameters: dict = field(default_factory=dict)
    iterations: int = 0
    conditions: int = 0
    notes: list = field(default_factory=list)

    def apply(self, coordinates):
        """x' = s R x + C with what the case determined (s = 1, C = 0 where it did not)."""
        x = np.asarray(coordinates, dtype=float)
        s = 1.0 if self.scale is None else self.scale
        C = np.zeros(3) if self.translation is None else self.translation
        return s * x @ self.rotation.T + C

    def summary(self):
        lines = [f"{self.case}  [Eq. {self.equations}]  items: {', '.join(self.items)}",
                 f"  determines: {self.determines}"]
        if self.parameters:
            for name, value in self.parameters.items():
                lines.append(f"  {name:>6} = {value: .9f}  +- {self.std.get(name, float('nan')):.3e}")
        else:
            lines.append("  (none of the seven parameters of Eq. (1))")
        s0 = "n/a" if not np.isfinite(self.sigma0) else f"{self.sigma0:.3f}"
        lines.append(f"  conditions {self.conditions}, redundancy {self.redundancy}, sigma0 {s0} "
                     f"(std {self.std_basis}), iterations {self.iterations}")
        lines += [f"  note: {n}" for n in self.notes]
        return "\n".join(lines)


def _names(items):
    return ", ".join(repr(getattr(i, "name", i)) for i in items) or "none"


def _context(case, items):
    return f"{case} with {', '.join(repr(i.name) for i in items)}"


def _adjust(case, equations, items, obs, terms, names, x0, determines, closed_form,
            rotation_of, extra_names=(), **fields):
    """Run the adjustment of one case and package its CaseResult."""
    names = list(names) + list(extra_names)
    # the levelling (omega, phi) is stepped as a local increment: regular at phi = +-90 degrees too
    level = names[:2] == ["omega", "phi"] and bool(terms) and all(t.name in LEVEL_FORMS for t in terms)
    adj = gauss_helmert(terms, x0, obs, names=names, context=_context(case, items),
                        rotation=(0, 1) if level else None)
    x, cov = adj.parameters, adj.covariance
    a_priori = obs.sigma is not None
    factor = 1.0 if a_priori else (adj.sigma0 if adj.redundancy > 0 else float("nan"))
    n = len(names) - len(extra_names)
    params = {nm: float(x[k]) for k, nm in enumerate(names[:n])}
    std = {nm: float(math.sqrt(max(cov[k, k], 0.0)) * factor) for k, nm in enumerate(names[:n])}
    result = CaseResult(
        case=case, equations=equations, items=tuple(i.name for i in items), parameters=params, std=std,
        covariance=cov[:n, :n] * factor ** 2, closed_form=closed_form, redundancy=adj.redundancy,
        sigma0=adj.sigma0, std_basis="a priori" if a_priori else "a posteriori",
        residuals=obs.residuals(adj.residuals), rotation=rotation_of(params), determines=determines,
        iterations=adj.iterations, conditions=adj.conditions, **fields)
    if level and abs(abs(x[1]) - math.pi / 2) < 1e-3:
        result.notes.append("phi = +-90 degrees: the model is levelled, but omega has no effect there (the "
                            "levelling was stepped as R <- R(dtheta) R0); see the rotation")
    return result, adj


def _repeat_terms(name, item, idx, orientation, extra=None):
    """Term over the paper's instance pattern of ``name`` for an item's point indices (n, 3)."""
    inst = conditions.instances(name, len(idx))
    blocks = {b: ("points", idx[inst[:, k]]) for k, b in enumerate(conditions.point_blocks(name))}
    blocks["orientation"] = ("vector", orientation)
    blocks.update(extra or {})
    return Term(name, item, blocks)


# --------------------------------------------------------------------------- Eq. (2)-(4): scale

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
        _require(item, ("distance",))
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
        sigma0 = (float(math.sqrt(resid @ np.linalg.solve(cov_ratios, resid) / (n - 1)))
                  if n > 1 else float("nan"))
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


# --------------------------------------------------------------------------- Eq. (5)-(12): one vertical plane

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
    _require(item, ("vertical_plane", "vertical_angle"), 3)
    lookup, sigma, cams = model_coordinates(model, sigma)
    P = _points(lookup, item)
    normal, _ = plane_fit(P, item, sigma)      # three points: the exact plane (unique case)
    alpha, beta = _trace_angles(normal)
    obs = Observations(lookup, sigma, cams)
    idx = obs.points(item.points, item)
    term = _repeat_terms("vertical_plane_trace", item, idx, [("x", 0), ("x", 1)])
    result, _ = _adjust("one_vertical_plane", "5-12", [item], obs, [term], ["alpha", "beta"], [alpha, beta],
                        "one rotation: the plane made vertical by alpha about its trace; the model is NOT levelled",
                        {"alpha": alpha, "beta": beta}, _trace_rotation)
    a, b = _trace_angles(np.array([math.cos(result.parameters["alpha"]) * math.sin(result.parameters["beta"]),
                                   -math.cos(result.parameters["alpha"]) * math.cos(result.parameters["beta"]),
                                   math.sin(result.parameters["alpha"])]))
    result.parameters.update(alpha=a, beta=b)
    result.rotation = _trace_rotation(result.parameters)
    return result


def _trace_rotation(p):
    """Eq. (8): rotation by alpha about the directed line (cos beta, sin beta, 0)."""
    return rotation_about_line((math.cos(p["beta"]), math.sin(p["beta"]), 0.0), p["alpha"])


# --------------------------------------------------------------------------- Eq. (13)-(14)

def vertical_plane_parallel(model, item, axis=None, sigma=None):
    """A vertical plane parallel to the XZ-plane (omega, kappa) or the YZ-plane (phi, kappa), Eq. (13)-(14).

    XZ: R = R_kappa R_omega, Eq. (13), and y'_i - y'_1 = 0, Eq. (14).  YZ:
    R = R_kappa R_phi and x'_i - x'_1 = 0 (derived; the paper says "similar").
    Three points are the unique case (closed form from the plane's normal,
    which is the second (first) row of R); more are adjusted.  The rotation
    about the plane's normal stays free.
    """
    _require(item, ("vertical_plane",), 3)
    axis = (axis or item.axis or "").upper()
    if axis not in ("XZ", "YZ"):
        raise ControlError(f"{item.label}: say which plane it is parallel to: axis 'XZ' or 'YZ', got {axis!r}")
    lookup, sigma, cams = model_coordinates(model, sigma)
    P = _points(lookup, item)
    normal, _ = plane_fit(P, item, sigma)
    a, kappa = _parallel_angles(normal, axis)
    first = "omega" if axis == "XZ" else "phi"
    obs = Observations(lookup, sigma, cams)
    idx = obs.points(item.points, item)
    term = _repeat_terms(f"vertical_plane_parallel_{axis}", item, idx, [("x", 0), ("x", 1)])

    def rotation_of(p):
        first_rotation = rotation_omega(p["omega"]) if axis == "XZ" else rotation_phi(p["phi"])
        return rotation_kappa(p["kappa"]) @ first_rotation

    result, _ = _adjust(f"vertical_plane_parallel_{axis}", "13-14", [item], obs, [term], [first, "kappa"],
                        [a, kappa], f"{first} and kappa with R = R_kappa R_{first}: the plane's normal becomes "
                        f"the object {'Y' if axis == 'XZ' else 'X'} axis; the rotation about it stays free",
                        {first: a, "kappa": kappa}, rotation_of)
    row = result.rotation[1 if axis == "XZ" else 0]
    result.parameters[first], result.parameters["kappa"] = _parallel_angles(row, axis)
    result.rotation = rotation_of(result.parameters)
    result.constants["axis"] = axis
    return result


# --------------------------------------------------------------------------- levelling cases

def _levelling_result(case, equations, items, obs, terms, vertical, up, determines, notes=()):
    omega, phi = level_from_vertical(vertical, up)
    result, _ = _adjust(case, equations, items, obs, terms, ["omega", "phi"], [omega, phi], determines,
                        {"omega": omega, "phi": phi},
                        lambda p: rotation_phi(p["phi"]) @ rotation_omega(p["omega"]))
    result.seven = dict(result.parameters)
    result.notes += list(notes)
    return result


def _pairwise_vertical(directions, labels, noise, what):
    """The vertical as the cross product of the most nearly perpendicular pair of horizontal directions."""
    best = None
    for i in range(len(directions)):
        for j in range(i + 1, len(directions)):
            c = np.cross(directions[i], directions[j])
            tol = 1e-9 + 4.0 * math.hypot(noise[i], noise[j])
            if best is None or np.linalg.norm(c) - tol > best[0]:
                best = (np.linalg.norm(c) - tol, c, i, j)
    if best is None or best[0] <= 0:
        names = ", ".join(repr(n) for n in labels)
        raise ControlError(f"{what} {names} are parallel (within the noise): they cannot level the model; "
                           "give two that are not parallel")
    return best[1]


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
    normals, noise = [], []
    for item in items:
        _require(item, ("vertical_plane", "vertical_angle"), 3)
        n, e = plane_fit(_points(lookup, item), item, sigma)
        normals.append(n)
        noise.append(e)
    vertical = _pairwise_vertical(normals, [i.name for i in items], noise, "the vertical planes")
    obs = Observations(lookup, sigma, cams)
    terms = [_repeat_terms("vertical_planes_level", item, obs.points(item.points, item), [("x", 0), ("x", 1)])
             for item in items]
    omega0, phi0 = level_from_vertical(vertical, up)
    R0 = rotation_phi(phi0) @ rotation_omega(omega0)
    for item in items:   # Eq. (16) needs points 1 and 2 apart in plan after levelling
        P = _points(lookup, item)[:2] @ R0.T
        if np.linalg.norm(P[1, :2] - P[0, :2]) <= 1e-6 * np.linalg.norm(P[1] - P[0]):
            raise ControlError(f"{item.label}: its points 1 and 2 lie on one vertical; Eq. (16) needs them "
                               "apart in plan (reorder the points)")
    return _levelling_result("vertical_planes", "15-17", items, obs, terms, vertical, up,
                             "omega and phi: the model is levelled (kappa, s, C stay free)")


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
    fits = []
    for item in items:
        _require(item, ("horizontal_plane", "horizontal_angle"), 3)
        fits.append(plane_fit(_points(lookup, item), item, sigma))
    vertical = min(fits, key=lambda f: f[1])[0]
    obs = Observations(lookup, sigma, cams)
    terms = [_repeat_terms("horizontal_plane_level", item, obs.points(item.points, item), [("x", 0), ("x", 1)])
             for item in items]
    return _levelling_result("horizontal_planes", "18-19", items, obs, terms, vertical, up,
                             "omega and phi: the model is levelled (kappa, s, C stay free)")


def vertical_lines(model, items, up=None, sigma=None):
    """One or more vertical lines: omega and phi, Eq. (20)-(21).

    x'_i - x'_1 = 0, y'_i - y'_1 = 0 with x', y' of Eq. (17).  One line of two
    points is the unique case (closed form: the line is the vertical).
    """
    items = [items] if isinstance(items, ControlItem) else list(items)
    if not items:
        raise ControlError("vertical_lines: needs at least one vertical line")
    lookup, sigma, cams = model_coordinates(model, sigma)
    fits = []
    for item in items:
        _require(item, ("vertical_line",), 2)
        fits.append(line_fit(_points(lookup, item), item, sigma))
    vertical = min(fits, key=lambda f: f[1])[0]
    obs = Observations(lookup, sigma, cams)
    terms = [_repeat_terms("vertical_line_level", item, obs.points(item.points, item), [("x", 0), ("x", 1)])
             for item in items]
    return _levelling_result("vertical_lines", "20-21", items, obs, terms, vertical, up,
                             "omega and phi: the model is levelled (kappa, s, C stay free)")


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
    _require(item, ("horizontal_line",), 2)
    lookup, sigma, cams = model_coordinates(model, sigma)
    P = _points(lookup, item)
    d = P[1] - P[0]
    if np.linalg.norm(d) <= 1e-12 * max(np.abs(P).max(), 1.0):
        raise ControlError(f"{item.label}: its points 1 and 2 coincide and do not define a line")
    beta0 = math.atan2(d[1], d[0]) if math.hypot(d[0], d[1]) > 1e-12 * np.linalg.norm(d) else 0.0
    tau = math.atan2(d[2], d[0] * math.cos(beta0) + d[1] * math.sin(beta0))
    obs = Observations(lookup, sigma, cams)
    term = _repeat_terms("horizontal_line_single_rotation", item, obs.points(item.points, item), [("x", 0)],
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
    dirs, noise = [], []
    for item in items:
        _require(item, ("horizontal_line",), 2)
        d, e = line_fit(_points(lookup, item), item, sigma)
        dirs.append(d)
        noise.append(e)
    vertical = _pairwise_vertical(dirs, [i.name for i in items], noise, "the horizontal lines")
    obs = Observations(lookup, sigma, cams)
    terms = [_repeat_terms("horizontal_lines_level", item, obs.points(item.points, item), [("x", 0), ("x", 1)])
             for item in items]
    return _levelling_result("horizontal_lines", "22", items, obs, terms, vertical, up,
                             "omega and phi: the model is levelled (kappa, s, C stay free)")


# --------------------------------------------------------------------------- cases that determine nothing

def _nothing(case, equations, item, make_terms, sigma, model, determines):
    """A case without unknowns: the conditions only adjust (test) the model coordinates."""
    lookup, sigma, cams = model_coordinates(model, sigma)
    obs = Observations(lookup, sigma, cams)
    result, _ = _adjust(case, equations, [item], obs, make_terms(obs, lookup), [], np.zeros(0), determines, {},
                        lambda p: np.eye(3))
    return result


def inclined_plane(model, item, sigma=None):
    """An inclined (general) plane: determines none of the seven parameters.

    The same points lie on a plane in the model (relative orientation keeps
    shapes), so the plane's conditions, Eq. (37), only test the model: every
    point i >= 4 gives one, the redundancy is n - 3 and sigma0 says how flat
    the model's plane is.
    """
    _require(item, ("plane",), 4)

    def terms(obs, lookup):
        plane_fit(_points(lookup, item), item, obs.sigma)
        return [Term("general_plane", item, _pattern_blocks("general_plane", obs.points(item.points, item)))]
    return _nothing("inclined_plane", "37", item, terms, sigma, model,
                    "nothing: an inclined plane fixes none of the seven parameters")


def _pattern_blocks(name, idx):
    inst = conditions.instances(name, len(idx))
    return {b: ("points", idx[inst[:, k]]) for k, b in enumerate(conditions.point_blocks(name))}


def inclined_line(model, item, sigma=None):
    """An inclined (general) line: determines none of the seven parameters.

    Its conditions, Eq. (44)-(46) (two independent rows per point i >= 3),
    only test the straightness of the model's line: redundancy 2 (n - 2).
    """
    _require(item, ("line",), 3)

    def terms(obs, lookup):
        line_fit(_points(lookup, item), item, obs.sigma)
        return [Term("general_line", item, _pattern_blocks("general_line", obs.points(item.points, item)))]
    return _nothing("inclined_line", "44-46", item, terms, sigma, model,
                    "nothing: an inclined line fixes none of the seven parameters")


def known_angle(model, item, sigma=None):
    """A known angle alone: determines nothing (Eq. (1) is conformal; angles survive relative orientation).

    The cosine law, Eq. (47), tests the model's angle against the known value
    (redundancy 1).
    """
    _require(item, ("angle", "horizontal_angle", "vertical_angle"))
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


def _check_angle(P, item):
    a, b = P[1] - P[0], P[2] - P[0]
    na, nb = np.linalg.norm(a), np.linalg.norm(b)
    if na == 0 or nb == 0:
        raise ControlError(f"{item.label}: a side of the angle has zero length in the model")
    if np.linalg.norm(np.cross(a, b)) <= 1e-9 * na * nb:
        raise ControlError(f"{item.label}: the model angle is 0 or pi (collinear points): it defines no plane")


# --------------------------------------------------------------------------- Eq. (23)-(25): azimuth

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
    _require(item, ("horizontal_angle",))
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
    terms = [_repeat_terms("horizontal_plane_level", item, idx, [("x", 0), ("x", 1)])]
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


# --------------------------------------------------------------------------- shapes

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
        _require(item, ("sphere", "circle"))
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
        terms.append(Term("circle_plane", item, {**_pattern_blocks("circle_plane", idx),
                                                 "circle": ("vector", circle)}, chain=chain))
    return terms


# --------------------------------------------------------------------------- dispatch and truth

CASE_FUNCTIONS = {
    "one_known_distance": lambda m, items, **kw: scale_from_distances(m, items, **kw),
    "one_vertical_plane": lambda m, items, **kw: one_vertical_plane(m, items[0], **kw),
    "vertical_plane_parallel_to_XZ": lambda m, items, **kw: vertical_plane_parallel(m, items[0], "XZ", **kw),
    "vertical_plane_parallel_to_YZ": lambda m, items, **kw: vertical_plane_parallel(m, items[0], "YZ", **kw),
    "two_nonparallel_vertical_planes": lambda m, items, **kw: vertical_planes(m, items, **kw),
    "two_parallel_vertical_planes": lambda m, items, **kw: vertical_planes(m, items, **kw),
    "one_horizontal_plane": lambda m, items, **kw: horizontal_planes(m, items, **kw),
    "one_inclined_plane": lambda m, items, **kw: inclined_plane(m, items[0], **kw),
    "one_vertical_line": lambda m, items, **kw: vertical_lines(m, items, **kw),
    "two_vertical_lines": lambda m, items, **kw: vertical_lines(m, items, **kw),
    "one_horizontal_line": lambda m, items, **kw: one_horizontal_line(m, items[0], **kw),
    "two_nonparallel_horizontal_lines": lambda m, items, **kw: horizontal_lines(m, items, **kw),
    "two_parallel_horizontal_lines": lambda m, items, **kw: horizontal_lines(m, items, **kw),
    "one_inclined_line": lambda m, items, **kw: inclined_line(m, items[0], **kw),
    "known_angle": lambda m, items, **kw: known_angle(m, items[0], **kw),
    "known_horizontal_angle": lambda m, items, **kw: horizontal_planes(m, items, **kw),
    "known_vertical_angle": lambda m, items, **kw: one_vertical_plane(m, items[0], **kw),
    "horizontal_angle_side_along_Y_apex_origin":
        lambda m, items, **kw: horizontal_angle_azimuth(m, items[0], **kw),
    "known_shape_without_dimensions": lambda m, items, **kw: shapes(m, items, **kw),
    "known_shape_with_dimensions": lambda m, items, **kw: shapes(m, items, **kw),
    "known_circle_with_radius": lambda m, items, **kw: shapes(m, items, **kw),
}


def solve_case(name, model, **kwargs):
    """Run the paper's function for the named case (photolib.simulate.CASES) on ``model.items``."""
    if name not in CASE_FUNCTIONS:
        raise KeyError(f"unknown case {name!r}; known: {', '.join(CASE_FUNCTIONS)}")
    return CASE_FUNCTIONS[name](model, list(model.items), **kwargs)


def _nearest(estimate, candidates):
    """The candidate dict of angles nearest (wrapped) to the estimate."""
    def dist(c):
        return sum(_wrap(c[k] - estimate[k]) ** 2 for k in c if k in estimate)
    return min(candidates, key=dist)


def case_truth(result, model):
    """True values of a CaseResult's parameters, from the scene and the true Eq. (1) parameters.

    Independent of the estimation: object-space geometry (plane normals,
    line directions) of the true scene, mapped into the model frame by the
    true rotation (d_model = R^T d_object).  Where the control cannot decide
    a sign (see the module docstring) the truth is given on the estimate's
    branch.  Returns a dict with the keys of ``result.parameters``.
    """
    p, R = model.true_parameters, model.true_rotation
    items = [i for i in model.items if i.name in result.items]
    obj = model.scene.coordinates
    est = result.parameters
    if result.case in ("scale_from_distances", "shapes"):
        return {"s": p["s"]} if "s" in est else {}
    if result.case in ("vertical_planes", "horizontal_planes", "vertical_lines", "horizontal_lines"):
        return _nearest(est, [{"omega": p["omega"], "phi": p["phi"]},
                              {"omega": _wrap(p["omega"] + math.pi), "phi": -p["phi"]}])
    first = np.array([obj[k] for k in items[0].points], float) if items else None
    if result.case == "one_vertical_plane":
        n_obj = geometry.fit_plane(first).normal
        a, b = _trace_angles(R.T @ n_obj)
        return _nearest(est, [{"alpha": a, "beta": b}, {"alpha": -a, "beta": _wrap(b + math.pi)}])
    if result.case.startswith("vertical_plane_parallel_"):
        axis = result.constants["axis"]
        first_name = "omega" if axis == "XZ" else "phi"
        row = R[1] if axis == "XZ" else R[0]
        a, k = _parallel_angles(row, axis)
        return _nearest(est, [{first_name: a, "kappa": k}, {first_name: _wrap(a + math.pi), "kappa": -k}])
    if result.case == "one_horizontal_line":
        d = R.T @ (first[1] - first[0])
        b0 = result.constants["trace_azimuth"]
        return {"tau": math.atan2(d[2], d[0] * math.cos(b0) + d[1] * math.sin(b0))}
    if result.case == "horizontal_angle_azimuth":
        truth = {"omega": p["omega"], "phi": p["phi"], "kappa": p["kappa"]}
        if "Cx" in est:
            apex_model = model.true_model_points[items[0].points[0]]
            C = obj[items[0].points[0]] - result.constants["scale"] * R @ apex_model
            truth.update(Cx=C[0], Cy=C[1], Cz=C[2])
        return truth
    return {}
