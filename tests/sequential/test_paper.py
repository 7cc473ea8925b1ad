"""The printed Eq. (5) applied to a model (photolib.sequential.paper)."""
import math

import numpy as np
import pytest
import sympy as sp

from photolib.leastsquares.errors import InputError
from photolib.model.rotation import rotation_about_line
from photolib.sequential import cases, paper
from photolib.simulation.stereo import case_scene
from photolib.symbolic import rotation as sym


def test_printed_eq5_rotation_is_the_printed_symbolic_matrix():
    lam, mu, gam, a = sp.symbols("lam mu gam a", real=True)
    printed = sp.lambdify((lam, mu, gam, a), sym.R_line_printed(lam, mu, gam, a))
    d, alpha = np.array([1.0, 2.0, 2.0]) / 3.0, 0.7
    R = paper.printed_eq5_rotation(d, alpha)
    assert np.allclose(R, np.array(printed(*d, alpha), float), atol=1e-14)
    assert not np.allclose(R.T @ R, np.eye(3), atol=1e-3)          # not a rotation


def test_distance_change_of_a_step_along_x_plus_z():
    # a step along x keeps its length (a sign flip in column 1); along x + z the printed matrix adds
    # 2 sin(a) sin(b) to the third component of the correctly turned step
    alpha, beta = 0.3, 1.1
    step = np.array([1.0, 0.0, 1.0])
    turned = rotation_about_line((math.cos(beta), math.sin(beta), 0.0), alpha) @ step
    expected = abs(np.linalg.norm(turned + [0.0, 0.0, 2 * math.sin(alpha) * math.sin(beta)]) / math.sqrt(2) - 1)
    assert expected > 0.05
    assert math.isclose(paper.printed_eq5_distance_change(np.array([np.zeros(3), step]), alpha, beta),
                        expected, rel_tol=1e-12)
    assert paper.printed_eq5_distance_change(np.array([np.zeros(3), [1.0, 0, 0]]), alpha, beta) < 1e-12


def test_no_change_where_the_slip_vanishes_and_bounded_by_the_singular_values():
    m = case_scene("one_vertical_plane", 54, 1e-3, n_points=3)
    assert paper.printed_eq5_distance_change(m.model_points, 0.0, 0.4) < 1e-12      # alpha = 0: identity
    assert paper.printed_eq5_distance_change(m.model_points, 0.5, 0.0) < 1e-12      # beta = 0: mu = 0
    r = cases.solve_case("one_vertical_plane", m)
    a, b = r.parameters["alpha"], r.parameters["beta"]
    change = paper.printed_eq5_distance_change(m.model_points, a, b)
    sv = np.linalg.svd(paper.printed_eq5_rotation((math.cos(b), math.sin(b), 0.0), a), compute_uv=False)
    assert 0.01 < change <= max(sv[0] - 1.0, 1.0 - sv[-1]) + 1e-12


@pytest.mark.parametrize("points, words", [(np.zeros((3, 2)), "shape"), (np.zeros((2, 3)), "distinct"),
                                           (np.array([[0.0, 0, 0], [np.nan, 0, 0]]), "finite")])
def test_distance_change_bad_input(points, words):
    with pytest.raises(InputError, match=words):
        paper.printed_eq5_distance_change(points, 0.3, 0.2)
