"""The general absolute orientation over Eq. (1) from any mix of control (photolib.sequential.absolute_orientation)."""
import math
from dataclasses import replace

import numpy as np
import pytest

from photolib.sequential import absolute_orientation as ao
from photolib.sequential import holding
from photolib.sequential import starts
from photolib.sequential import cases
from photolib.sequential import planes
from photolib.leastsquares.errors import InputError
from photolib.model.control import ControlError, ControlItem
from photolib.model.geometry import PARAMETERS as P7
from photolib.model.rotation import rotation_opk
from photolib.simulation.stereo import CASES, case_scene


# case: (determined, held) in the sense of Eq. (1); the rest are 'conditional'
EXPECTED = {
    "one_known_distance": ({"s"}, {"Cx", "Cy", "Cz", "kappa", "phi", "omega"}),
    "one_vertical_plane": (set(), {"s", "Cx", "Cy", "Cz", "kappa", "phi"}),
    "vertical_plane_parallel_to_XZ": (set(), {"s", "Cx", "Cy", "Cz", "phi"}),      # the paper's R_kappa R_omega
    "two_nonparallel_vertical_planes": ({"omega", "phi"}, {"s", "Cx", "Cy", "Cz", "kappa"}),
    "two_parallel_vertical_planes": (set(), {"s", "Cx", "Cy", "Cz", "kappa", "phi"}),
    "one_horizontal_plane": ({"omega", "phi"}, {"s", "Cx", "Cy", "Cz", "kappa"}),
    "one_inclined_plane": (set(), set(P7)),
    "one_vertical_line": ({"omega", "phi"}, {"s", "Cx", "Cy", "Cz", "kappa"}),
    "two_parallel_horizontal_lines": (set(), {"s", "Cx", "Cy", "Cz", "kappa", "phi"}),
    "known_angle": (set(), set(P7)),
    "known_shape_with_dimensions": ({"s"}, {"Cx", "Cy", "Cz", "kappa", "phi", "omega"}),
    "horizontal_angle_side_along_Y_apex_origin": ({"omega", "phi", "kappa"}, {"s"}),
    "horizontal_plane_and_plane_parallel_to_XZ": ({"omega", "phi", "kappa"}, {"s", "Cx", "Cy", "Cz"}),
    "base_and_angle_along_Y_apex_origin": (set(P7), set()),
    "one_full_control_point": (set(), {"s", "kappa", "phi", "omega"}),
    "two_full_control_points": ({"s"}, {"phi"}),
    "three_full_control_points": (set(P7), set()),
    "three_heights_and_base": ({"s", "omega", "phi", "Cz"}, {"Cx", "Cy", "kappa"}),
}


def _error(result, model, p):
    d = result.parameters[p] - model.true_parameters[p]
    if p == "kappa" and any("modulo pi" in n for n in result.notes):
        return math.remainder(d, math.pi)          # an undirected plane parallel to XZ: kappa modulo pi
    return math.remainder(d, 2 * math.pi) if p in ("omega", "phi", "kappa") else d


@pytest.mark.parametrize("case", list(EXPECTED))
def test_what_is_determined_held_and_conditional(case):
    m = case_scene(case, seed=4)
    r = ao.absolute_orientation(m, m.items)
    determined, held = EXPECTED[case]
    assert set(r.determined) == determined
    assert set(r.held) == held
    assert all(r.status[p] == "conditional" for p in set(P7) - determined - held)
    for p in held:                      # held parameters sit exactly at their stated defaults, with no std
        assert r.parameters[p] == holding.DEFAULTS[p] and math.isnan(r.std[p])
    for p in determined:                # and what is determined is the truth
        assert abs(_error(r, m, p)) < 1e-8 * (1 + abs(m.true_parameters[p])), p
    assert "NOT determined" in r.summary() or not held


@pytest.mark.parametrize("case", ["vertical_plane_parallel_to_XZ", "one_vertical_plane", "one_horizontal_line",
                                  "two_full_control_points", "one_full_control_point"])
def test_conditional_solutions_still_satisfy_the_control(case):
    m = case_scene(case, seed=6)
    r = ao.absolute_orientation(m, m.items)
    X = r.transform(m.coordinates)
    item = m.items[0]
    P = np.array([X[p] for p in item.points])
    if item.kind == "vertical_plane" and item.axis == "XZ":
        assert np.ptp(P[:, 1]) < 1e-9
    elif item.kind == "vertical_plane":
        assert abs(np.linalg.svd(P - P.mean(0))[2][2][2]) < 1e-9    # normal horizontal
    elif item.kind == "horizontal_line":
        assert np.ptp(P[:, 2]) < 1e-9
    else:
        for i in m.items:
            assert np.allclose(X[i.points[0]], i.value, atol=1e-9)


def test_full_control_recovers_all_seven():
    for case in ("three_full_control_points", "base_and_angle_along_Y_apex_origin", "everything"):
        m = case_scene(case, seed=2)
        r = ao.absolute_orientation(m, m.items)
        assert r.determined == list(P7), case
        for p in P7:
            assert abs(_error(r, m, p)) < 1e-8, (case, p)
        X = r.transform(m.model_points)
        assert max(np.linalg.norm(X[k] - m.scene.object_points[k]) for k in X) < 1e-8


def test_agrees_with_the_sequential_cases_on_the_same_conditions():
    for case in ("one_horizontal_plane", "two_nonparallel_vertical_planes", "one_vertical_line"):
        m = case_scene(case, seed=7, noise_sigma=1e-3)
        general = ao.absolute_orientation(m, m.items)
        paper = cases.solve_case(case, m)
        for p in ("omega", "phi"):
            assert general.parameters[p] == pytest.approx(paper.parameters[p], abs=1e-9), (case, p)
            assert general.std[p] == pytest.approx(paper.std[p], rel=1e-5), (case, p)
        assert general.redundancy == paper.redundancy
    m = case_scene("one_known_distance", seed=7, noise_sigma=1e-3)
    assert ao.absolute_orientation(m, m.items).parameters["s"] == pytest.approx(
        planes.scale_from_distances(m, m.items, weighted=True).parameters["s"], rel=1e-10)


@pytest.mark.parametrize("case", ["three_full_control_points", "base_and_angle_along_Y_apex_origin",
                                  "horizontal_plane_and_plane_parallel_to_XZ", "three_heights_and_base"])
def test_errors_agree_with_the_standard_deviations(case):
    z = []
    for seed in range(40):
        m = case_scene(case, seed=seed, noise_sigma=1e-3)
        r = ao.absolute_orientation(m, m.items)
        z += [_error(r, m, p) / r.std[p] for p in r.determined]
    z = np.abs(np.array(z))
    assert len(z) >= 120 and 0.9 <= np.mean(z < 2.0) <= 0.99, np.mean(z < 2.0)


def test_a_plane_parallel_to_XZ_fixes_kappa_modulo_pi_and_says_so():
    m = case_scene("horizontal_plane_and_plane_parallel_to_XZ", seed=0)
    r = ao.absolute_orientation(m, m.items)
    assert any("modulo pi" in n for n in r.notes) and abs(r.parameters["kappa"]) <= math.pi / 2
    assert abs(math.remainder(r.parameters["kappa"] - m.true_parameters["kappa"], math.pi)) < 1e-9


def test_the_side_decides_between_kappa_and_kappa_plus_pi():
    for seed in range(6):
        m = case_scene("everything", seed=seed, noise_sigma=1e-3)
        r = ao.absolute_orientation(m, m.items)
        assert abs(_error(r, m, "kappa")) < 5 * r.std["kappa"]
        side = r.transform(m.model_points["D4"]) - r.transform(m.model_points["D1"])
        assert side[1] > 0


def test_repeated_conditions_are_left_out_and_said():
    m = case_scene("one_horizontal_plane", seed=3, noise_sigma=1e-3)
    deck = m.items[0]
    r = ao.absolute_orientation(m, [deck, replace(deck, name="deck_again")])
    assert any("repeat" in n for n in r.notes)
    assert r.redundancy == ao.absolute_orientation(m, [deck]).redundancy


def test_noisy_parallel_planes_do_not_level():
    m = case_scene("two_parallel_vertical_planes", seed=3, noise_sigma=1e-3)
    r = ao.absolute_orientation(m, m.items)
    assert r.determined == [] and r.determinability.rank == 1


def test_partial_control_point_with_sigmas():
    m = case_scene("three_heights_and_base", seed=5, noise_sigma=1e-3)
    heights = [replace(i, sigma=(None, None, 0.01)) for i in m.items if i.kind == "control_point"]
    base = [i for i in m.items if i.kind == "distance"]
    r = ao.absolute_orientation(m, base + heights)
    assert set(r.determined) == {"s", "omega", "phi", "Cz"}
    assert r.std["Cz"] > ao.absolute_orientation(m, m.items).std["Cz"]    # uncertain heights: a looser Cz


def test_result_api():
    m = case_scene("base_and_angle_along_Y_apex_origin", seed=1, noise_sigma=1e-3)
    r = ao.absolute_orientation(m, m.items)
    assert np.allclose(r.rotation, rotation_opk(r.parameters["omega"], r.parameters["phi"], r.parameters["kappa"]))
    assert r.covariance.shape == (7, 7) and np.allclose(r.covariance, r.covariance.T)
    assert r.std["s"] == pytest.approx(math.sqrt(r.covariance[0, 0]))
    assert set(r.residuals) >= set(m.items[1].points) and r.std_basis == "a priori"
    assert r.initial.keys() == r.parameters.keys() and r.items == tuple(i.name for i in m.items)
    assert "redundancy 1" in r.summary()


def test_initial_similarity_from_points():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(5, 3))
    R = rotation_opk(0.3, -0.2, 2.0)
    X = 2.5 * x @ R.T + np.array([1.0, -2.0, 3.0])
    s, Rs, C = starts.similarity_from_points(x, X)
    assert s == pytest.approx(2.5) and np.allclose(Rs, R) and np.allclose(C, [1, -2, 3])


POINTS = {"a": (0, 0, 0), "b": (1, 0, 0), "c": (2, 0, 0), "d": (0, 1, 0), "a2": (0, 0, 0), "e": (0, 0, 1),
          "nan": (math.nan, 1, 1)}


@pytest.mark.parametrize("items, words", [
    ([], "at least one"),
    (["not an item"], "ControlItem"),
    ([ControlItem("horizontal_plane", ("a", "b", "c"), name="deck")], "collinear"),
    ([ControlItem("vertical_line", ("a", "a2"), name="rod")], "coincide"),
    ([ControlItem("angle", ("a", "b", "c"), value=1.0, name="corner")], "0 or pi"),
    ([ControlItem("distance", ("a", "a2"), value=1.0, name="rod")], "coincide"),
    ([ControlItem("horizontal_plane", ("a", "b", "nan"), name="deck")], "non-finite"),
    ([ControlItem("horizontal_plane", ("a", "b", "zz"), name="deck")], "unknown point id"),
    ([ControlItem("plane", ("a", "b", "c", "d"), name="slab")], "collinear"),
])
def test_bad_input(items, words):
    # a point the model lacks, or a bad coordinate, is the kernel's input error (photolib.leastsquares.errors)
    error = InputError if words in ("non-finite", "unknown point id") else ControlError
    with pytest.raises(error, match=words):
        ao.absolute_orientation(POINTS, items)


def test_every_case_runs_and_never_hides_an_undetermined_parameter():
    for case in CASES:
        m = case_scene(case, seed=9, noise_sigma=1e-3)
        r = ao.absolute_orientation(m, m.items)
        assert set(r.status.values()) <= {"determined", "held", "conditional", "free"}
        assert len(r.determined) <= r.determinability.rank       # determined unit vectors lie in the row space
        undetermined = [p for p in P7 if r.status[p] != "determined"]
        text = r.summary()
        for p in undetermined:
            line = next(l for l in text.splitlines() if l.strip().startswith(f"{p} ="))
            assert "NOT determined" in line or "conditional" in line


def test_high_noise_weak_directions_are_handled_honestly():
    # three nearly collinear control points: the rotation about their line is known worse than MAX_STD
    m = case_scene("three_full_control_points", seed=24, noise_sigma=0.01)
    r = ao.absolute_orientation(m, m.items)
    assert r.parameters["s"] > 0 and r.sigma0 < 3.0
    assert r.held or any("weakly" in n for n in r.notes)
    for p in r.determined:
        assert abs(_error(r, m, p)) < 5 * r.std[p], p
    # a well-conditioned full set stays fully determined at the same noise (C far from the model origin)
    m = case_scene("base_and_angle_along_Y_apex_origin", seed=24, noise_sigma=0.01)
    r = ao.absolute_orientation(m, m.items)
    assert r.determined == list(P7) and not r.held


# --------------------------------------------------------------------------- any attitude

ATTITUDE_CASES = ("three_full_control_points", "base_and_angle_along_Y_apex_origin")    # all seven determined


def _attitudes(n=100, seed=5):
    """n seeded uniformly random rotations (unit quaternions) and four exactly at phi = +-90 degrees."""
    from photolib.model.rotation import opk_from_matrix
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        w, x, y, z = (q := rng.normal(size=4)) / np.linalg.norm(q)
        R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                      [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                      [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        out.append(opk_from_matrix(R))
    return out + [(0.0, np.pi / 2, 0.4), (0.7, np.pi / 2, -2.0), (0.0, -np.pi / 2, 1.1), (-0.3, -np.pi / 2, 3.0)]


@pytest.fixture(scope="module")
def attitude_runs():
    """(case, true parameters, result or the error) for >= 100 attitudes, the cases in turn."""
    from photolib.model.rotation import rotation_opk
    from photolib.simulation.stereo import stereo_model
    bases = {c: case_scene(c, seed=2) for c in ATTITUDE_CASES}
    runs = []
    for n, (omega, phi, kappa) in enumerate(_attitudes()):
        base = bases[ATTITUDE_CASES[n % len(ATTITUDE_CASES)]]
        p = {"s": 0.5 + 0.01 * n, "omega": omega, "phi": phi, "kappa": kappa, "Cx": 1.0, "Cy": -2.0, "Cz": 0.5}
        m = stereo_model(2, scene=base.scene, items=base.items, parameters=p)
        up = rotation_opk(omega, phi, kappa).T @ [0.0, 0.0, 1.0]        # the model's up side
        try:
            runs.append((base.case, p, ao.absolute_orientation(m, m.items, up=up)))
        except ValueError as error:
            runs.append((base.case, p, error))
    return runs


def test_any_attitude_is_recovered_including_phi_90(attitude_runs):
    from photolib.model.rotation import rotation_opk
    failed = []
    for case, p, r in attitude_runs:
        if isinstance(r, Exception):
            failed.append((case, p["phi"], str(r)[:80]))
            continue
        R = rotation_opk(p["omega"], p["phi"], p["kappa"])
        C = np.array([p["Cx"], p["Cy"], p["Cz"]])
        if not (np.abs(r.rotation - R).max() < 1e-9 and abs(r.scale / p["s"] - 1) < 1e-9
                and np.abs(r.translation - C).max() < 1e-8 and r.determined == list(P7)):
            failed.append((case, p["phi"], r.summary()[:80]))
    assert len(attitude_runs) >= 100 and not failed, failed[:3]


def test_at_phi_90_the_result_says_so_and_gives_R(attitude_runs):
    locked = [r for _, p, r in attitude_runs if abs(abs(p["phi"]) - np.pi / 2) < 1e-12]
    assert len(locked) == 4
    for r in locked:
        assert any("phi = +-90" in note for note in r.notes)
        assert "R =" in r.summary()
