"""The BAL bundle: Levenberg-Marquardt on the reduced camera system, 9 unknowns per camera.

Each camera j has the local rotation increment (d_omega, d_phi, d_kappa), t, f, k1, k2 (BAL's
per-camera intrinsics, no principal point); every point's 3 unknowns are eliminated by the
Schur complement, Eq. (26)'s reduced normal equations, so the cost is linear in the points:

    [U  W] [dc]   [-g_c]        S dc = -g_c + W V^-1 g_p,   S = U - W V^-1 W^T,
    [W' V] [dp] = [-g_p]        dp = V^-1 (-g_p - W^T dc).

It is separate from photolib/leastsquares/reduction.py because BAL is a different problem: there is
no datum, no control, no weights and no a-posteriori statistics, only the intrinsics of each
camera and a robust Levenberg-Marquardt with damping lambda diag(J^T J) (Marquardt) that
handles the free gauge and bad starts.  The misclosures and Jacobians come from the generated
``bal_projection_increment`` (photolib/symbolic/cameras.py); there is no hand-written derivative.
Point blocks are batched 3 x 3 numpy arrays; the reduced camera matrix is assembled from the
pairs of observations of one point with np.add.at.
"""
from dataclasses import dataclass, field, replace
import time

import numpy as np

from ..generated.cameras import bal_projection_increment
from ..model.rotation import apply_rotation_increment

CAMERA_UNKNOWNS = 9
DIAGONAL_RANGE = (1e-6, 1e32)       # clip of diag(J^T J) in the damping (as Ceres)
ROUNDING_PIXELS = 1e-9              # an RMS residual this small is exact (f ~ 1e3 px, 1e-12 relative)
MAX_DAMPING = 1e12                  # no step of the damped equations decreases the cost any more
MAX_REDUCED_BYTES = 2e9             # the reduced camera matrix is dense: up to ~5,000 cameras
PAIR_CHUNK = 40000                  # observation pairs per chunk of the reduced matrix (memory)


@dataclass
class BALProblem:
    """One BAL problem; rows of ``cameras`` are (t1, t2, t3, f, k1, k2), ``rotations`` (cameras, 3, 3)."""
    camera_index: np.ndarray      # (observations,) int
    point_index: np.ndarray       # (observations,) int
    observations: np.ndarray      # (observations, 2) pixels, x right, y up, origin at the centre
    rotations: np.ndarray         # (cameras, 3, 3): P = R X + t
    cameras: np.ndarray           # (cameras, 6): t, f, k1, k2
    points: np.ndarray            # (points, 3)

    @property
    def sizes(self):
        return len(self.cameras), len(self.points), len(self.observations)


@dataclass
class BALIteration:
    iteration: int
    cost: float
    damping: float
    accepted: bool
    seconds: float


@dataclass
class BALSolution:
    problem: object                 # the adjusted photolib.project.bal.BALProblem
    initial_cost: float
    cost: float
    iterations: int
    history: list = field(default_factory=list)
    stop: str = ""


class _Groups:
    """Sums of per-observation values by an index (camera, point, camera pair): one sort, then reduceat."""

    def __init__(self, index, count):
        self.order = np.argsort(index, kind="stable")
        self.sorted = bool(np.all(index[1:] >= index[:-1]))     # no gather needed
        sorted_index = index[self.order]
        self.starts = np.flatnonzero(np.r_[True, sorted_index[1:] != sorted_index[:-1]])
        self.present = sorted_index[self.starts]
        self.count = count

    def sum(self, values):
        out = np.zeros((self.count,) + values.shape[1:])
        out[self.present] = np.add.reduceat(values if self.sorted else values[self.order], self.starts, axis=0)
        return out


class _Layout:
    """Index arrays of a problem fixed for the whole adjustment: grouping by camera, by point, pairs."""

    def __init__(self, problem):
        cams, pts = problem.camera_index, problem.point_index
        self.n_cameras, self.n_points = len(problem.cameras), len(problem.points)
        self.by_camera = _Groups(cams, self.n_cameras)
        self.by_point = _Groups(pts, self.n_points)
        # every ordered pair (a, b) of observations of one point: S[cam_a, cam_b] -= Y_a W_b^T
        order, starts = self.by_point.order, self.by_point.starts
        lengths = np.diff(np.r_[starts, len(order)])
        counts = np.repeat(lengths, lengths)              # per observation (sorted by point): m_j
        first = np.repeat(order, counts)
        within = np.arange(len(first)) - np.repeat(np.cumsum(counts) - counts, counts)
        second = order[np.repeat(np.repeat(starts, lengths), counts) + within]
        upper = cams[first] <= cams[second]            # S is symmetric: the blocks on and above the diagonal
        first, second = first[upper], second[upper]
        block = cams[first] * self.n_cameras + cams[second]
        by_block = np.argsort(block, kind="stable")
        self.pair_first, self.pair_second, self.pair_block = first[by_block], second[by_block], block[by_block]


def cost_of(F):
    """1/2 sum |r|^2 of the misclosures (pixels^2)."""
    return 0.5 * float(np.einsum("ij,ij->", F, F))


def evaluate(problem):
    """Misclosures F = observed - computed (n, 2) and Jacobians of the generated BAL model."""
    n = len(problem.observations)
    camera = np.zeros((n, CAMERA_UNKNOWNS))
    camera[:, 3:] = problem.cameras[problem.camera_index]
    attitude = problem.rotations[problem.camera_index].reshape(n, 9)
    F, J = bal_projection_increment(camera, problem.points[problem.point_index], problem.observations, attitude)
    return F, J["camera"], J["object_point"]


def _normal_blocks(problem, F, A, B, layout):
    """U (cameras, 9, 9), W per observation (n, 9, 3), V (points, 3, 3), g_c, g_p of J^T J and J^T F."""
    At = A.transpose(0, 2, 1)
    U = layout.by_camera.sum(At @ A)
    V = layout.by_point.sum(B.transpose(0, 2, 1) @ B)
    W = At @ B
    g_c = layout.by_camera.sum(np.einsum("nri,nr->ni", A, F))
    g_p = layout.by_point.sum(np.einsum("nri,nr->ni", B, F))
    return U, W, V, g_c, g_p


def _damped(M, damping):
    d = np.clip(np.diagonal(M, axis1=1, axis2=2), *DIAGONAL_RANGE)
    out = M.copy()
    index = np.arange(M.shape[1])
    out[:, index, index] += damping * d
    return out


def _reduced_step(problem, layout, blocks, damping):
    """(dc, dp) of the damped normal equations by the Schur complement on the points."""
    U, W, V, g_c, g_p = blocks
    c = layout.n_cameras
    V_inverse = np.linalg.inv(_damped(V, damping))
    Y = W @ V_inverse[problem.point_index]                  # W V^-1 per observation
    S = np.zeros((c * c, 9, 9))
    S[np.arange(c) * (c + 1)] = _damped(U, damping)         # U on the diagonal blocks, minus W V^-1 W^T
    for start in range(0, len(layout.pair_first), PAIR_CHUNK):
        a = layout.pair_first[start:start + PAIR_CHUNK]
        b = layout.pair_second[start:start + PAIR_CHUNK]
        block = layout.pair_block[start:start + PAIR_CHUNK]
        heads = np.flatnonzero(np.r_[True, block[1:] != block[:-1]])
        S[block[heads]] -= np.add.reduceat(Y[a] @ W[b].transpose(0, 2, 1), heads, axis=0)
    S = S.reshape(c, c, 9, 9)
    lower = S.transpose(1, 0, 3, 2).copy()
    lower[np.arange(c), np.arange(c)] = 0.0
    S = (S + lower).transpose(0, 2, 1, 3).reshape(9 * c, 9 * c)
    rhs = -g_c + layout.by_camera.sum(np.einsum("nik,nk->ni", Y, g_p[problem.point_index]))
    dc = np.linalg.solve(S, rhs.ravel()).reshape(c, 9)
    back = layout.by_point.sum(np.einsum("nik,ni->nk", W, dc[problem.camera_index]))
    dp = np.einsum("pij,pj->pi", V_inverse, -g_p - back)
    return dc, dp


def _moved(problem, dc, dp):
    return replace(problem, rotations=apply_rotation_increment(problem.rotations, dc[:, :3]),
                   cameras=problem.cameras + dc[:, 3:], points=problem.points + dp)


def _predicted_decrease(problem, F, A, B, dc, dp):
    """-(g' d + 1/2 |J d|^2) with J d of every observation: the decrease of the linearized cost."""
    Jd = np.einsum("nri,ni->nr", A, dc[problem.camera_index]) + np.einsum("nri,ni->nr", B, dp[problem.point_index])
    return -float(np.einsum("nr,nr->", F, Jd)) - 0.5 * float(np.einsum("nr,nr->", Jd, Jd))


def adjust_bal(problem, iterations=100, damping=1e-4, tolerance=1e-7, progress=None):
    """Adjust a BAL problem (f, k1, k2 free per camera); ``progress(BALIteration)`` after each iteration."""
    n_cameras = len(problem.cameras)
    if 8 * (CAMERA_UNKNOWNS * n_cameras) ** 2 > MAX_REDUCED_BYTES:
        raise ValueError(f"{n_cameras} cameras: the dense reduced camera matrix would need "
                         f"{8 * (CAMERA_UNKNOWNS * n_cameras) ** 2 / 1e9:.1f} GB (at most {MAX_REDUCED_BYTES / 1e9:g} GB)")
    given = problem
    by_camera = np.argsort(problem.camera_index, kind="stable")     # camera sums without a gather
    problem = replace(problem, camera_index=problem.camera_index[by_camera],
                      point_index=problem.point_index[by_camera], observations=problem.observations[by_camera])
    layout = _Layout(problem)
    start = time.perf_counter()
    F, A, B = evaluate(problem)
    cost = initial = cost_of(F)
    nu, history, stop = 2.0, [], "iteration limit"
    if progress:
        progress(BALIteration(0, cost, damping, True, 0.0))
    blocks = _normal_blocks(problem, F, A, B, layout)
    for k in range(1, iterations + 1):
        try:
            dc, dp = _reduced_step(problem, layout, blocks, damping)
        except np.linalg.LinAlgError:           # singular at this damping: damp more
            dc = None
        if dc is not None:
            trial = _moved(problem, dc, dp)
            F_trial, A_trial, B_trial = evaluate(trial)
            trial_cost = cost_of(F_trial)
            predicted = _predicted_decrease(problem, F, A, B, dc, dp)
        rho = (cost - trial_cost) / predicted if dc is not None and predicted > 0 else -1.0
        accepted = bool(dc is not None and np.isfinite(trial_cost) and rho > 0)
        if accepted:
            decrease = cost - trial_cost
            problem, F, A, B, cost = trial, F_trial, A_trial, B_trial, trial_cost
            blocks = _normal_blocks(problem, F, A, B, layout)
            damping *= max(1 / 3, 1 - (2 * rho - 1) ** 3)
            nu = 2.0
        else:
            damping *= nu
            nu *= 2.0
        history.append(BALIteration(k, cost, damping, accepted, time.perf_counter() - start))
        if progress:
            progress(history[-1])
        if accepted and decrease <= tolerance * cost:
            stop = "converged: relative decrease below the tolerance"
            break
        if cost <= 0.5 * ROUNDING_PIXELS**2 * F.size:
            stop = "converged: residuals at rounding level"
            break
        if damping > MAX_DAMPING:
            stop = "converged: no step decreases the cost"
            break
    adjusted = replace(given, rotations=problem.rotations, cameras=problem.cameras, points=problem.points)
    return BALSolution(adjusted, initial, cost, len(history), history, stop)
