"""The small simulated networks of convergent photos (photolib.simulation.networks)."""
import numpy as np
import pytest

from photolib.simulation.networks import small_network


def _points():
    rng = np.random.default_rng(4)
    return {f"q{k}": np.array([x, y, 0.1 * np.sin(x)]) for k, (x, y) in enumerate(rng.uniform(-2, 2, (12, 2)))}


def test_a_small_network_adjusts_back_to_its_truth():
    stations = [(-3.0, -8.0, 1.5), (0.0, -8.5, 1.6), (3.0, -8.0, 1.5)]
    bundle, truth = small_network(_points(), stations, sigma=0.0, seed=1)
    result = bundle.adjust()
    assert result.converged and set(truth["photos"]) == {"P1", "P2", "P3"}
    P = np.array([result.points[q] for q in truth["points"]])
    T = np.array(list(truth["points"].values()))
    # free network: equal to the truth up to a similarity; distances ratios are exact
    d, t = np.linalg.norm(P[1:] - P[0], axis=1), np.linalg.norm(T[1:] - T[0], axis=1)
    np.testing.assert_allclose(d / d[0], t / t[0], rtol=1e-8)


def test_points_seen_on_fewer_than_two_photos_are_named():
    points = {**_points(), "behind": np.array([0.0, -20.0, 0.0])}
    with pytest.raises(ValueError, match="behind"):
        small_network(points, [(-3.0, -8.0, 1.5), (3.0, -8.0, 1.5)])
