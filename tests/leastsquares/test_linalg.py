"""The one linear-algebra helper module of both systems (photolib.leastsquares.linalg)."""
import ast
from pathlib import Path

import numpy as np
import pytest

from photolib.leastsquares.errors import NotDeterminedError
from photolib.leastsquares.linalg import (bordered_scale, equilibrated_condition, independent_rows, jacobi_conditions,
                                    minimum_norm_solve, numerical_rank, scaled_condition, scaled_inverse)

LIBRARY = Path(__file__).resolve().parents[2] / "photolib"
HELPERS = ("bordered_scale", "equilibrated_condition", "scaled_condition", "scaled_inverse", "jacobi_conditions",
           "minimum_norm_solve", "independent_rows", "numerical_rank")


def _bordered(rng):
    B = rng.normal(size=(9, 4))
    N = B.T @ B
    C = rng.normal(size=(1, 4))
    return np.block([[N, C.T], [C, np.zeros((1, 1))]])


def test_each_helper_is_written_once():
    homes = {}
    for path in LIBRARY.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.FunctionDef) and node.name.lstrip("_") in HELPERS:
                homes.setdefault(node.name.lstrip("_"), []).append(path.relative_to(LIBRARY).as_posix())
    assert homes == {n: ["leastsquares/linalg.py"] for n in HELPERS}


@pytest.mark.parametrize("factor", [1e-3, 1.0, 1e3])
def test_the_scaled_condition_of_a_bordered_system_is_unit_free(factor):
    """A change of unit, M -> T M T, leaves D M D and its condition unchanged."""
    M = _bordered(np.random.default_rng(1))
    T = np.diag([factor, factor, 1.0, 1.0 / factor, factor ** 2])
    c1, s1 = equilibrated_condition(M)
    c2, s2 = equilibrated_condition(T @ M @ T)
    assert abs(c2 / c1 - 1) < 1e-9
    assert np.allclose(scaled_inverse(T @ M @ T, s2), np.linalg.inv(T @ M @ T), rtol=1e-8)
    assert abs(scaled_condition(M, bordered_scale(M)) / c1 - 1) < 1e-12


def test_the_jacobi_condition_is_infinite_unless_positive_definite():
    assert np.isfinite(jacobi_conditions(np.diag([1e6, 1.0])))
    assert jacobi_conditions(np.diag([1e6, 1.0])) == pytest.approx(1.0)
    assert jacobi_conditions(np.array([[1.0, 1.0], [1.0, 1.0]])) == np.inf


def test_the_minimum_norm_solve_over_a_known_free_direction():
    """N with one free direction: the solution has no component along it; a singular N without it is named."""
    N = np.diag([4.0, 1.0, 0.0])
    g = np.array([8.0, 3.0, 0.0])
    dx, Q, cond = minimum_norm_solve(N, g, 1, ["a", "b", "c"], "test")
    assert np.allclose(dx, [2.0, 3.0, 0.0]) and np.allclose(Q @ N @ Q, Q)
    with pytest.raises(NotDeterminedError, match="does not determine c"):
        minimum_norm_solve(N, g, 0, ["a", "b", "c"], "test")


def test_independent_rows_drop_a_repeated_condition():
    A = np.array([[1.0, 0, 0], [0, 1, 0], [1, 1, 1], [2, 0, 0]])
    assert independent_rows(A, np.ones(3)).tolist() == [True, True, True, False]


def test_independent_rows_keep_a_new_direction_after_a_repeated_one(rng):
    """A dependent row before an independent one: the later row is kept (the QR diagonal alone drops it)."""
    A = np.array([[1.0, 0, 0], [0, 1, 0], [2, 0, 0], [1, 1, 1]])
    assert independent_rows(A, np.ones(3)).tolist() == [True, True, False, True]
    # random: 4 independent rows in 6 unknowns, each followed by a combination of the earlier ones
    base = rng.normal(size=(4, 6))
    rows, expected = [], []
    for k in range(4):
        rows += [base[k], rng.normal(size=k + 1) @ base[:k + 1]]
        expected += [True, False]
    assert independent_rows(np.array(rows), np.ones(6)).tolist() == expected


def test_numerical_rank_is_relative_to_the_largest_singular_value():
    rng = np.random.default_rng(3)
    A = rng.normal(size=(6, 2)) @ rng.normal(size=(2, 5))
    assert numerical_rank(A) == 2 and numerical_rank(1e-30 * A) == 2
    assert numerical_rank(A + 1e-12 * rng.normal(size=A.shape)) == 2
    assert numerical_rank(A + 1e-6 * rng.normal(size=A.shape)) == 5
    assert numerical_rank(np.zeros((3, 3))) == 0 and numerical_rank([1.0, 2.0]) == 1
