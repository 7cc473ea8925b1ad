"""The least-squares engine of the simultaneous system (bundle adjustment).

Model
-----
Every condition of the catalogue enters as a batch of instances, a
:class:`Term`, of F(x, l) = 0 in the unknowns x (exterior orientations of
the photos, object points, shape parameters) and, for observed conditions,
observations l with standard deviations.  Linearized at the approximations
x0 and the current adjusted observations l0 = l_obs + v0 (the combined or
Gauss-Helmert case)::

    A v + B dx + w = 0,        w = F(x0, l0) - A v0.

Photo coordinates, Eq. (26), have A = I, so w = F(x0, l_obs) and the
familiar v + B dx = -F0; observed distances, Eq. (27)-(32), and angles,
Eq. (47)-(49), sit inside nonlinear conditions and have A = dF/dl.  The
same code handles all of them.  Constraints without observational error,
Eq. (33)-(54) (planes, lines, spheres, circles), are C dx + F = 0,
enforced exactly with Lagrange multipliers k: the bordered normal
equations of the paper's appendix (its Reference 4)::

    [ N  C^T ] [dx]   [ -B^T W w ]
    [ C   0  ] [ k ] = [ -F       ],     N = B^T W B,   W = (A Q A^T)^-1.

Structure for scale
-------------------
Unknowns are ordered in *groups* of object points -- a single point, or
the points tied together by relative control, with their shape parameters
and the multipliers of their constraints -- then the photo parameters y
and the *global* multipliers (constraints on camera stations, datum
constraints).  Each group block M_g is eliminated (the classical
photogrammetric reduction), leaving the reduced normal equations for the
photos::

    S = [N_yy  C_y^T; C_y  0] - sum_g K_g^T M_g^-1 K_g,

K_g the coupling of group g with the photos that observe it and with the
global constraints.  Groups of equal size that couple to the same number of
photos are eliminated together with batched numpy linear algebra, so an
iteration costs O(number of points) plus one dense solve of order
6 x photos.  :func:`solve_dense` solves the whole bordered system at once,
as a reference for tiny problems and tests.

The kernel is photolib.leastsquares: terms (the unknowns, terms and their
linearization), layout (the ordering for the reduction), reduction
(assembly and the reduced and dense solvers), singularity (the unit-free
test of singular systems) and this module (the iterations).
"""
from dataclasses import dataclass

import numpy as np

from .errors import ConvergenceError, DivergenceError
from .layout import Layout
from .reduction import DenseSolution, ReducedSolution
from .statistics import a_posteriori_sigma0, condition_counts
from .terms import Linearization, Parameters, linearize, residual_update, weighted_square_sum, zero_residuals


__all__ = ["iterate", "IterationResult", "shape_scales"]


@dataclass
class IterationResult:
    parameters: Parameters
    residuals: list               # per layout term (N, n_l) or None
    linearization: Linearization  # at the last iteration
    solution: object              # ReducedSolution or DenseSolution of the last iteration
    global_rows: list
    history: list                 # dicts: iteration, max_correction, step, vtpv, redundancy, sigma0, datum_rows
    converged: bool
    stalled: bool = False         # converged to the attainable precision, above the tolerance (stalled)


def shape_scales(units, values, scale):
    """Size of a unit correction of each parameter of one shape, by its unit (photolib.leastsquares.terms.SHAPE_UNITS).

    A length: the network size L; a pure number (a unit direction): 1; a
    squared length (the d of a sphere, Eq. (50)) varies like 2 L (L + |x|)
    when the shape, its lengths x, moves or grows by L.
    """
    units = np.asarray(units)
    lengths = np.asarray(values, dtype=float)[:len(units)][units == "length"]
    squared = 2 * scale * (scale + np.linalg.norm(lengths))
    return np.select([units == "length", units == "length^2"], [scale, squared], 1.0)


def _unknown_scales(params, scale):
    """Size of a unit correction of each unknown: 1 for angles, the network size for lengths (shape_scales)."""
    shapes = np.full(params.shapes.shape, scale)          # the columns after a shape's last are never corrected
    for s, units in enumerate(params.shape_units):
        shapes[s, :len(units)] = shape_scales(units, params.shapes[s], scale)
    photos = np.broadcast_to(np.r_[1.0, 1.0, 1.0, scale, scale, scale], params.photos.shape)
    return photos, np.full(params.points.shape, scale), shapes, camera_scales(params.cameras)


def camera_scales(cameras):
    """Size of a unit correction of each Brown camera parameter, unit-free by its principal distance f:
    f, x0, y0 as f; k_n as f^-2n (k_n r^2n with r ~ f); p1, p2 as 1/f (photolib.symbolic.cameras)."""
    f = np.abs(np.asarray(cameras, dtype=float).reshape(-1, 8)[:, :1])
    return np.hstack([f, f, f, f ** -2.0, f ** -4.0, f ** -6.0, 1.0 / f, 1.0 / f])


def _correction_size(dx, scales):
    """Largest correction: angles in radians, lengths in units of the network size."""
    parts = [np.abs(d / s).ravel() for d, s in zip(dx, scales) if d.size]
    return float(max(p.max() for p in parts)) if parts else 0.0


def iterate(parameters, terms, datum=None, max_iterations=30, tolerance=1e-10, dense=False,
            scale=None, describe_singular=None, max_step=1.0, divergence_limit=100.0, max_damped=12,
            progress=None):
    """Gauss-Newton / Gauss-Helmert iterations until the corrections are below ``tolerance``.

    ``datum`` is an object with ``rows(linearization, iteration) -> list of
    GlobalRows`` (or None) called at every iteration before solving (the
    datum analysis and its inner or minimal constraints, photolib.simultaneous.datum).
    The size of a correction is measured in radians for angles and in units
    of ``scale`` (default: the extent of the points) for lengths; a
    correction larger than ``max_step`` is shortened to that size (damped
    step, recorded as ``step`` in the history).

    Every iteration appends to the history a dict: ``iteration``,
    ``max_correction``, ``step``, ``vtpv`` (v^T P v after the step),
    ``redundancy`` (n - u + c of that iteration: the datum rows may change
    between iterations), ``sigma0`` = sqrt(vtpv / redundancy) and
    ``datum_rows``; ``progress(entry)`` is called with it, when given.
    Returns an :class:`IterationResult`, with ``stalled`` True when the
    corrections stopped decreasing at round-off level above the tolerance
    (:func:`_stalled`: converged to the attainable precision); raises
    :class:`ConvergenceError` when the limit is reached,
    :class:`DivergenceError` when the corrections explode or become NaN.
    """
    layout = Layout(parameters, terms)
    params = parameters.copy()
    if scale is None:
        scale = _network_size(params)
    scales = _unknown_scales(params, scale)
    residuals = zero_residuals(layout.terms)
    history = []
    Solver = DenseSolution if dense else ReducedSolution
    for iteration in range(1, max_iterations + 1):
        lin = linearize(params, layout, residuals)
        global_rows = datum.rows(lin, iteration) if datum is not None else []
        solution = Solver(lin, global_rows, describe_singular)
        dx = solution.corrections()
        size = _correction_size(dx, scales)
        _check_divergence(iteration, size, history, max_step, divergence_limit, max_damped)
        step = min(1.0, max_step / size) if size > 0 else 1.0
        if step < 1.0:
            dx = tuple(d * step for d in dx)
            solution.step = step
        residuals = residual_update(lin, solution)
        params.apply_corrections(*dx)          # a photo's attitude: R <- R(dtheta) R0
        history.append(_entry(iteration, size * step, step, lin, residuals, global_rows))
        if progress is not None:
            progress(dict(history[-1]))
        if size < tolerance and step == 1.0:
            return IterationResult(params, residuals, lin, solution, global_rows, history, True)
        if step == 1.0 and _stalled(history):
            return IterationResult(params, residuals, lin, solution, global_rows, history, True, stalled=True)
    raise ConvergenceError(f"no convergence in {max_iterations} iterations: the last correction was "
                           f"{history[-1]['max_correction']:.3g} (tolerance {tolerance:g})", history, params)


#: corrections below this size (radians, or network sizes) are at round-off level
STALL_LEVEL = 1e-10
#: iterations without a decrease (by half the best so far) that make a correction stalled
STALL_ITERATIONS = 3


def _stalled(history):
    """True when the corrections are at round-off level and have stopped decreasing.

    Each of the last STALL_ITERATIONS corrections is below STALL_LEVEL and
    none is less than half the smallest one before them: more iterations
    only stir round-off, so the tolerance asked for cannot be attained.
    """
    if len(history) <= STALL_ITERATIONS:
        return False
    last = [h["max_correction"] for h in history[-STALL_ITERATIONS:]]
    best = min(h["max_correction"] for h in history[:-STALL_ITERATIONS])
    return max(last) < STALL_LEVEL and min(last) >= 0.5 * best


def _check_divergence(iteration, size, history, max_step, divergence_limit, max_damped):
    """DivergenceError when the correction is not finite, huge, growing for five iterations or always damped."""
    growing = len(history) >= 4 and all(history[-k]["max_correction"] > history[-k - 1]["max_correction"]
                                        for k in range(1, 4)) and size > history[-1]["max_correction"]
    damped = len(history) >= max_damped and all(h["step"] < 1.0 for h in history[-max_damped:]) \
        and size > max_step
    if not np.isfinite(size) or size > divergence_limit or (growing and size > 1e-3) or damped:
        why = (", growing for five iterations" if growing else
               f", larger than {max_step} for {max_damped + 1} iterations" if damped else "")
        raise DivergenceError(f"the adjustment diverged at iteration {iteration}: largest correction "
                              f"{size:.3g} (radians, or network sizes){why}; check the approximations "
                              "and the control", history)


def _entry(iteration, max_correction, step, lin, residuals, global_rows):
    """The history entry of one iteration; sigma0 with the redundancy of this iteration's datum rows."""
    n, u, c = condition_counts(lin, global_rows)
    redundancy = n - u + c
    vtpv = weighted_square_sum(lin, residuals)
    return {"iteration": iteration, "max_correction": max_correction, "step": step, "vtpv": vtpv,
            "redundancy": int(redundancy),
            "sigma0": float(a_posteriori_sigma0(vtpv, redundancy)),
            "datum_rows": int(sum(g.n_rows for g in global_rows))}


def _network_size(params):
    pts = np.vstack([params.points, params.photos[:, 3:]]) if len(params.photos) else params.points
    if len(pts) < 2:
        return 1.0
    return float(max(np.sqrt(np.mean(np.sum((pts - pts.mean(axis=0)) ** 2, axis=1))), 1e-12))
