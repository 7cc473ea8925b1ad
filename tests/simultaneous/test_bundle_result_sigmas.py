"""Propagated standard deviations of held quantities do not depend on the sign of round-off."""
from types import SimpleNamespace

import numpy as np
import pytest

from photolib.simultaneous.bundle_result import BundleResult, sigma_from_variance


def _two_points(Q):
    return SimpleNamespace(points={"A": np.zeros(3), "B": np.array([3.0, 0.0, 0.0])}, photos={},
                           joint_covariance=lambda keys: Q)


def test_a_held_distance_has_sigma_zero_when_round_off_makes_its_variance_negative():
    # A and B move together (a held base): g Q g^t = 0, here -2e-22 after round-off
    together = 1e-6 * np.block([[np.eye(3), np.eye(3)], [np.eye(3), np.eye(3)]]) - 1e-22 * np.eye(6)
    value, sigma = BundleResult.distance(_two_points(together), "A", "B")
    assert value == 3.0 and sigma == 0.0


def test_a_negative_variance_beyond_round_off_is_refused_by_name():
    with pytest.raises(ValueError, match="distance A-B: propagated variance .* negative beyond round-off"):
        BundleResult.distance(_two_points(-1e-6 * np.eye(6)), "A", "B")


def test_sigma_from_variance_is_the_square_root_otherwise():
    g, Q = np.array([1.0, 2.0]), np.diag([4.0, 1.0])
    assert sigma_from_variance(float(g @ Q @ g), g, Q, "x") == pytest.approx(np.sqrt(8.0))
    assert sigma_from_variance(0.0, g, Q, "x") == 0.0
