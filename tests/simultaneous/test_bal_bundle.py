"""The BAL bundle: the reduced step is the full normal-equation step, noise-free recovery, real data."""
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from photolib.project.bal import read_bal
from photolib.simulation.bal import simulated_bal_problem
from photolib.simultaneous import bal_bundle
from photolib.simultaneous.bal_bundle import BALProblem, adjust_bal, cost_of, evaluate

LADYBUG = Path(__file__).resolve().parents[2] / "data" / "bal" / "problem-49-7776-pre.txt.bz2"


def perturbed(problem, seed=1):
    rng = np.random.default_rng(seed)
    cameras = problem.cameras.copy()
    cameras[:, :3] += 0.05 * rng.normal(size=(len(cameras), 3))
    cameras[:, 3] *= 1.02
    cameras[:, 4:] = 0.0                                    # no distortion at the start
    return replace(problem, cameras=cameras, points=problem.points + 0.05 * rng.normal(size=problem.points.shape))


def full_step(problem, damping):
    """The damped Gauss-Newton step of the whole J (cameras then points), dense: the reference."""
    F, A, B = evaluate(problem)
    c, p = len(problem.cameras), len(problem.points)
    J = np.zeros((F.size, 9 * c + 3 * p))
    rows = np.arange(F.size).reshape(-1, 2)
    for k, (i, j) in enumerate(zip(problem.camera_index, problem.point_index)):
        J[rows[k, 0]:rows[k, 1] + 1, 9 * i:9 * i + 9] = A[k]
        J[rows[k, 0]:rows[k, 1] + 1, 9 * c + 3 * j:9 * c + 3 * j + 3] = B[k]
    N = J.T @ J
    D = np.clip(np.diag(N), *bal_bundle.DIAGONAL_RANGE)
    step = np.linalg.solve(N + damping * np.diag(D), -J.T @ F.ravel())
    return step[:9 * c].reshape(c, 9), step[9 * c:].reshape(p, 3)


def test_reduced_step_equals_the_full_normal_equations():
    _, problem = simulated_bal_problem(cameras=4, points=30)
    problem = perturbed(problem)
    # drop some observations: points seen by 2 or 3 cameras, blocks of the reduced matrix partly empty
    keep = np.ones(len(problem.camera_index), bool)
    keep[::5] = False
    problem = replace(problem, camera_index=problem.camera_index[keep], point_index=problem.point_index[keep],
                      observations=problem.observations[keep])
    layout = bal_bundle._Layout(problem)
    blocks = bal_bundle._normal_blocks(problem, *evaluate(problem), layout)
    for damping in (1e-4, 1.0):
        dc, dp = bal_bundle._reduced_step(problem, layout, blocks, damping)
        dc_full, dp_full = full_step(problem, damping)
        np.testing.assert_allclose(dc, dc_full, rtol=1e-6, atol=1e-9 * np.abs(dc_full).max())
        np.testing.assert_allclose(dp, dp_full, rtol=1e-6, atol=1e-9 * np.abs(dp_full).max())


def test_noise_free_recovery_of_f_k1_k2():
    truth, observed = simulated_bal_problem(cameras=6, points=150)
    start = perturbed(observed)
    costs = []
    solution = adjust_bal(start, iterations=50, progress=lambda step: costs.append(step.cost))
    assert costs[0] > 1e3 and solution.cost < 1e-16
    assert solution.stop.startswith("converged")
    assert np.all(np.diff(costs) <= 0)                      # Levenberg-Marquardt never accepts a worse cost
    # f, k1, k2 do not depend on the gauge (a similarity of the scene): recovered exactly
    np.testing.assert_allclose(solution.problem.cameras[:, 3], truth.cameras[:, 3], rtol=1e-9)
    np.testing.assert_allclose(solution.problem.cameras[:, 4:], truth.cameras[:, 4:], atol=1e-9)


def test_a_slice_of_the_ladybug_problem():
    """Cameras 0-4 of the real photographs and the points they see at least twice: the cost falls 100x."""
    problem = read_bal(LADYBUG)
    seen = np.isin(problem.camera_index, np.arange(5))
    counts = np.bincount(problem.point_index[seen], minlength=len(problem.points))
    keep = seen & (counts[problem.point_index] >= 2)
    points, point_index = np.unique(problem.point_index[keep], return_inverse=True)
    sliced = BALProblem(problem.camera_index[keep], point_index, problem.observations[keep],
                        problem.rotations[:5], problem.cameras[:5], problem.points[points])
    solution = adjust_bal(sliced, iterations=15)
    assert solution.initial_cost == pytest.approx(cost_of(evaluate(sliced)[0]))
    assert solution.cost < 0.01 * solution.initial_cost
    assert np.sqrt(2 * solution.cost / keep.sum()) < 1.0      # RMS below a pixel per coordinate
    assert solution.iterations == len(solution.history) <= 15
    # the observations keep the file's order (sorted by point), and the solution has the reported cost
    np.testing.assert_array_equal(solution.problem.camera_index, sliced.camera_index)
    np.testing.assert_array_equal(solution.problem.observations, sliced.observations)
    assert cost_of(evaluate(solution.problem)[0]) == pytest.approx(solution.cost, rel=1e-12)


def test_a_camera_without_observations_and_one_ray_points_are_damped_not_singular():
    _, problem = simulated_bal_problem(cameras=4, points=20)
    problem = perturbed(problem)
    keep = (problem.camera_index != 3) & ~((problem.point_index < 3) & (problem.camera_index > 0))
    sparse = replace(problem, camera_index=problem.camera_index[keep], point_index=problem.point_index[keep],
                     observations=problem.observations[keep])
    solution = adjust_bal(sparse, iterations=10)
    assert np.isfinite(solution.cost) and solution.cost < solution.initial_cost
    np.testing.assert_allclose(solution.problem.cameras[3], sparse.cameras[3], atol=1e-6)   # unobserved: stays
