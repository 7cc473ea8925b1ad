"""The iterative (projected PCG) solve of the reduced camera system against the dense reduced solve."""
import numpy as np
import pytest

from photolib.leastsquares import errors, reduction
from photolib.leastsquares.pcg import projected_pcg
from photolib.model.control import ControlItem
from photolib.simultaneous.bundle import Bundle
from photolib.simultaneous.datum import hold_photo
from photolib.simulation.mission import simulate_mission


def _network():
    """Every control kind, an exact camera base (a global row on the photos), photos 1 and 2 held."""
    m = simulate_mission(3, n_photos=5, n_points=30)
    rng = np.random.default_rng(7)
    approx = {"photos": {p: m.photos[p].exterior + rng.normal(0, [1e-3] * 3 + [1e-2] * 3) for p in m.photo_ids},
              "points": {q: m.object_points[q] + rng.normal(0, 1e-2, 3) for q in m.point_ids}}
    base = float(np.linalg.norm(m.photos["P3"].exterior[3:] - m.photos["P4"].exterior[3:]))
    control = list(m.control) + [ControlItem("distance", ("P3", "P4"), value=base, name="exact base")]
    return m, lambda: Bundle.from_mission(m, control=control, approximations=approx)


def _adjust(monkeypatch, make, photos_limit, datum):
    monkeypatch.setattr(reduction, "ITERATIVE_PHOTOS", photos_limit)
    return make().adjust(datum=datum, statistics=False)


HOLDS = [hold_photo("P1"), hold_photo("P2")]


def test_pcg_gives_the_dense_reduced_result_with_relative_control(monkeypatch):
    m, make = _network()
    dense = _adjust(monkeypatch, make, 10 ** 9, HOLDS)
    iterative = _adjust(monkeypatch, make, 0, HOLDS)
    assert iterative.iteration.solution.iterative and not dense.iteration.solution.iterative
    assert iterative.iteration.solution.pcg_iterations > 0
    assert iterative.iterations == dense.iterations
    for q in m.point_ids:
        assert np.allclose(iterative.points[q], dense.points[q], rtol=0, atol=1e-10)
    for p in m.photo_ids:
        assert np.allclose(iterative.photos[p], dense.photos[p], rtol=0, atol=1e-11)
    for s in dense.shapes:
        assert np.allclose(iterative.shapes[s], dense.shapes[s], rtol=0, atol=1e-9)
    assert iterative.sigma0 == pytest.approx(dense.sigma0, rel=1e-10)
    assert iterative.max_misclosure < 1e-9


def test_one_pcg_solve_equals_the_bordered_solve():
    """One linear system, not the iterations: y and the multipliers k to 1e-9 of their size."""
    rng = np.random.default_rng(0)
    n, m = 24, 5
    A = rng.normal(size=(60, n)) * np.repeat([1e4, 1e4, 1e4, 1.0, 1.0, 1.0], 4)     # radians and metres
    S = A.T @ A
    C = rng.normal(size=(m, n))
    b, c = rng.normal(size=n), rng.normal(size=m)
    blocks = np.array([S[6 * i:6 * i + 6, 6 * i:6 * i + 6] for i in range(n // 6)])
    y, k, iterations = projected_pcg(lambda v: S @ v, blocks, C, b, c)
    x = np.linalg.solve(np.block([[S, C.T], [C, np.zeros((m, m))]]), np.r_[b, c])
    assert 0 < iterations < 10 * n
    assert np.allclose(y, x[:n], rtol=0, atol=1e-9 * np.abs(x[:n]).max())
    assert np.allclose(k, x[n:], rtol=0, atol=1e-9 * np.abs(x[n:]).max())


def test_pcg_reports_a_singular_system():
    S = np.diag([1.0, 1.0, 1.0, 1.0, 1.0, 0.0] * 2)      # the last parameter of each photo: undetermined
    with pytest.raises(errors.SingularSystemError, match="no observation determines"):
        projected_pcg(lambda v: S @ v, np.array([S[:6, :6], S[6:, 6:]]), np.zeros((0, 12)), np.ones(12), np.zeros(0))


def test_statistics_of_the_iterative_solve_say_they_are_not_available(monkeypatch):
    _, make = _network()
    result = _adjust(monkeypatch, make, 0, HOLDS)
    with pytest.raises(ValueError, match="statistics are not available"):
        result.statistics


def test_inner_constraints_keep_the_dense_reduced_solve(monkeypatch):
    """Inner constraints are global rows on the points: the automatic choice stays dense; asked, it says why."""
    _, make = _network()
    result = _adjust(monkeypatch, make, 0, "inner")
    assert not result.iteration.solution.iterative
    lin, rows = result.iteration.linearization, result.iteration.global_rows
    with pytest.raises(ValueError, match="global constraint rows on photos only"):
        reduction.ReducedSolution(lin, rows, iterative=True)
