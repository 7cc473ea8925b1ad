"""Absolute orientation from any mix of relative and absolute control: one least squares over Eq. (1).

:func:`absolute_orientation` estimates the seven parameters of

    X = s R x + C,   R = R_kappa R_phi R_omega,                      Eq. (1)

from control items of every kind: known distances (Eq. (27), (30), (32)),
points on vertical / horizontal / inclined planes (Eq. (33), (35), (37);
a vertical plane parallel to XZ or YZ adds Y_i - Y_1 = 0 or X_i - X_1 = 0,
a row of Eq. (39)), on vertical / horizontal / inclined lines (Eq. (39),
(41)-(42), (44)-(46)), known angles (Eq. (47), horizontal and vertical ones
with their plane; a side along X or Y), spheres and circles with or
without a known radius (Eq. (50), (53)-(54), their centre and radius as
extra parameters), and full or partial control points (Eq. (1) itself,
one row per known coordinate), each with its standard deviation.

Every condition is written in object space on the transformed model points
X = s R x + C and chained through the generated Eq. (1) ``absolute_control``
Jacobians; model coordinates are the observations (Gauss-Helmert, see
:func:`photolib.leastsquares.dense.gauss_helmert`).

Undetermined parameters.  Before solving, the rank of the conditions'
Jacobian with respect to the seven parameters is measured at the initial
values (after adjusting the observations alone to satisfy the conditions
there), in the tangent parametrisation of photolib.sequential.determinability.  When
it is k short of 7, k parameters are HELD at their default values,
``DEFAULTS`` (s = 1, omega = phi = kappa = 0, Cx = Cy = Cz = 0), and the
others are solved given them.  The held set is the first, in the order of
``PRIORITY`` (s, Cx, Cy, Cz, kappa, phi, omega) and preferring parameters
the initial values already put at their default, that (a) makes the
remaining parameters determinable and (b) fits the data as well as the
free problem: holding a parameter must not change the fit, only pick one
of the equally good solutions.  The result marks each parameter
'determined' (fixed by the data alone, tested at two points of the
solution set), 'held' (at its default, not determined) or 'conditional'
(solved, but its value depends on the held ones); ``result.determinability``
describes the free directions in words.

With a known model sigma, a direction that is determined but known worse
than ``MAX_STD`` = 0.1 (rad; relative scale; translations in units of the
control's size) is treated as undetermined too when holding it fits as well
(v^T P v larger by at most 25): two vertical planes parallel within the
noise do not level the model.  Otherwise it is solved and a note says it is
weakly determined.

Initial values come from the paper's closed forms: the vertical from
vertical lines, horizontal planes or angles, or from two non-parallel
vertical planes / horizontal lines (Eq. (15)-(22)); the azimuth from a side
along X or Y (Eq. (23)-(25)) or a plane parallel to XZ / YZ (Eq. (13)); the
scale from distances (Eq. (2)) or known radii; three or more full control
points give the closed-form similarity (SVD, Umeyama).

Senses the conditions cannot tell: the vertical is found up to its sense
(the ``up`` model vector, default +z, stays up); a plane parallel to XZ or
YZ fixes kappa only modulo pi (the solution nearer kappa = 0 is reported,
with a note); a side along X or Y (X2 - X1 = 0) holds for kappa and
kappa + pi, and the root with the side pointing along +X / +Y is taken.
"""
from dataclasses import dataclass, field
import math

import numpy as np

from ..leastsquares.dense import Chain, Observations
from ..leastsquares.errors import AdjustmentError
from ..model.control import ControlError, ControlItem
from ..model.geometry import PARAMETERS
from ..model.rotation import rotation_opk
from .closed_forms import model_coordinates, _wrap
from .determinability import Determinability
from .holding import (DEFAULTS, RULE, Problem, dependent_rows_note, euler_null_space, _solve,
                      _undetermined)
from .object_terms import build_conditions
from .starts import (check_vertical_plane_pairs, initial_orientation, kappa_modulo_pi, sides_against_axis,
                     translation_for, validate_items)

__all__ = ["OrientationResult", "absolute_orientation"]


@dataclass
class OrientationResult:
    """The general absolute orientation.

    parameters     all seven (s, omega, phi, kappa, Cx, Cy, Cz); see ``status`` before using one
    status         name -> 'determined' | 'held' | 'conditional' | 'free' (no held set fitted:
                   the value comes from the initial values, not determined)
    std            name -> standard deviation (nan for held; conditional on the held values otherwise)
    covariance     (7, 7), zero rows/columns for held parameters
    held           name -> the default value it is held at
    determinability  the free directions in words at the solution (tangent analysis)
    residuals      model-coordinate residuals by point id (3,), observed-value residuals by label
    shape_parameters  item name -> its sphere / circle parameters
    """
    parameters: dict
    status: dict
    std: dict
    covariance: np.ndarray
    held: dict
    determinability: Determinability
    redundancy: int
    sigma0: float
    std_basis: str
    residuals: dict
    iterations: int
    conditions: int
    initial: dict
    shape_parameters: dict = field(default_factory=dict)
    rule: str = RULE
    notes: list = field(default_factory=list)
    items: tuple = ()

    @property
    def determined(self):
        """Names of the parameters the control fixes on its own."""
        return [p for p in PARAMETERS if self.status[p] == "determined"]

    @property
    def rotation(self):
        p = self.parameters
        return rotation_opk(p["omega"], p["phi"], p["kappa"])

    @property
    def scale(self):
        return self.parameters["s"]

    @property
    def translation(self):
        return np.array([self.parameters[c] for c in ("Cx", "Cy", "Cz")])

    def transform(self, coordinates):
        """Eq. (1) X = s R x + C of model coordinates: an array (..., 3) or a dict id -> xyz."""
        if isinstance(coordinates, dict):
            return {k: self.transform(v) for k, v in coordinates.items()}
        x = np.asarray(coordinates, dtype=float)
        return self.scale * x @ self.rotation.T + self.translation

    def summary(self):
        lines = [f"absolute orientation, Eq. (1), from {len(self.items)} control items: {', '.join(self.items)}"]
        for p in PARAMETERS:
            v, st = self.parameters[p], self.status[p]
            tail = ("HELD at its default: NOT determined" if st == "held" else
                    "NOT determined (initial value kept)" if st == "free" else
                    f"+- {self.std[p]:.3e}" + ("  (conditional on the held parameters)" if st == "conditional" else ""))
            lines.append(f"  {p:>6} = {v: .9f}  {tail}")
        s0 = "n/a" if not np.isfinite(self.sigma0) else f"{self.sigma0:.3f}"
        lines.append(f"  conditions {self.conditions}, redundancy {self.redundancy}, sigma0 {s0} "
                     f"(std {self.std_basis}), iterations {self.iterations}")
        lines.append(f"  determinability: {self.determinability.summary()}")
        if self.held:
            lines.append(f"  rule: {self.rule}")
        lines += [f"  note: {n}" for n in self.notes]
        return "\n".join(lines)


def absolute_orientation(model, items, sigma=None, up=None, tolerance=1e-12):
    """One least-squares absolute orientation over (s, omega, phi, kappa, Cx, Cy, Cz) from any control.

    Parameters
    ----------
    model : StereoModel or dict id -> (x, y, z)
        Model coordinates of points and camera stations (the observations).
    items : list of ControlItem
        Relative control of any kind and full or partial control points.
    sigma : float, optional
        Standard deviation of each model coordinate (default: the model's
        sigma; None or 0: unit weights and a posteriori standard deviations).
    up : (3,), optional
        A model vector on the upper side (default the model +z axis); decides
        the sense of the vertical where the control cannot.
    tolerance : float, optional
        Convergence of the Gauss-Helmert iterations (corrections and
        residual changes); the bundle's approximations use a looser one,
        since the bundle refines them (photolib.simultaneous.initial_values).

    Returns
    -------
    OrientationResult
        See its docstring; undetermined parameters are held at ``DEFAULTS``
        and marked so (module docstring).
    """
    items = [items] if isinstance(items, ControlItem) else list(items)
    lookup, sigma, cams = model_coordinates(model, sigma)
    validate_items(lookup, items, sigma)
    x7 = initial_orientation(lookup, items, up, sigma)
    obs = Observations(lookup, sigma, cams)

    def object_xyz(ids):          # Eq. (1) at the initial values: start of the shape parameters
        return np.array([x7[0] * rotation_opk(*x7[1:4]) @ np.asarray(lookup[p], float) + x7[4:7] for p in ids])
    terms, shape_names, shape_values = build_conditions(items, obs, Chain.full(0), object_xyz)
    problem = Problem(terms, obs, list(PARAMETERS) + shape_names,
                       f"absolute orientation with {', '.join(repr(i.name) for i in items)}", items,
                       tolerance=tolerance)
    x0 = np.concatenate([x7, shape_values])
    notes = [n for n in [dependent_rows_note(problem, x0)] if n]
    shapes_only = np.arange(len(x0)) >= 7     # first adjust the observations alone, at the initial values
    pre = problem.solve(x0, solve=shapes_only)
    x0 = pre.parameters
    adj, held, rank, statistical = _solve(problem, x0, pre.residuals, up, notes)
    if euler_null_space(problem, adj.parameters, adj.residuals, statistical=statistical)[0] != rank:
        adj, held, rank, statistical = _solve(problem, x0, adj.residuals, up, notes, at=adj.parameters)
    wrong = sides_against_axis(items, lookup, adj.parameters)
    if wrong:                 # X2 - X1 = 0 holds for kappa and kappa + pi: take the root with the side along +axis
        flipped = adj.parameters.copy()
        flipped[3] = _wrap(flipped[3] + math.pi)
        flipped[4:7] = translation_for(items, lookup, flipped)
        adj = problem.solve(flipped, solve=adj.solved)
        if sides_against_axis(items, lookup, adj.parameters):
            raise ControlError(f"{', '.join(i.label for i in wrong)}: the sides cannot all point along +X/+Y "
                               "(conflicting directions)")
        notes.append("kappa turned by pi so that the directed side(s) point along +X/+Y")
    if kappa_modulo_pi(items):
        notes.append("kappa is fixed only modulo pi: a plane parallel to XZ or YZ has no sense; of the two "
                     "solutions the one nearer kappa = 0 is reported (a directed side along X or Y, or two "
                     "control points known in plan, would decide)")
    x = adj.parameters
    if x[0] <= 0:
        raise AdjustmentError(f"{problem.context}: the adjustment ended at a negative scale (a reflection); "
                              "check the control for blunders")
    check_vertical_plane_pairs(items, lookup, x)
    if abs(abs(x[2]) - math.pi / 2) < 1e-3:
        R = rotation_opk(*x[1:4])
        notes.append("phi = +-90 degrees: omega and kappa are not separately defined there (only omega -+ kappa); "
                     "the solution was stepped as R <- R(dtheta) R0 and is given as R = "
                     + np.array2string(R, precision=9, separator=", ").replace("\n", ""))
    a_priori = sigma is not None
    factor = 1.0 if a_priori else (adj.sigma0 if adj.redundancy > 0 else float("nan"))
    free = _undetermined(problem, adj, held, statistical)
    undetermined = "conditional" if held or not free.any() else "free"
    status = {p: "held" if p in held else undetermined if free[j] else "determined"
              for j, p in enumerate(PARAMETERS)}
    std = {p: (float("nan") if status[p] == "held" else float(math.sqrt(max(adj.covariance[j, j], 0.0)) * factor))
           for j, p in enumerate(PARAMETERS)}
    det = problem.determinability(x, adj.residuals)
    shapes = {}
    for j, nm in enumerate(shape_names):
        item_name, label = nm.rsplit(".", 1)
        shapes.setdefault(item_name, {})[label] = float(x[7 + j])
    return OrientationResult(
        parameters={p: float(x[j]) for j, p in enumerate(PARAMETERS)}, status=status, std=std,
        covariance=adj.covariance[:7, :7] * factor ** 2, held={p: DEFAULTS[p] for p in held},
        determinability=det, redundancy=adj.redundancy, sigma0=adj.sigma0,
        std_basis="a priori" if a_priori else "a posteriori", residuals=obs.residuals(adj.residuals),
        iterations=adj.iterations, conditions=adj.conditions,
        initial={p: float(x7[j]) for j, p in enumerate(PARAMETERS)}, shape_parameters=shapes,
        notes=notes, items=tuple(i.name for i in items))
