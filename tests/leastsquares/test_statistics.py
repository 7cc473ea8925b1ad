"""Statistics: chi-square quantiles, variance factor test and coverage over seeds, redundancy numbers,
data snooping of photo coordinates and relative control."""
from dataclasses import replace
import math

import numpy as np
import pytest

from photolib.leastsquares import statistics as st
from photolib.simultaneous.bundle import Bundle
from photolib.model.control import ControlItem
from photolib.simulation.mission import simulate_mission

# ---------------------------------------------------------------------------- distributions

TABLE = [  # (p, dof, chi-square quantile), printed tables (e.g. NIST/SEMATECH e-Handbook 1.3.6.7.4)
    (0.95, 1, 3.841), (0.99, 1, 6.635), (0.05, 1, 0.004), (0.95, 2, 5.991), (0.95, 5, 11.070),
    (0.99, 5, 15.086), (0.05, 10, 3.940), (0.95, 10, 18.307), (0.975, 10, 20.483), (0.025, 10, 3.247),
    (0.95, 30, 43.773), (0.05, 30, 18.493), (0.975, 100, 129.561), (0.025, 100, 74.222),
    (0.99, 100, 135.807),
]


@pytest.mark.parametrize("p, dof, value", TABLE)
def test_chi2_quantile_matches_tables(p, dof, value):
    assert abs(st.chi2_quantile(p, dof) - value) < 0.0015


def test_gamma_p_closed_forms():
    for x in (0.01, 0.5, 1.0, 3.0, 10.0, 40.0):
        assert abs(st.gamma_p(1.0, x) - (1 - math.exp(-x))) < 1e-14
        assert abs(st.gamma_p(0.5, x) - math.erf(math.sqrt(x))) < 1e-14
        assert abs(st.gamma_p(2.0, x) - (1 - math.exp(-x) * (1 + x))) < 1e-14


def test_chi2_quantile_is_the_inverse_and_continuous_at_the_switch():
    for dof in (1, 3, 17, 250, 5000):
        for p in (0.001, 0.3, 0.975):
            assert abs(st.chi2_cdf(st.chi2_quantile(p, dof), dof) - p) < 1e-10
    exact = st.chi2_quantile(0.975, 20000)
    assert abs(exact - st._wilson_hilferty(0.975, 20000)) / exact < 1e-6
    assert st.chi2_quantile(0.975, 20001) > exact
    with pytest.raises(ValueError):
        st.chi2_quantile(1.0, 3)


def test_baarda_noncentrality():
    assert abs(st.noncentrality(0.001, 0.80) - 4.13) < 0.005             # the classical 4.13
    assert abs(st.normal_quantile(0.9995) - 3.29) < 0.005


# ---------------------------------------------------------------------------- over many seeds


def _adjust(seed, sigma_scale=1.0, **kw):
    m = simulate_mission(seed, n_photos=4, n_points=12, noisy_control=True, **kw)
    b = Bundle.from_mission(m, approximations="truth", sigma=m.sigma_photo * sigma_scale)
    return m, b.adjust()


@pytest.fixture(scope="module")
def seeds():
    return [_adjust(seed) for seed in range(60)]


def test_variance_factor_test_accepts_at_its_level(seeds):
    accepted = sum(r.statistics.variance.passed for _, r in seeds)
    # alpha = 0.05: 57 of 60 expected; binomial 0.999 bounds ~ [52, 60]
    assert accepted >= 52
    mean = np.mean([r.statistics.variance.statistic / r.redundancy for _, r in seeds])
    assert abs(mean - 1.0) < 0.02


def test_variance_factor_test_rejects_wrong_sigmas():
    _, r = _adjust(3, sigma_scale=0.5)
    assert not r.statistics.variance.passed and r.sigma0 > 1.5


def test_coverage_of_reported_covariances(seeds):
    """Datum-invariant distances: their errors against the truth over their reported sigmas."""
    z = []
    for m, r in seeds:
        rng = np.random.default_rng(len(z))
        ids = rng.choice([q for q in m.point_ids], 6, replace=False)
        for a, b in zip(ids[::2], ids[1::2]):
            value, sigma = r.distance(a, b)
            z.append((value - np.linalg.norm(m.object_points[a] - m.object_points[b])) / sigma)
    z = np.array(z)
    inside = np.mean(np.abs(z) < 1.96)
    assert 0.89 <= inside <= 0.99, inside
    assert abs(np.std(z) - 1.0) < 0.15


def test_redundancy_numbers_sum_to_the_redundancy(seeds):
    for _, r in seeds[:10]:
        s = r.statistics
        assert abs(s.redundancy_number_sum - r.redundancy) < 1e-6
        t = s.table()
        assert np.all(t["redundancy_number"] > -1e-9) and np.all(t["redundancy_number"] < 1 + 1e-9)
        kinds = set(t["kind"])
        assert {"photo coordinates", "distance", "angle", "sphere"} <= kinds


def test_w_and_mdb_follow_their_definitions(seeds):
    _, r = seeds[0]
    for o in r.statistics.observations:
        np.testing.assert_allclose(o.mdb, r.statistics.delta0 * o.sigma / np.sqrt(o.redundancy_numbers))
        np.testing.assert_allclose(o.w, o.residuals / (o.sigma * np.sqrt(o.redundancy_numbers)))


# ---------------------------------------------------------------------------- blunders


def test_planted_photo_coordinate_blunder_is_flagged():
    m = simulate_mission(21, n_photos=5, n_points=20)
    bad, index = m.with_blunder(size=25 * m.sigma_photo)
    r = Bundle.from_mission(bad, approximations="truth").adjust()
    s = r.statistics
    label = f"{bad.point_ids[bad.point_index[index]]} on {bad.photo_ids[bad.photo_index[index]]}"
    kind, where, component, w = s.largest()
    assert (kind, where, component) == ("photo coordinates", label, "x")
    assert abs(w) > s.critical_w and (kind, where, component, w) in s.flagged()
    clean = Bundle.from_mission(m, approximations="truth").adjust().statistics
    assert abs(clean.largest()[3]) < abs(w) / 2


def test_planted_distance_blunder_is_flagged():
    """With two more measured distances (scale has redundancy) a blunder in one is found."""
    m = simulate_mission(22, n_photos=5, n_points=20)
    tapes = []
    for a, b in (("deck_1", "deck_4"), ("rock_1", "marker_2")):
        d = float(np.linalg.norm(m.object_points[a] - m.object_points[b]))
        tapes.append(ControlItem("distance", (a, b), value=d, sigma=0.0005, name=f"tape {a}-{b}"))
    control = [replace(c, value=c.value + 12 * c.sigma) if c.name == "gnomon length" else c
               for c in m.control] + tapes
    r = Bundle.from_mission(m, control=control, approximations="truth").adjust()
    kind, where, component, w = r.statistics.largest()
    assert (kind, where) == ("distance", "gnomon length")
    dist = next(o for o in r.statistics.observations if o.kind == "distance")
    row = dist.labels.index("gnomon length")
    assert dist.redundancy_numbers[row, 0] > 0.2 and abs(w) > r.statistics.critical_w
    assert dist.mdb[row, 0] < 12 * control[[c.name for c in control].index("gnomon length")].sigma


def test_partial_control_points_have_only_their_known_coordinates_as_observations():
    m = simulate_mission(16, n_photos=4, n_points=10)
    heights = [ControlItem("control_point", (q,), value=(None, None, float(m.object_points[q][2])), sigma=0.002,
                           name=f"height {q}") for q in m.point_ids[:3]]
    plan = ControlItem("control_point", (m.point_ids[4],), value=(*m.object_points[m.point_ids[4]][:2], None),
                       sigma=0.01, name="plan")
    station = ControlItem("control_point", ("P2",), value=(None, None, float(m.photos["P2"].exterior[5])),
                          sigma=0.005, name="mast height")
    r = Bundle.from_mission(m, control=list(m.control) + heights + [plan, station],
                            approximations="truth").adjust()
    s = r.statistics
    by_label = {}
    for o in s.observations:
        if o.kind == "control_point":
            for label, v, rn in zip(o.labels, o.residuals, o.redundancy_numbers):
                by_label.setdefault(label, []).append((o.components, v, rn))
    assert {lab: [c for c, _, _ in rows] for lab, rows in by_label.items()} == {
        **{f"height {q}": [("control_coordinates[2]",)] for q in m.point_ids[:3]},
        "plan": [("control_coordinates[0]", "control_coordinates[1]")],
        "mast height": [("exterior_observed[5]",)]}
    table = s.table()
    rows = [k for k, lab in zip(table["kind"], table["label"]) if k == "control_point"]
    assert len(rows) == 3 + 2 + 1                             # one row per known coordinate
    heights = [float(rn[0]) for lab, rows in by_label.items() if lab.startswith("height") for _, _, rn in rows]
    assert min(heights) > 0.1                                # three heights: one more than the datum needs
    assert abs(s.redundancy_number_sum - r.redundancy) < 1e-6


# ---------------------------------------------------------------------------- diagonal blocks of Q_vv


def _full_residual_cofactors(iteration):
    """The whole Q_vv of every observed term at once, from the full inverse of the bordered normal matrix.

    Q_vv = Q A^T W (W^-1 - B Q_xx B^T) W A Q over all observations (Q, A, W block diagonal by instance,
    B the Jacobian of every condition row on every unknown): the reference the per-instance blocks of
    photolib.leastsquares.statistics.compute must equal.
    """
    from photolib.leastsquares.reduction import DenseSolution

    lin, L = iteration.linearization, iteration.linearization.layout
    dense = DenseSolution(lin, iteration.global_rows)
    any_ref = L.ref(lin.terms[0].term.unknowns[0])
    dense.cofactor(any_ref, any_ref)                           # forms the full inverse
    Qxx = dense._inverse
    observed = [lt for lt in lin.terms if lt.W is not None]
    n_rows = sum(lt.F.size for lt in observed)
    n_obs = sum(lt.Q.size for lt in observed)
    B, A, W, Q = (np.zeros((n_rows, len(Qxx))), np.zeros((n_rows, n_obs)), np.zeros((n_rows, n_rows)),
                  np.zeros(n_obs))
    row = col = 0
    for lt in observed:
        N, r, n_l = lt.A.shape
        rows = row + np.arange(N * r).reshape(N, r)
        cols = col + np.arange(N * n_l).reshape(N, n_l)
        for unknown, J in zip(lt.term.unknowns, lt.J):
            ref = L.ref(unknown)
            address = L.full_address(ref)[:, None] + np.arange(ref.size)
            np.add.at(B, (rows[:, :, None], address[:, None, :]), J)
        A[rows[:, :, None], cols[:, None, :]] = lt.A
        W[rows[:, :, None], rows[:, None, :]] = lt.W
        Q[cols.reshape(-1)] = lt.Q.reshape(-1)
        row, col = row + N * r, col + N * n_l
    WAQ = W @ (A * Q[None, :])
    return WAQ.T @ (np.linalg.inv(W) - B @ Qxx @ B.T) @ WAQ, Q


def test_redundancy_numbers_and_w_from_diagonal_blocks_equal_those_of_the_full_q_vv():
    """Per instance (a photo coordinate: its 2 x 2 block) as in the full Q_vv, to 1e-12."""
    mission = simulate_mission(5, n_photos=4, n_points=12, noisy_control=True)
    result = Bundle.from_mission(mission, approximations="truth").adjust(statistics=False)
    Qvv, Q = _full_residual_cofactors(result.iteration)
    statistics = result.statistics
    r = np.concatenate([o.redundancy_numbers.reshape(-1) for o in statistics.observations])
    w = np.concatenate([o.w.reshape(-1) for o in statistics.observations])
    v = np.concatenate([o.residuals.reshape(-1) for o in statistics.observations])
    assert len(statistics.observations) > 3 and len(r) == len(Q) > 100
    np.testing.assert_allclose(r, np.diag(Qvv) / Q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(w, v / np.sqrt(np.diag(Qvv)), rtol=1e-10, atol=1e-12)
    assert abs(r.sum() - result.redundancy) < 1e-9
