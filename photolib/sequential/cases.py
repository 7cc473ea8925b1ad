"""The sequential system: absolute orientation from relative control, case by case, Eq. (1)-(25).

A relatively oriented stereo model has arbitrary scale, attitude and
position.  Each function of the table is one case of the paper; it solves for the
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
(:func:`photolib.leastsquares.dense.gauss_helmert`).  The unique case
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
import math

import numpy as np

from ..model import geometry
from ..simulation.stereo import case_scene
from .closed_forms import parallel_angles, trace_angles, _wrap
from .lines_angles_shapes import (horizontal_angle_azimuth, horizontal_lines, inclined_line, known_angle,
                                  one_horizontal_line, shapes, vertical_lines)
from .planes import (horizontal_planes, inclined_plane, one_vertical_plane, scale_from_distances,
                     vertical_plane_parallel, vertical_planes)

__all__ = ["CASE_FUNCTIONS", "solve_case", "case_truth", "redundancy_curves"]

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
    """Run the paper's function for the named case (photolib.simulation.stereo.CASES) on ``model.items``."""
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
        a, b = trace_angles(R.T @ n_obj)
        return _nearest(est, [{"alpha": a, "beta": b}, {"alpha": -a, "beta": _wrap(b + math.pi)}])
    if result.case.startswith("vertical_plane_parallel_"):
        axis = result.constants["axis"]
        first_name = "omega" if axis == "XZ" else "phi"
        row = R[1] if axis == "XZ" else R[0]
        a, k = parallel_angles(row, axis)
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


def redundancy_curves(cases, n_points, seed=0):
    """{case: [(points per item, conditions, unknowns, redundancy), ...]} running each sequential case.

    ``n_points`` are the requested points per item (photolib.simulation.stereo.case_scene);
    an item never has fewer than its minimum, so repeated counts are dropped.
    """
    out = {}
    for case in cases:
        rows = []
        for n in n_points:
            model = case_scene(case, seed, n_points=n)
            result = solve_case(case, model)
            used = len(model.items[0].points)          # at least the item's minimum
            if rows and rows[-1][0] == used:
                continue
            rows.append((used, result.conditions, len(result.parameters) + sum(
                len(v) for v in result.shape_parameters.values()), result.redundancy))
        out[case] = rows
    return out
