"""Parameters the control leaves undetermined and the held set that fits as well: the null space of
the seven parameters at the solution and the search over held sets (first feasible set in PRIORITY)."""
from dataclasses import dataclass, field
import itertools

import numpy as np

from ..leastsquares.dense import (Assembly, Observations, cofactor_of_conditions, condition_blocks, gauss_helmert,
                            weight_of_conditions)
from ..leastsquares.errors import AdjustmentError
from ..leastsquares.linalg import independent_rows, minimum_norm_solve
from ..generated.sequential import absolute_control
from ..model.geometry import PARAMETERS
from ..model.rotation import rotation_opk
from .closed_forms import _wrap
from .determinability import analyse, rank_analysis

__all__ = ["DEFAULTS", "PRIORITY"]

DEFAULTS = {"s": 1.0, "omega": 0.0, "phi": 0.0, "kappa": 0.0, "Cx": 0.0, "Cy": 0.0, "Cz": 0.0}
PRIORITY = ("s", "Cx", "Cy", "Cz", "kappa", "phi", "omega")
MAX_STD = 0.1       # a direction known worse than this (rad, relative scale, control size) counts as free
BLOCKWISE_ROWS = 200    # more conditions than this are tested for repeats block by block
RULE = ("undetermined parameters held at s = 1, omega = phi = kappa = 0, C = 0 (first feasible set in the "
        "order s, Cx, Cy, Cz, kappa, phi, omega); 'conditional' parameters are solved given the held ones")


@dataclass
class Problem:
    """The conditions of one orientation: terms, observations, kept rows, names for messages."""
    terms: list
    obs: Observations
    names: list
    context: str
    items: list
    rows: np.ndarray = None
    null_spaces: dict = field(default_factory=dict)     # memo of euler_null_space
    analyses: dict = field(default_factory=dict)        # memo of determinability
    assembled: dict = field(default_factory=dict)       # memo of assemble
    weights: dict = field(default_factory=dict)         # memo of weight
    tolerance: float = 1e-12                             # of gauss_helmert: looser when only starting a bundle
    assembly: Assembly = None                            # the terms' bookkeeping, built at the first assemble

    def assemble(self, x, v=None):
        """(F, A, B, items) at x and l + v; memoized (the solver's steps ask again at one solution)."""
        key = (x.tobytes(), None if v is None else v.tobytes(), None if self.rows is None else self.rows.tobytes())
        if key not in self.assembled:
            self.assembly = self.assembly or Assembly(self.terms)
            self.assembled[key] = self.assembly.at(x, self.obs.values + (0.0 if v is None else v), self.rows)
        return self.assembled[key]

    def weight(self, x, v):
        """(F, A, B, (A Q A^T)^-1) at x and l + v (memoized with :meth:`assemble`)."""
        key = (x.tobytes(), v.tobytes(), None if self.rows is None else self.rows.tobytes())
        if key not in self.weights:
            F, A, B, items = self.assemble(x, v)
            self.weights[key] = weight_of_conditions(cofactor_of_conditions(A, self.obs.variances), items,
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
        """The tangent analysis (photolib.sequential.determinability) at x and the adjusted coordinates l + v.

        With a known model sigma and ``statistical``, directions known worse
        than MAX_STD count as free.  Memoized: the solver asks again at the same (x, v).
        """
        sigma = None if self.obs.sigma is None or not statistical else x[0] * self.obs.sigma
        key = (x.tobytes(), v.tobytes(), sigma)
        if key not in self.analyses:
            points, cams = self.object_coordinates(x, v)
            self.analyses[key] = analyse(self.items, points, cams, sigma=sigma, max_std=MAX_STD)
        return self.analyses[key]


def euler_null_space(problem, x, v, centred=False, statistical=True):
    """Rank, null space (7, k) in scaled units, and the unit scales of Eq. (1)'s parameters.

    The rank comes from the tangent analysis about the control's centroid
    (photolib.sequential.determinability), at parameters x and adjusted observations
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
    """:func:`euler_null_space` without the memo."""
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
    rank, null, scale = euler_null_space(problem, x, adj.residuals, statistical=statistical)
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
    _, null2, _ = euler_null_space(problem, other, second.residuals, statistical=statistical)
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
    dx, _, _ = minimum_norm_solve(B.T @ Mi @ B, g, k, problem.names, problem.context)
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
    rank, null, _ = euler_null_space(problem, at, v, centred=True, statistical=False)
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
        weak_rank, weak_null, _ = euler_null_space(problem, at, v, centred=True, statistical=True)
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


def independent_conditions(A, variances):
    """photolib.leastsquares.linalg.independent_rows, block by block of the conditions linked by shared observations.

    Conditions that share no observation cannot repeat one another (their
    rows of A Q^(1/2) are orthogonal), so each block of linked conditions
    is tested in order on its own, on the observations it involves: the
    same decisions, without the Gram-Schmidt basis of all conditions.
    Up to BLOCKWISE_ROWS conditions the one test of them all is quicker.
    """
    if len(A) <= BLOCKWISE_ROWS:
        return independent_rows(A, variances)
    involved = (A != 0).astype(float)
    keep = np.zeros(len(A), bool)
    for blocks in condition_blocks(cofactor_of_conditions(involved, np.ones(A.shape[1]))):
        for rows in blocks:
            columns = np.flatnonzero(involved[rows].any(axis=0))
            keep[rows] = independent_rows(A[np.ix_(rows, columns)], variances[columns])
    return keep


def dependent_rows_note(problem, x0):
    """Drop conditions that repeat others (e.g. a deck plane and a deck edge both give Z4 - Z1 = 0)."""
    F, A, B, items = problem.assemble(x0)
    keep = independent_conditions(A, problem.obs.variances)
    if keep.all():
        return None
    problem.rows = keep
    dropped = list(dict.fromkeys(items[r].name for r in np.flatnonzero(~keep)))
    return (f"{int((~keep).sum())} condition(s) of {', '.join(repr(n) for n in dropped)} repeat conditions of "
            "earlier items and were left out")
