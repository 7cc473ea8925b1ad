"""The simulated planetary mapping strip, and its adjustment by PCG with the cluster-tridiagonal preconditioner."""
import numpy as np
import pytest

from photolib.leastsquares import reduction
from photolib.simultaneous.bundle import Bundle
from photolib.simultaneous.datum import hold_photo
from photolib.simulation.strip import planetary_strip


def test_strip_geometry_and_control():
    m = planetary_strip(0, n_photos=30, n_points=3000, distance_every=10)
    views = np.bincount(m.point_index)
    assert views.min() >= 2 and 7 < views.mean() < 13          # about footprint / base = 10 photos a point
    kinds = [c.kind for c in m.control]
    assert kinds.count("horizontal_plane") == 1 and kinds.count("distance") >= 2
    floor = np.array([m.object_points[f"floor_{i + 1}"] for i in range(6)])
    assert np.ptp(floor[:, 2]) == 0.0
    assert np.abs(m.xy).max() <= 0.018 + 1e-4                  # inside the frame (plus the noise)
    with pytest.raises(ValueError, match="needs >= 4 photos"):
        planetary_strip(0, n_photos=3)


def _adjust(monkeypatch, m, limit):
    monkeypatch.setattr(reduction, "ITERATIVE_PHOTOS", limit)
    rng = np.random.default_rng(1)
    approx = {"photos": {p: m.photos[p].exterior + rng.normal(0, [1e-4] * 3 + [0.2] * 3) for p in m.photo_ids},
              "points": {q: x + rng.normal(0, 0.2, 3) for q, x in m.object_points.items()}}
    b = Bundle.from_mission(m, approximations=approx)
    return b.adjust(datum=[hold_photo("P1"), hold_photo("P2")], statistics=False)


def test_strip_by_pcg_equals_the_dense_reduced_solve(monkeypatch):
    """Photos numbered along the strip: the cluster-tridiagonal preconditioner is nearly exact (few iterations)."""
    m = planetary_strip(0, n_photos=40, n_points=2000)
    dense = _adjust(monkeypatch, m, 10 ** 9)
    iterative = _adjust(monkeypatch, m, 0)
    assert iterative.iteration.solution.iterative
    assert iterative.iteration.solution.pcg_iterations < 30
    assert iterative.sigma0 == pytest.approx(dense.sigma0, rel=1e-9)
    worst = max(np.abs(iterative.points[q] - dense.points[q]).max() for q in m.point_ids)
    assert worst < 1e-7                                         # metres, on a 16 km strip
