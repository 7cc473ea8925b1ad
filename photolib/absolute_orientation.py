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
:func:`photolib.sequential.gauss_helmert`).

Undetermined parameters.  Before solving, the rank of the conditions'
Jacobian with respect to the seven parameters is measured at the initial
values (after adjusting the observations alone to satisfy the conditions
there), in the tangent parametrisation of photolib.determinability.  When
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
import itertools
import math

import numpy as np

from .control import ControlError, ControlItem
from .determinability import Determinability, analyse, build_conditions, rank_analysis
from .generated.sequential import absolute_control
from .geometry import umeyama_rotation
from .rotation import opk_from_matrix, rotation_kappa, rotation_opk, rotation_omega, rotation_phi
from .sequential import (AdjustmentError, Chain, Observations, _check_angle, _points, _solve_normal,
                         _weight_of_conditions, _wrap, assemble, circle_fit, gauss_helmert, independent_rows,
                         level_from_vertical, line_fit, model_coordinates, plane_fit, sphere_fit)
from .sequential_adjustment import cofactor_of_conditions

__all__ = ["PARAMETERS", "DEFAULTS", "PRIORITY", "OrientationResult", "absolute_orientation",
           "initial_orientation", "similarity_from_points", "validate_items"]

PARAMETERS = ("s", "omega", "phi", "kappa", "Cx", "Cy", "Cz")
DEFAULTS = {"s": 1.0, "omega": 0.0, "phi": 0.0, "kappa": 0.0, "Cx": 0.0, "Cy": 0.0, "Cz": 0.0}
PRIORITY = ("s", "Cx", "Cy", "Cz", "kappa", "phi", "omega")
MAX_STD = 0.1       # a direction known worse than this (rad, relative scale, control size) counts as free
RULE = ("undetermined parameters held at s = 1, omega = phi = kappa = 0, C = 0 (first feasible set in the "
        "order s, Cx, Cy, Cz, kappa, phi, omega); 'conditional' parameters are solved given the held ones")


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


# --------------------------------------------------------------------------- checks and initial values

def validate_items(lookup, items, sigma=None):
    """Geometric checks of each item in the model (ControlError naming the item)."""
    if not items:
        raise ControlError("absolute_orientation: needs at least one control item")
    for item in items:
        if not isinstance(item, ControlItem):
            raise ControlError(f"expected ControlItems, got {type(item).__name__}")
        P = _points(lookup, item)
        k = item.kind
        if k == "distance" and np.linalg.norm(P[1] - P[0]) <= 1e-12 * max(np.abs(P).max(), 1.0):
            raise ControlError(f"{item.label}: its two points coincide in the model (model distance 0)")
        if k in ("angle", "horizontal_angle", "vertical_angle"):
            _check_angle(P, item)
        if k in ("vertical_plane", "horizontal_plane", "plane", "vertical_angle", "horizontal_angle"):
            plane_fit(P, item, sigma)
        if k == "plane":
            a, b = P[1] - P[0], P[2] - P[0]
            if np.linalg.norm(np.cross(a, b)) <= 1e-9 * np.linalg.norm(a) * np.linalg.norm(b) + 1e-300:
                raise ControlError(f"{item.label}: its points 1, 2, 3 are collinear; Eq. (37) needs them to span "
                                   "the plane (reorder the points)")
        if k in ("vertical_line", "horizontal_line", "line"):
            line_fit(P, item, sigma)
            if np.linalg.norm(P[1] - P[0]) <= 1e-12 * max(np.abs(P).max(), 1.0):
                raise ControlError(f"{item.label}: its points 1 and 2 coincide and do not define the line")
        if k == "sphere":
            sphere_fit(P, item)
        if k == "circle":
            circle_fit(P, item, sigma)


def similarity_from_points(x, X):
    """Closed-form (s, R, C) with X = s R x + C from >= 3 non-collinear point pairs (SVD, Umeyama 1991).

    :func:`photolib.geometry.best_similarity` up to rounding: the rotation is
    taken as that of the inverse fit (X onto x), transposed -- the same
    rotation, from the same SVD as this function always used, so that its
    numbers do not change in the last digit.
    """
    x, X = np.asarray(x, float), np.asarray(X, float)
    inverse, trace, mX, mx = umeyama_rotation(X, x)
    R = np.ascontiguousarray(inverse.T)
    s = float(trace / np.sum((x - mx) ** 2))
    return s, R, mX - s * R @ mx


def _half_turn(angle):
    """The angle modulo pi nearest to 0 (for directions known up to sign)."""
    return (angle + math.pi / 2) % math.pi - math.pi / 2


def initial_orientation(lookup, items, up=None, sigma=None):
    """Initial (s, omega, phi, kappa, Cx, Cy, Cz) from the paper's closed forms (see the module)."""
    def pts(item):
        return _points(lookup, item)
    full = [(pts(i)[0], np.array(i.value, float)) for i in items
            if i.kind == "control_point" and all(c is not None for c in i.value)]
    ratios = [i.value / np.linalg.norm(pts(i)[1] - pts(i)[0]) for i in items if i.kind == "distance"]
    for i in items:
        if i.kind in ("sphere", "circle") and i.value is not None:
            radius = sphere_fit(pts(i), i)[1] if i.kind == "sphere" else circle_fit(pts(i), i, sigma)[1]
            ratios.append(i.value / radius)
    if len(full) >= 3:
        x, X = np.array([f[0] for f in full]), np.array([f[1] for f in full])
        if np.linalg.svd(x - x.mean(axis=0), compute_uv=False)[1] > 1e-9 * np.abs(x - x.mean(axis=0)).max():
            s, R, C = similarity_from_points(x, X)
            return np.array([s, *opk_from_matrix(R), *C])
    verticals, horizontals = [], []
    for i in items:
        if i.kind == "vertical_line":
            verticals.append(line_fit(pts(i), i)[0])
        elif i.kind in ("horizontal_plane", "horizontal_angle"):
            verticals.append(plane_fit(pts(i), i)[0])
        elif i.kind in ("vertical_plane", "vertical_angle"):
            horizontals.append(plane_fit(pts(i), i)[0])
        elif i.kind == "horizontal_line":
            horizontals.append(line_fit(pts(i), i)[0])
    up_vec = np.array([0.0, 0.0, 1.0]) if up is None else np.asarray(up, float)
    z = None
    if verticals:
        z = verticals[0]
    elif len(horizontals) >= 2:     # only clearly non-parallel ones (> ~6 degrees) define the vertical
        _, sv, Vt = np.linalg.svd(np.array(horizontals))
        z = Vt[2] if sv[1] > 0.1 * sv[0] else None
    if z is None and horizontals:           # one horizontal direction h: the vertical nearest to up, normal to h
        h = horizontals[0]
        z = up_vec - (up_vec @ h) * h
        if np.linalg.norm(z) < 1e-9:
            z = np.cross(h, [1.0, 0.0, 0.0]) if abs(h[0]) < 0.9 else np.cross(h, [0.0, 1.0, 0.0])
    omega, phi = level_from_vertical(up_vec if z is None else z, up)
    level = rotation_phi(phi) @ rotation_omega(omega)
    kappa = None
    for i in items:           # a directed side (Eq. (25) with its root chosen) first ...
        axis = (i.axis or "").upper()
        if i.kind == "horizontal_angle" and axis in ("X", "Y"):
            d = level @ (pts(i)[1] - pts(i)[0])
            kappa = _wrap(math.atan2(d[1], d[0]) - (math.pi / 2 if axis == "Y" else 0.0))
            break
    for i in items if kappa is None else ():   # ... then a plane parallel to XZ / YZ (kappa modulo pi)
        axis = (i.axis or "").upper()
        if i.kind == "vertical_plane" and axis in ("XZ", "YZ"):
            n = level @ plane_fit(pts(i), i)[0]
            kappa = _half_turn(math.atan2(n[1], n[0]) - (math.pi / 2 if axis == "XZ" else 0.0))
            break
    plan = [(pts(i)[0], np.array(i.value, dtype=object)) for i in items
            if i.kind == "control_point" and i.value[0] is not None and i.value[1] is not None]
    if kappa is None and len(plan) >= 2:
        dm = level @ (plan[1][0] - plan[0][0])
        dX = np.array(plan[1][1][:2], float) - np.array(plan[0][1][:2], float)
        kappa = _wrap(math.atan2(dm[1], dm[0]) - math.atan2(dX[1], dX[0]))
    R = rotation_kappa(kappa or 0.0) @ level
    if not ratios and len(full) >= 2:
        ratios = [np.linalg.norm(full[1][1] - full[0][1]) / np.linalg.norm(full[1][0] - full[0][0])]
    s = float(np.mean(ratios)) if ratios else 1.0
    C = np.zeros(3)
    for j in range(3):
        vals = [float(i.value[j]) - s * (R @ pts(i)[0])[j] for i in items
                if i.kind == "control_point" and i.value[j] is not None]
        C[j] = np.mean(vals) if vals else 0.0
    return np.array([s, *opk_from_matrix(R), *C])


# --------------------------------------------------------------------------- the solver

@dataclass
class _Problem:
    """The conditions of one orientation: terms, observations, kept rows, names for messages."""
    terms: list
    obs: Observations
    names: list
    context: str
    items: list
    rows: np.ndarray = None
    null_spaces: dict = field(default_factory=dict)     # memo of _euler_null_space
    analyses: dict = field(default_factory=dict)        # memo of determinability
    assembled: dict = field(default_factory=dict)       # memo of assemble
    weights: dict = field(default_factory=dict)         # memo of weight
    tolerance: float = 1e-12                             # of gauss_helmert: looser when only starting a bundle

    def assemble(self, x, v=None):
        """(F, A, B, items) at x and l + v; memoized (the solver's steps ask again at one solution)."""
        key = (x.tobytes(), None if v is None else v.tobytes(), None if self.rows is None else self.rows.tobytes())
        if key not in self.assembled:
            self.assembled[key] = assemble(self.terms, x, self.obs.values + (0.0 if v is None else v), self.rows)
        return self.assembled[key]

    def weight(self, x, v):
        """(F, A, B, (A Q A^T)^-1) at x and l + v (memoized with :meth:`assemble`)."""
        key = (x.tobytes(), v.tobytes(), None if self.rows is None else self.rows.tobytes())
        if key not in self.weights:
            F, A, B, items = self.assemble(x, v)
            self.weights[key] = _weight_of_conditions(cofactor_of_conditions(A, self.obs.variances), items,
                                                      self.context)
        return self.assemble(x, v)[:3] + (self.weights[key],)

    def solve(self, x0, **kwargs):
        return gauss_helmert(self.terms, x0, self.obs, names=self.names, context=self.context,
                             rows=self.rows, rotation=(1, 2, 3), assemble_at=self.assemble,
                             tolerance=self.tolerance, **kwargs)

    def object_coordinates(self, x, v):
        """Eq. (1) of the adjusted model coordinates: (object points, camera stations)."""
        adjusted = self.obs.values + v
        R = rotation_opk(*x[1:4])
        X = {pid: x[0] * R @ adjusted[self.obs.point(pid, None)] + x[4:7] for pid in self.obs.point_ids}
        cams = self.obs.camera_ids
        return {p: c for p, c in X.items() if p not in cams}, {p: c for p, c in X.items() if p in cams}

    def determinability(self, x, v, statistical=True):
        """The tangent analysis (photolib.determinability) at x and the adjusted coordinates l + v.

        With a known model sigma and ``statistical``, directions known worse
        than MAX_STD count as free.  Memoized: the solver asks again at the same (x, v).
        """
        sigma = None if self.obs.sigma is None or not statistical else x[0] * self.obs.sigma
        key = (x.tobytes(), v.tobytes(), sigma)
        if key not in self.analyses:
            points, cams = self.object_coordinates(x, v)
            self.analyses[key] = analyse(self.items, points, cams, sigma=sigma, max_std=MAX_STD)
        return self.analyses[key]


def _euler_null_space(problem, x, v, centred=False, statistical=True):
    """Rank, null space (7, k) in scaled units, and the unit scales of Eq. (1)'s parameters.

    The rank comes from the tangent analysis about the control's centroid
    (photolib.determinability), at parameters x and adjusted observations
    l + v that satisfy the conditions (elsewhere the scale column is
    proportional to the misclosure and looks informative); ``statistical``
    counts directions known worse than MAX_STD as free (with a known sigma).
    The null space in Eq. (1)'s parameters is then the 7 - rank weakest
    directions of their whitened Jacobian; ``centred`` refers C to the
    control's centroid x_c instead of the model origin (X = s R (x - x_c) + C'),
    so that a free rotation or scale does not drag a translation along.
    Scaled units: ds / s, radians, translations in units of the control's size.
    Memoized per problem: the solver asks again at the same (x, v).
    """
    key = (x.tobytes(), v.tobytes(), centred, statistical, None if problem.rows is None else problem.rows.tobytes())
    if key not in problem.null_spaces:
        problem.null_spaces[key] = _measure_null_space(problem, x, v, centred, statistical)
    return problem.null_spaces[key]


def _measure_null_space(problem, x, v, centred, statistical):
    """:func:`_euler_null_space` without the memo."""
    rank = problem.determinability(x, v, statistical).rank
    F, A, B, _ = problem.assemble(x, v)
    obs = problem.obs
    model = np.array([obs.values[obs.point(pid, None)] for pid in obs.point_ids])
    L = float(np.sqrt(np.mean(np.sum((model - model.mean(axis=0)) ** 2, axis=1)))) * x[0] if len(model) else 1.0
    L = L if L > 0 else 1.0
    if centred and len(model):
        J = absolute_control(x[:7], model.mean(axis=0), np.zeros(3))[1]["orientation"]
        B = B.copy()
        B[:, :4] -= B[:, 4:7] @ J[:, :4]
    scale = np.array([x[0], 1.0, 1.0, 1.0, L, L, L])
    _, _, null, _ = rank_analysis(A, B, obs.variances, scale, reference=L, rank=rank)
    return rank, null, scale


def _undetermined(problem, adj, held, statistical=True, seed=7):
    """(7,) bool: parameters NOT fixed by the data, tested over the solution set.

    A parameter is determined when it is orthogonal to the null space at the
    solution AND at a second solution, found by re-solving with the held
    parameters moved slightly off their defaults (another point of the same
    solution set), where it must also keep its value.  The second point
    guards against special points of the solution set (e.g. phi held at 0,
    where kappa looks determined to first order for a plane parallel to XZ).
    """
    x = adj.parameters
    rank, null, scale = _euler_null_space(problem, x, adj.residuals, statistical=statistical)
    free = np.sum(null ** 2, axis=1) > 1e-9 if rank < 7 else np.zeros(7, bool)
    if not held:
        return free
    rng = np.random.default_rng(seed)
    moved_start = x.copy()
    for p in held:
        j = PARAMETERS.index(p)
        moved_start[j] += scale[j] * rng.uniform(0.02, 0.05) * rng.choice([-1.0, 1.0])
    try:
        second = problem.solve(_predicted(problem, adj, moved_start), solve=adj.solved)
    except AdjustmentError:
        return free
    other = second.parameters
    _, null2, _ = _euler_null_space(problem, other, second.residuals, statistical=statistical)
    diff = other[:7] - x[:7]
    diff[1:4] = [_wrap(d) for d in diff[1:4]]
    moved = np.abs(diff) > 1e-7 * (1.0 + np.abs(x[:7]))
    free2 = np.sum(null2 ** 2, axis=1) > 1e-9 if null2.shape[1] else np.zeros(7, bool)
    return free | free2 | moved


def _predicted(problem, adj, moved):
    """``moved`` with the solved parameters carried along to first order (dx = -N_ss^-1 N_sh dh), a closer start."""
    F, A, B, Mi = problem.weight(adj.parameters, adj.residuals)
    s, h = np.flatnonzero(adj.solved), np.flatnonzero(~adj.solved)
    N = B.T @ Mi @ B
    out = moved.copy()
    try:
        out[s] -= np.linalg.solve(N[np.ix_(s, s)], N[np.ix_(s, h)] @ (moved[h] - adj.parameters[h]))
    except np.linalg.LinAlgError:
        return moved
    return out if np.isfinite(out).all() else moved


def _gain_if_freed(problem, adj, k):
    """First-order decrease of v^T P v available by freeing the held parameters (0 when holding is harmless).

    At the held solution the Lagrange multipliers k = -(A Q A^T)^-1 w give
    the gradient g = B^T k of the fit with respect to all parameters; the
    gain is g^T N^+ g over the determinable directions.
    """
    x, v = adj.parameters, adj.residuals
    F, A, B, Mi = problem.weight(x, v)
    g = B.T @ (-Mi @ (F - A @ v))
    dx, _, _ = _solve_normal(B.T @ Mi @ B, g, k, problem.names, problem.context)
    return float(g @ dx)


def _candidates(null, x0, k):
    """Held sets of k parameters, best first: the remaining ones must be determinable.

    Sets whose parameters the initial values already put at their defaults
    come first, then the order of PRIORITY.
    """
    at_default = {p for j, p in enumerate(PARAMETERS) if abs(x0[j] - DEFAULTS[p]) < 1e-15}
    order = {p: j for j, p in enumerate(PRIORITY)}
    out = []
    for H in itertools.combinations(PRIORITY, k):
        rows = [PARAMETERS.index(p) for p in H]
        if np.linalg.svd(null[rows], compute_uv=False).min() > 1e-6:
            out.append(H)
    return sorted(out, key=lambda H: (-len(at_default & set(H)), [order[p] for p in H]))


def _up_side(x, up):
    """r3 . up: positive when the model's up side stays up."""
    R = rotation_opk(x[1], x[2], x[3])
    return R[2] @ (np.array([0.0, 0.0, 1.0]) if up is None else np.asarray(up, float))


def _solve_held(problem, x0, k, null, up, reference_vpv=None):
    """(adjustment, held set): k parameters held at their defaults, the others solved.

    The first candidate set (see :func:`_candidates`) whose solution fits as
    well as the unconstrained problem (no gain by freeing the held ones) and
    keeps the model's up side up (and a positive scale); None when none does.
    """
    for H in _candidates(null, x0, k)[:16]:
        start = x0.copy()
        for p in H:
            start[PARAMETERS.index(p)] = DEFAULTS[p]
        solve = np.ones(len(x0), bool)
        solve[[PARAMETERS.index(p) for p in H]] = False
        try:
            adj = problem.solve(start, solve=solve)
            gain = _gain_if_freed(problem, adj, k)
        except AdjustmentError:
            continue
        allowed = 1e-8 * max(adj.vpv, 1.0) + (25.0 if problem.obs.sigma is not None else 0.0)
        fits = reference_vpv is None or adj.vpv <= reference_vpv + 25.0
        if gain <= allowed and fits and adj.parameters[0] > 0 and _up_side(adj.parameters, up) * _up_side(x0, up) > 0:
            return adj, H
    return None


def _solve(problem, x0, v, up, notes, at=None):
    """(adjustment, held set, rank, statistical) from initial values x0; ranks measured at ``at`` (default x0).

    First the numerically free directions are held (exact symmetries of the
    control: holding them cannot change the fit).  With a known sigma,
    directions that are determined but known worse than MAX_STD are held
    too, if a held set fits as well as leaving them free (v^T P v larger by
    at most 25); otherwise they are solved and said to be weakly determined.
    """
    at = x0 if at is None else at
    rank, null, _ = _euler_null_space(problem, at, v, centred=True, statistical=False)
    reference, held = None, ()
    try:
        if rank == 7:
            reference = problem.solve(x0)
        else:
            found = _solve_held(problem, x0, 7 - rank, null, up)
            reference, held = found if found is not None else (None, ())
    except AdjustmentError:
        reference = None
    if problem.obs.sigma is not None:
        weak_rank, weak_null, _ = _euler_null_space(problem, at, v, centred=True, statistical=True)
        if weak_rank < rank:
            found = _solve_held(problem, x0, 7 - weak_rank, weak_null, up,
                                reference_vpv=None if reference is None else reference.vpv)
            if found is not None:
                return found[0], found[1], weak_rank, True
            if reference is not None:
                notes.append(f"{rank - weak_rank} direction(s) are only weakly determined (standard deviation "
                             f"above {MAX_STD}) and holding them would not fit the data: they were solved; see the "
                             "standard deviations")
                return reference, held, rank, False
    if reference is not None:
        return reference, held, rank, problem.obs.sigma is not None
    notes.append("no held set fitted as well as the free problem: the undetermined directions keep their "
                 "initial values (minimum-norm corrections)")
    try:
        return problem.solve(x0, nullity=7 - rank), (), rank, False
    except AdjustmentError as exc:
        raise AdjustmentError(f"{problem.context}: {7 - rank} direction(s) are not determined and no "
                              f"choice of held parameters fits the data ({exc})") from None


def _dependent_rows_note(problem, x0):
    """Drop conditions that repeat others (e.g. a deck plane and a deck edge both give Z4 - Z1 = 0)."""
    F, A, B, items = problem.assemble(x0)
    keep = independent_rows(A, problem.obs.variances)
    if keep.all():
        return None
    problem.rows = keep
    dropped = list(dict.fromkeys(items[r].name for r in np.flatnonzero(~keep)))
    return (f"{int((~keep).sum())} condition(s) of {', '.join(repr(n) for n in dropped)} repeat conditions of "
            "earlier items and were left out")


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
        since the bundle refines them (photolib.initial_values).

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
    problem = _Problem(terms, obs, list(PARAMETERS) + shape_names,
                       f"absolute orientation with {', '.join(repr(i.name) for i in items)}", items,
                       tolerance=tolerance)
    x0 = np.concatenate([x7, shape_values])
    notes = [n for n in [_dependent_rows_note(problem, x0)] if n]
    shapes_only = np.arange(len(x0)) >= 7     # first adjust the observations alone, at the initial values
    pre = problem.solve(x0, solve=shapes_only)
    x0 = pre.parameters
    adj, held, rank, statistical = _solve(problem, x0, pre.residuals, up, notes)
    if _euler_null_space(problem, adj.parameters, adj.residuals, statistical=statistical)[0] != rank:
        adj, held, rank, statistical = _solve(problem, x0, adj.residuals, up, notes, at=adj.parameters)
    wrong = _sides_against_axis(items, lookup, adj.parameters)
    if wrong:                 # X2 - X1 = 0 holds for kappa and kappa + pi: take the root with the side along +axis
        flipped = adj.parameters.copy()
        flipped[3] = _wrap(flipped[3] + math.pi)
        flipped[4:7] = _translation_for(items, lookup, flipped)
        adj = problem.solve(flipped, solve=adj.solved)
        if _sides_against_axis(items, lookup, adj.parameters):
            raise ControlError(f"{', '.join(i.label for i in wrong)}: the sides cannot all point along +X/+Y "
                               "(conflicting directions)")
        notes.append("kappa turned by pi so that the directed side(s) point along +X/+Y")
    if _kappa_modulo_pi(items):
        notes.append("kappa is fixed only modulo pi: a plane parallel to XZ or YZ has no sense; of the two "
                     "solutions the one nearer kappa = 0 is reported (a directed side along X or Y, or two "
                     "control points known in plan, would decide)")
    x = adj.parameters
    if x[0] <= 0:
        raise AdjustmentError(f"{problem.context}: the adjustment ended at a negative scale (a reflection); "
                              "check the control for blunders")
    _check_vertical_plane_pairs(items, lookup, x)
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


def _kappa_modulo_pi(items):
    """True when only undirected azimuth control (planes parallel to XZ / YZ) fixes kappa."""
    planes = any(i.kind == "vertical_plane" and (i.axis or "").upper() in ("XZ", "YZ") for i in items)
    sides = any(i.kind == "horizontal_angle" and (i.axis or "").upper() in ("X", "Y") for i in items)
    plan = sum(1 for i in items if i.kind == "control_point" and i.value[0] is not None and i.value[1] is not None)
    return planes and not sides and plan < 2


def _sides_against_axis(items, lookup, x):
    """Horizontal angles whose side apex -> point 2 points along -axis at parameters x."""
    R = rotation_opk(*x[1:4])
    wrong = []
    for item in items:
        axis = (item.axis or "").upper()
        if item.kind == "horizontal_angle" and axis in ("X", "Y"):
            P = _points(lookup, item)
            if (x[0] * R @ (P[1] - P[0]))["XY".index(axis)] < 0:
                wrong.append(item)
    return wrong


def _translation_for(items, lookup, x):
    """C from the control points' known coordinates at s, R of x (unchanged where none is known)."""
    R, C = rotation_opk(*x[1:4]), x[4:7].copy()
    for j in range(3):
        vals = [float(i.value[j]) - x[0] * (R @ _points(lookup, i)[0])[j] for i in items
                if i.kind == "control_point" and i.value[j] is not None]
        if vals:
            C[j] = np.mean(vals)
    return C


def _check_vertical_plane_pairs(items, lookup, x):
    """Eq. (33) needs a vertical plane's points 1 and 2 apart in plan at the solution."""
    R = rotation_opk(*x[1:4])
    for item in items:
        if item.kind in ("vertical_plane", "vertical_angle") and not item.axis:
            P = _points(lookup, item)[:2] @ R.T
            if np.linalg.norm(P[1, :2] - P[0, :2]) <= 1e-6 * np.linalg.norm(P[1] - P[0]):
                raise ControlError(f"{item.label}: its points 1 and 2 lie on one vertical; Eq. (33) needs them "
                                   "apart in plan (reorder the points)")
