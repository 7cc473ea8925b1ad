"""The paper's sequential cases, Eq. (1)-(25) (photolib.sequential)."""
from dataclasses import replace
import math

import numpy as np
import pytest

from photolib.sequential import cases
from photolib.sequential import lines_angles_shapes
from photolib.sequential import planes
from photolib.leastsquares import errors
from photolib.leastsquares.errors import AdjustmentError
from photolib.model.control import ControlError, ControlItem
from photolib.simulation.stereo import case_scene, stereo_model

SOLVABLE = [c for c in cases.CASE_FUNCTIONS if "parallel_vertical" not in c and "parallel_horizontal" not in c
            or "nonparallel" in c]
DETERMINING = [c for c in SOLVABLE if c not in ("one_inclined_plane", "one_inclined_line", "known_angle",
                                                "known_shape_without_dimensions")]


def _true_direction(model, item, kind):
    """A plane's normal or a line's direction from the true object points, in the model frame."""
    P = np.array([model.scene.coordinates[p] for p in item.points])
    Vt = np.linalg.svd(P - P.mean(axis=0))[2]
    return model.true_rotation.T @ (Vt[2] if kind == "normal" else Vt[0])


# --------------------------------------------------------------------------- noise-free recovery

@pytest.mark.parametrize("case", SOLVABLE)
def test_noise_free_recovers_the_truth(case):
    m = case_scene(case, seed=5)
    r = cases.solve_case(case, m)
    truth = cases.case_truth(r, m)
    assert set(truth) == set(r.parameters)
    for k, t in truth.items():
        assert math.remainder(r.parameters[k] - t, 2 * math.pi) == pytest.approx(0.0, abs=1e-10), k
    assert r.redundancy >= 0 and np.allclose(r.rotation @ r.rotation.T, np.eye(3))


@pytest.mark.parametrize("case", ["two_nonparallel_vertical_planes", "one_horizontal_plane", "one_vertical_line",
                                  "two_vertical_lines", "two_nonparallel_horizontal_lines", "known_horizontal_angle"])
def test_levelling_cases_find_the_true_vertical(case):
    m = case_scene(case, seed=8)
    r = cases.solve_case(case, m)
    assert np.allclose(r.rotation[2], m.true_rotation[2], atol=1e-10)     # r3: object Z seen in the model
    assert r.seven == pytest.approx({"omega": m.true_parameters["omega"], "phi": m.true_parameters["phi"]}, abs=1e-10)
    z = np.array([r.apply(m.model_points[p])[2] for p in m.scene.control["deck"].points])
    assert np.ptp(z) < 1e-10                                               # the deck comes out level


def test_one_vertical_plane_makes_it_vertical_but_does_not_level():
    m = case_scene("one_vertical_plane", seed=2)
    r = planes.one_vertical_plane(m, m.items[0])
    n = _true_direction(m, m.items[0], "normal")
    assert abs((r.rotation @ n)[2]) < 1e-10                                # the plane is vertical after Eq. (8)
    axis = np.array([math.cos(r.parameters["beta"]), math.sin(r.parameters["beta"]), 0.0])
    assert abs(axis @ n) < 1e-10                                           # the trace lies in the plane (Fig. 1)
    assert not np.allclose(r.rotation[2], m.true_rotation[2], atol=1e-3)   # ... but the model is not levelled
    assert r.seven == {}


@pytest.mark.parametrize("axis, row", [("XZ", 1), ("YZ", 0)])
def test_plane_parallel_to_a_coordinate_plane(axis, row):
    m = case_scene(f"vertical_plane_parallel_to_{axis}", seed=3)
    r = planes.vertical_plane_parallel(m, m.items[0], axis)
    assert np.allclose(abs(r.rotation[row] @ m.true_rotation[row]), 1.0, atol=1e-12)
    first = "omega" if axis == "XZ" else "phi"
    assert set(r.parameters) == {first, "kappa"} and abs(r.parameters[first]) <= math.pi / 2


def test_one_horizontal_line_single_rotation():
    m = case_scene("one_horizontal_line", seed=4)
    r = lines_angles_shapes.one_horizontal_line(m, m.items[0])
    d = _true_direction(m, m.items[0], "direction")
    assert abs((r.rotation @ d)[2]) < 1e-10                                # the line becomes horizontal
    assert abs(r.constants["rotation_axis"] @ np.r_[d[:2], 0.0]) < 1e-10   # axis normal to its plan
    vertical = {"D1": (0, 0, 0), "D2": (0, 0, 1)}                          # a line along the model z axis
    r = lines_angles_shapes.one_horizontal_line(vertical, ControlItem("horizontal_line", ("D1", "D2")))
    assert abs(abs(r.parameters["tau"]) - math.pi / 2) < 1e-12


def test_scale_plain_and_weighted_means():
    m = stereo_model(6, 0.0)
    base, rod = m.scene.control["base"], m.scene.control["gnomon_length"]
    r = planes.scale_from_distances(m, [base, rod])
    assert r.parameters["s"] == pytest.approx(m.true_parameters["s"], rel=1e-12)
    noisy = stereo_model(6, 1e-3)
    D = [replace_value(base, 1.002, 1e-4), replace_value(rod, 0.49, 0.05)]
    plain = planes.scale_from_distances(noisy, D)
    weighted = planes.scale_from_distances(noisy, D, weighted=True)
    ratios = plain.constants["ratios"]
    assert plain.parameters["s"] == pytest.approx(np.mean(ratios), rel=1e-14)   # Eq. (2) itself
    assert abs(weighted.parameters["s"] - ratios[0]) < abs(plain.parameters["s"] - ratios[0])
    assert weighted.std["s"] < plain.std["s"]


def replace_value(item, value, sigma):
    from dataclasses import replace
    return replace(item, value=value, sigma=sigma)


def test_horizontal_angle_azimuth_fixes_rotation_and_apex():
    m = case_scene("horizontal_angle_side_along_Y_apex_origin", seed=9)
    s = m.true_parameters["s"]
    r = lines_angles_shapes.horizontal_angle_azimuth(m, m.items[0], scale=s)
    assert np.allclose(r.rotation, m.true_rotation, atol=1e-10)
    assert np.allclose(r.translation, m.true_translation, atol=1e-9)
    X = r.apply(np.array([m.model_points[p] for p in m.items[0].points]))
    assert np.allclose(X[0], 0.0, atol=1e-9) and X[1, 1] > 0 and abs(X[1, 0]) < 1e-9   # side on +Y
    rx = lines_angles_shapes.horizontal_angle_azimuth(m, m.scene.control["deck_corner_along_X"], scale=s)
    assert np.allclose(rx.rotation, m.true_rotation, atol=1e-10)       # the other side along +X


def test_shapes_give_the_scale_only_with_a_dimension():
    m = case_scene("known_shape_with_dimensions", seed=1)
    r = lines_angles_shapes.shapes(m, m.items)
    assert r.parameters["s"] == pytest.approx(m.true_parameters["s"], rel=1e-12)
    ball = m.scene.features["boulder"]
    centre = [r.shape_parameters["boulder_sized"][k] for k in ("X0", "Y0", "Z0")]   # in the scaled model frame
    assert np.allclose(centre, m.true_parameters["s"] * _model_centre(m, ball["centre"]), atol=1e-9)
    bare = lines_angles_shapes.shapes(m, [m.scene.control["boulder"], m.scene.control["crater_rim"]])
    assert bare.parameters == {} and bare.redundancy == (8 - 4) + (2 * 8 - 6)


def _model_centre(m, X):
    return m.true_rotation.T @ (X - m.true_translation) / m.true_parameters["s"]


@pytest.mark.parametrize("case, redundancy", [("one_inclined_plane", 6 - 3), ("one_inclined_line", 2 * (4 - 2)),
                                              ("known_angle", 1), ("known_shape_without_dimensions", 8 - 4)])
def test_cases_that_determine_nothing_only_test_the_model(case, redundancy):
    r = cases.solve_case(case, case_scene(case, seed=2, noise_sigma=1e-3))
    assert r.parameters == {} and r.seven == {} and r.redundancy == redundancy
    assert "nothing" in r.determines and np.allclose(r.rotation, np.eye(3))
    assert 0.0 < r.sigma0 < 5.0


# --------------------------------------------------------------------------- closed form vs least squares

@pytest.mark.parametrize("case, n", [("one_vertical_plane", 3), ("vertical_plane_parallel_to_XZ", 3),
                                     ("vertical_plane_parallel_to_YZ", 3), ("two_nonparallel_vertical_planes", 3),
                                     ("one_horizontal_plane", 3), ("one_vertical_line", 2),
                                     ("one_horizontal_line", 2), ("two_nonparallel_horizontal_lines", 2),
                                     ("horizontal_angle_side_along_Y_apex_origin", 3), ("one_known_distance", 2)])
def test_unique_case_closed_form_equals_least_squares(case, n):
    m = case_scene(case, seed=12, noise_sigma=2e-3, n_points=n)
    r = cases.solve_case(case, m)
    assert r.redundancy == 0
    for k, v in r.closed_form.items():
        assert math.remainder(r.parameters[k] - v, 2 * math.pi) == pytest.approx(0.0, abs=1e-10), k


def test_redundant_case_starts_from_the_closed_form_and_improves_it():
    m = case_scene("one_vertical_plane", seed=12, noise_sigma=2e-3)
    r = cases.solve_case("one_vertical_plane", m)
    truth = cases.case_truth(r, m)
    assert r.redundancy == 3 and r.iterations >= 2
    assert all(abs(r.parameters[k] - r.closed_form[k]) < 10 * r.std[k] for k in truth)


# --------------------------------------------------------------------------- statistics over many seeds

@pytest.mark.parametrize("case", DETERMINING)
def test_errors_agree_with_the_standard_deviations(case):
    z, chi2, dof = [], 0.0, 0
    for seed in range(100):
        m = case_scene(case, seed=seed, noise_sigma=1e-3)
        r = cases.solve_case(case, m)
        truth = cases.case_truth(r, m)
        z += [math.remainder(r.parameters[k] - t, 2 * math.pi) / r.std[k] for k, t in truth.items()]
        if r.redundancy:
            chi2, dof = chi2 + r.sigma0 ** 2 * r.redundancy, dof + r.redundancy
    z = np.abs(np.array(z))
    assert 0.9 <= np.mean(z < 2.0) <= 0.99, np.mean(z < 2.0)
    if dof:                                # sum of v'Pv is chi-square with dof degrees of freedom
        assert abs(chi2 / dof - 1.0) < 5 * math.sqrt(2.0 / dof), chi2 / dof


def test_a_posteriori_std_without_a_sigma():
    m = case_scene("one_horizontal_plane", seed=3, noise_sigma=1e-3)
    known = cases.solve_case("one_horizontal_plane", m)
    unknown = planes.horizontal_planes(m.coordinates, m.items)              # a plain mapping: sigma unknown
    assert known.std_basis == "a priori" and unknown.std_basis == "a posteriori"
    assert unknown.parameters == pytest.approx(known.parameters, abs=1e-12)
    assert unknown.std["omega"] == pytest.approx(known.std["omega"] * known.sigma0, rel=1e-6)


def test_up_hint_decides_the_sense_of_the_vertical():
    m = case_scene("one_horizontal_plane", seed=3)
    r = planes.horizontal_planes(m, m.items)
    flipped = planes.horizontal_planes(m, m.items, up=-r.rotation[2])
    assert np.allclose(flipped.rotation[2], -r.rotation[2], atol=1e-10)


def test_summary_reads():
    m = case_scene("two_nonparallel_vertical_planes", seed=1, noise_sigma=1e-3)
    text = cases.solve_case("two_nonparallel_vertical_planes", m).summary()
    assert "Eq. 15-17" in text and "redundancy 6" in text and "omega" in text


# --------------------------------------------------------------------------- bad input

POINTS = {"a": (0, 0, 0), "b": (1, 0, 0), "c": (2, 0, 0), "d": (0, 1, 0), "e": (0, 0, 1), "f": (1, 0, 1),
          "g": (0, 2, 0), "h": (0, 2, 1), "i": (1, 2, 0), "a2": (0, 0, 0), "nan": (math.nan, 0, 0),
          "inf": (0, math.inf, 0), "p1": (0, 0, 0), "p2": (1, 0, 0), "p3": (0, 1, 0), "p4": (1, 1, 0),
          "p5": (0.5, 0.3, 0)}
VP = lambda *ids, name="face", axis="": ControlItem("vertical_plane", ids, name=name, axis=axis)  # noqa: E731
HL = lambda *ids, name="edge": ControlItem("horizontal_line", ids, name=name)                     # noqa: E731

BAD = {
    "collinear plane": (lambda: planes.one_vertical_plane(POINTS, VP("a", "b", "c")), "collinear"),
    "coincident plane": (lambda: planes.one_vertical_plane(POINTS, VP("a", "a2", "b")), "collinear"),
    "coincident line": (lambda: lines_angles_shapes.vertical_lines(POINTS, [ControlItem("vertical_line", ("a", "a2"), name="rod")]),
                        "coincide"),
    "coincident horizontal line": (lambda: lines_angles_shapes.one_horizontal_line(POINTS, HL("a", "a2")), "coincide"),
    "parallel vertical planes": (lambda: planes.vertical_planes(POINTS, [VP("a", "b", "e"), VP("g", "h", "i", name="back")]),
                                 "parallel"),
    "parallel horizontal lines": (lambda: lines_angles_shapes.horizontal_lines(POINTS, [HL("a", "b"), HL("g", "i", name="back")]),
                                  "parallel"),
    "one plane to level": (lambda: planes.vertical_planes(POINTS, [VP("a", "b", "e")]), "at least two"),
    "one line to level": (lambda: lines_angles_shapes.horizontal_lines(POINTS, [HL("a", "b")]), "at least two"),
    "model angle 0 or pi": (lambda: lines_angles_shapes.horizontal_angle_azimuth(
        POINTS, ControlItem("horizontal_angle", ("a", "b", "c"), axis="Y", name="corner")), "0 or pi"),
    "nan coordinate": (lambda: planes.horizontal_planes(POINTS, [ControlItem("horizontal_plane", ("a", "b", "nan"),
                                                                         name="deck")]), "non-finite"),
    "inf coordinate": (lambda: planes.one_vertical_plane(POINTS, VP("a", "inf", "e")), "non-finite"),
    "unknown id": (lambda: lines_angles_shapes.vertical_lines(POINTS, [ControlItem("vertical_line", ("a", "zz"), name="rod")]),
                   "unknown point id 'zz'"),
    "zero model distance": (lambda: planes.scale_from_distances(POINTS, [ControlItem("distance", ("a", "a2"), value=1.0,
                                                                                 name="rod")]), "coincide"),
    "wrong kind": (lambda: planes.one_vertical_plane(POINTS, ControlItem("horizontal_plane", ("a", "b", "d"),
                                                                     name="deck")), "kind"),
    "axis missing": (lambda: planes.vertical_plane_parallel(POINTS, VP("a", "b", "e")), "axis"),
    "side axis missing": (lambda: lines_angles_shapes.horizontal_angle_azimuth(
        POINTS, ControlItem("horizontal_angle", ("a", "b", "d"), name="corner")), "axis"),
    "same plane twice": (lambda: planes.horizontal_planes(POINTS, [ControlItem("horizontal_plane", ("a", "b", "d"),
                                                                           name="deck"),
                                                               ControlItem("horizontal_plane", ("a", "b", "d"),
                                                                           name="deck2")]), "dependent"),
    "coplanar sphere": (lambda: lines_angles_shapes.shapes(POINTS, [ControlItem("sphere", ("p1", "p2", "p3", "p4", "p5"),
                                                               name="ball")]), "plane"),
    "collinear circle": (lambda: lines_angles_shapes.shapes(POINTS, [ControlItem("circle", ("a", "b", "c", "a2"), name="rim")]),
                         "collinear"),
    "negative sigma": (lambda: lines_angles_shapes.vertical_lines(POINTS, [ControlItem("vertical_line", ("a", "e"))], sigma=-1.0),
                       "sigma"),
}


@pytest.mark.parametrize("name", list(BAD))
def test_bad_input_gives_a_clear_error(name):
    call, words = BAD[name]
    with pytest.raises((ControlError, AdjustmentError)) as err:   # bad control, or conditions that cannot be adjusted
        call()
    message = str(err.value)
    assert words in message
    if "sigma" not in name:
        assert "control item" in message or "'" in message      # names the item


@pytest.mark.parametrize("make", [
    lambda: ControlItem("vertical_plane", ("a", "b"), name="face"),                 # too few points
    lambda: ControlItem("vertical_line", ("a",), name="rod"),
    lambda: ControlItem("distance", ("a", "b"), value=0.0, name="rod"),             # zero / negative distance
    lambda: ControlItem("distance", ("a", "b"), value=-2.0, name="rod"),
    lambda: ControlItem("angle", ("a", "b", "d"), value=0.0, name="corner"),        # angle 0 or pi
    lambda: ControlItem("horizontal_angle", ("a", "b", "d"), value=math.pi, name="corner"),
    lambda: ControlItem("distance", ("a", "b"), value=math.nan, name="rod"),
])
def test_bad_items_are_refused_with_their_name(make):
    with pytest.raises(ControlError, match="control item '(face|rod|corner)'"):
        make()


def test_noisy_parallel_planes_are_refused_within_the_noise():
    m = case_scene("two_parallel_vertical_planes", seed=4, noise_sigma=1e-3)
    with pytest.raises(ControlError, match="parallel"):
        cases.solve_case("two_parallel_vertical_planes", m)
    with pytest.raises(ControlError, match="parallel"):
        cases.solve_case("two_parallel_horizontal_lines", case_scene("two_parallel_horizontal_lines", 4, 1e-3))


def test_plain_mean_std_accounts_for_distances_sharing_a_point():
    """Eq. (2): two distances D1-D5 and D5-D2 share D5, so their ratios are correlated.

    The reported standard deviation of the plain mean must match the spread
    of the plain mean over many noisy models (not the independent formula).
    """
    from photolib.simulation.stereo import surface_scene

    scene = surface_scene(0)
    P = scene.object_points
    ids = [("D1", "D5"), ("D5", "D2")]
    items = [ControlItem("distance", pair, float(np.linalg.norm(P[pair[0]] - P[pair[1]])), None,
                         name=f"{pair[0]}-{pair[1]}") for pair in ids]
    z = []
    for seed in range(300):
        model = stereo_model(seed, noise_sigma=1e-3, scene=scene, items=items)
        result = planes.scale_from_distances(model, items, weighted=False)
        z.append((result.parameters["s"] - model.true_parameters["s"]) / result.std["s"])
    assert 0.85 < np.std(z) < 1.15      # independent-ratio formula gave about 0.7


LEVELLING_CASES = ("one_horizontal_plane", "one_vertical_line", "two_nonparallel_vertical_planes",
                   "two_nonparallel_horizontal_lines")


@pytest.mark.parametrize("name", LEVELLING_CASES)
def test_levelling_at_any_attitude_including_phi_90(name):
    """Eq. (15)-(22) level the model at 20 seeded random attitudes and exactly at phi = +-90 degrees."""
    from photolib.model.rotation import opk_from_matrix, rotation_opk
    base = case_scene(name, seed=2)
    rng = np.random.default_rng(11)
    attitudes = []
    for _ in range(20):
        Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        attitudes.append(opk_from_matrix(Q * np.sign(np.linalg.det(Q))))
    attitudes += [(0.4, np.pi / 2, -1.0), (-2.0, -np.pi / 2, 0.3)]
    for omega, phi, kappa in attitudes:
        p = {"s": 1.2, "omega": omega, "phi": phi, "kappa": kappa, "Cx": 0.0, "Cy": 0.0, "Cz": 0.0}
        m = stereo_model(2, scene=base.scene, items=base.items, parameters=p)
        r = cases.solve_case(name, m)
        level = rotation_opk(r.parameters["omega"], r.parameters["phi"], 0.0)[2]      # the model's vertical
        truth = rotation_opk(omega, phi, kappa)[2]
        assert min(np.abs(level - truth).max(), np.abs(level + truth).max()) < 1e-9, (name, phi)
        if abs(abs(phi) - np.pi / 2) < 1e-12:
            assert any("phi = +-90" in note for note in r.notes)


def test_redundancy_curves_count_conditions_minus_unknowns():
    curves = cases.redundancy_curves(["one_horizontal_plane", "one_vertical_line"], (3, 4, 5))
    for case, rows in curves.items():
        assert [r[0] for r in rows] == sorted({r[0] for r in rows})          # repeated counts dropped
        assert all(conditions - unknowns == redundancy for _, conditions, unknowns, redundancy in rows), case
    plane = curves["one_horizontal_plane"]
    assert [r[3] for r in plane] == [n - 3 for n, *_ in plane]            # Eq. (18): n - 1 conditions, omega, phi


def test_a_point_missing_from_the_model_is_an_input_error_naming_the_item():
    """The dense kernel raises its own InputError (photolib.leastsquares.errors), not model.control's ControlError."""
    model = case_scene("one_horizontal_plane", 0)
    points = {k: v for k, v in model.model_points.items() if k != "D6"}
    with pytest.raises(errors.InputError, match="control item 'deck'.*unknown point id 'D6'"):
        cases.solve_case("one_horizontal_plane", replace(model, model_points=points))
