"""The paper's approximations bring all the control to bear (photolib.simultaneous.initial_values).

The whole block is built in the model frame of the first pair and oriented
once with all its control (Eq. (1)), so that (a) a ring whose best pair sees
no control still starts at the right scale and level, and (b) exactly held
control points are met by the approximations, and the adjustment converges
to the sigma -> 0 limit of the same holds given with a standard deviation.
"""
import itertools

import numpy as np
import pytest

from photolib.simultaneous.bundle import Bundle
from photolib.model.control import ControlItem
from photolib.simulation.mission import look_at, ring_mission
from photolib.simultaneous.rays import project


def test_a_ring_whose_best_pair_sees_no_control_starts_at_scale_and_level():
    m = ring_mission(0, n_photos=20, n_points=300)
    b = Bundle.from_mission(m)
    report = b.initial_values()
    left, right = report["pair"]
    control_ids = {p for item in m.control for p in item.points}
    seen = {m.point_ids[j] for k, j in zip(m.photo_index, m.point_index) if m.photo_ids[k] in (left, right)}
    common = seen & {m.point_ids[j] for k, j in zip(m.photo_index, m.point_index) if m.photo_ids[k] == left} \
        & {m.point_ids[j] for k, j in zip(m.photo_index, m.point_index) if m.photo_ids[k] == right}
    assert not common & control_ids                     # the pair with most common points carries no control
    assert set(report["absolute_orientation_items"]) == {item.name for item in m.control}
    approx = {q: b.points[q]["approximate"] for q in b.points}
    for item in m.control:
        if item.kind == "distance":                      # Eq. (2): at scale from the start
            length = np.linalg.norm(approx[item.points[0]] - approx[item.points[1]])
            assert abs(length / item.value - 1.0) < 0.01, item.name
    table = np.array([approx[p] for p in m.control[0].points])
    assert np.ptp(table[:, 2]) < 0.01                   # and level (the plane spans 0.6 m)
    result = b.adjust(statistics=False)
    assert result.converged and result.iterations <= 6


def _table_bundle(seed=1):
    """3 photos, 12 points, a scale bar and a table plane; the true points."""
    rng = np.random.default_rng(seed)
    X = np.column_stack([rng.uniform(-1, 1, 12), rng.uniform(-1, 1, 12), rng.uniform(0, 0.3, 12)])
    X[:4, 2] = 0.0
    b = Bundle()
    for k, x in enumerate((-1.5, 0.0, 1.5)):
        b.add_photo(f"P{k}", 0.035)
        xy = project(look_at((x, -4.0, 2.0), (0, 0, 0.1)), np.array([0.035, 0, 0]), X)
        b.add_observations([f"P{k}"] * 12, [f"p{j}" for j in range(12)], xy + 5e-6 * rng.standard_normal((12, 2)), 5e-6)
    b.add_control(ControlItem("distance", ("p4", "p5"), value=float(np.linalg.norm(X[4] - X[5])), sigma=1e-4,
                              name="bar"))
    b.add_control(ControlItem("horizontal_plane", ("p0", "p1", "p2", "p3"), name="table"))
    return b, X


def _held(ids, parts, sigma):
    """Adjust with the coordinates ``parts`` of points / stations ``ids`` held (sigma None: exactly)."""
    b, X = _table_bundle()
    for n, pid in enumerate(ids):
        # 1-2 mm away from the truth (in a frame of its own), so that several holds are in tension
        true = (X[int(pid[1:])] if pid.startswith("p") else np.array([0.0, -4.0, 2.0])) + \
            np.array([0.002, -0.001, 0.0015]) * (1 - 2 * n) + [1.0, 2.0, 3.0]
        value = tuple(float(true[i]) if c in parts else None for i, c in enumerate("XYZ"))
        b.add_control(ControlItem("control_point", (pid,), value=value, sigma=sigma, name=f"held {pid}"))
    return b, b.adjust(statistics=False)


HOLDS = [(ids, "".join(parts)) for ids in (("p6",), ("P1",), ("p6", "p7"))
         for n in (1, 2, 3) for parts in itertools.combinations("XYZ", n)]


@pytest.mark.parametrize("ids, parts", HOLDS, ids=[f"{'+'.join(i)}-{p}" for i, p in HOLDS])
def test_exact_holds_converge_and_are_the_limit_of_soft_ones(ids, parts):
    bundle, exact = _held(ids, parts, None)
    assert exact.converged and exact.iterations <= 10
    for pid in ids:                                      # the holds are met exactly
        where = exact.points[pid] if pid in exact.points else exact.photos[pid][3:]
        value = next(i.value for i in bundle.control if i.points == (pid,))
        for c, v in enumerate(value):
            if v is not None:
                assert abs(where[c] - v) < 1e-9
    P = np.array(list(exact.points.values()))
    gaps = [np.abs(np.array(list(_held(ids, parts, s)[1].points.values())) - P).max() for s in (1e-3, 1e-5, 1e-7)]
    assert gaps[-1] < 1e-9, gaps
    assert gaps[2] <= gaps[1] * 1.01 + 1e-12 and gaps[1] <= gaps[0] * 1.01 + 1e-12, gaps


def test_a_photo_turned_to_phi_90_degrees_keeps_its_rotation_matrix(monkeypatch):
    """The block's orientation puts a photo at gimbal lock: its attitude is composed as matrices (M R^T)."""
    import photolib.simultaneous.initial_values as iv
    from photolib.model.rotation import rotation_opk
    lock = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])    # R_phi(90 deg) exactly
    seen = {}

    def oriented_to_the_lock(bundle, model, exteriors, up, report):
        k = report["pair"][1]
        seen["photo"], seen["model"] = k, np.array(exteriors[k], float)
        R = lock.T @ rotation_opk(*exteriors[k][:3])       # the block's rotation that turns photo k to the lock
        seen["R"] = R
        return 2.0, R, np.array([1.0, 2.0, 3.0])
    monkeypatch.setattr(iv, "_sequential_orientation", oriented_to_the_lock)
    b = Bundle.from_mission(ring_mission(0, n_photos=20, n_points=300))
    b.initial_values()
    k, R = seen["photo"], seen["R"]
    exterior = b.photos[k]["exterior"]
    expected = rotation_opk(*seen["model"][:3]) @ R.T
    assert abs(abs(exterior[1]) - np.pi / 2) < 1e-12
    np.testing.assert_allclose(rotation_opk(*exterior[:3]), expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(exterior[3:], 2.0 * R @ seen["model"][3:] + [1.0, 2.0, 3.0], rtol=0, atol=1e-12)
