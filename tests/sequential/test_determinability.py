"""Which of the seven parameters each control set determines (photolib.sequential.determinability)."""
import json
import math

import numpy as np
import pytest

from photolib.sequential import determinability as dt
from photolib.sequential import paper
from photolib.cli import main
from photolib.model.control import ControlItem
from photolib.model.geometry import PARAMETERS
from photolib.simulation.stereo import case_scene

ROT = ("omega", "phi", "kappa")
LEVEL = ["omega", "phi"]

# case: (rank, determined) -- what the paper says each case fixes
EXPECTED = {
    "one_known_distance": (1, ["s"]),
    "one_vertical_plane": (1, []),                       # a rotation about a horizontal axis, not an object axis
    "vertical_plane_parallel_to_XZ": (2, ["omega", "kappa"]),
    "vertical_plane_parallel_to_YZ": (2, ["phi", "kappa"]),
    "two_nonparallel_vertical_planes": (2, LEVEL),
    "two_parallel_vertical_planes": (1, ["omega"]),       # planes with normal Y: rotation about X
    "one_horizontal_plane": (2, LEVEL),
    "one_inclined_plane": (0, []),
    "one_vertical_line": (2, LEVEL),
    "two_vertical_lines": (2, LEVEL),
    "one_horizontal_line": (1, ["phi"]),                  # the deck edge along X: rotation about Y
    "two_nonparallel_horizontal_lines": (2, LEVEL),
    "two_parallel_horizontal_lines": (1, ["phi"]),
    "one_inclined_line": (0, []),
    "known_angle": (0, []),
    "known_horizontal_angle": (2, LEVEL),
    "known_vertical_angle": (1, ["omega"]),               # the angle lies on the front panel (normal Y)
    "horizontal_angle_side_along_Y_apex_origin": (6, ["omega", "phi", "kappa", "Cx", "Cy", "Cz"]),
    "known_shape_without_dimensions": (0, []),
    "known_shape_with_dimensions": (1, ["s"]),
    "known_circle_with_radius": (1, ["s"]),
    "horizontal_plane_and_vertical_plane": (2, LEVEL),
    "horizontal_plane_and_plane_parallel_to_XZ": (3, ["omega", "phi", "kappa"]),
    "vertical_plane_and_horizontal_line": (2, LEVEL),
    "vertical_plane_containing_horizontal_line": (2, LEVEL),
    "vertical_plane_perpendicular_to_horizontal_line": (1, ["phi"]),    # the same tilt twice
    "base_and_angle_along_Y_apex_origin": (7, list(PARAMETERS)),
    "one_full_control_point": (3, ["Cx", "Cy", "Cz"]),
    "two_full_control_points": (6, ["s", "Cx", "Cy", "Cz"]),
    "three_full_control_points": (7, list(PARAMETERS)),
    "three_heights_and_base": (4, ["s", "omega", "phi", "Cz"]),
    "everything": (7, list(PARAMETERS)),
}
BRIEF_NAMES = ["one_known_distance", "one_vertical_plane", "vertical_plane_parallel_to_XZ",
               "two_nonparallel_vertical_planes", "two_parallel_vertical_planes", "one_horizontal_plane",
               "one_inclined_plane", "one_vertical_line", "one_horizontal_line", "two_nonparallel_horizontal_lines",
               "two_parallel_horizontal_lines", "one_inclined_line", "known_horizontal_angle", "known_vertical_angle",
               "horizontal_angle_side_along_Y_apex_origin", "known_shape_without_dimensions",
               "known_shape_with_dimensions"]


@pytest.fixture(scope="module")
def table():
    return {r["case"]: r for r in paper.paper_cases(seed=0)}


@pytest.mark.parametrize("case", list(EXPECTED))
def test_rank_and_determined_parameters(table, case):
    rank, determined = EXPECTED[case]
    row = table[case]
    assert row["rank"] == rank
    assert row["determined"] == determined
    assert len(row["free"]) == 7 - rank and len(row["fixed"]) == rank
    sv = np.array(row["singular_values"])
    assert len(sv) == 7 and np.all(np.diff(sv) <= 1e-15)
    assert np.all(sv[:rank] > 1e-3) and np.all(sv[rank:] < 1e-12)       # a clear gap, not a tuned threshold


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_ranks_do_not_depend_on_the_scene_seed(seed):
    for case in ("one_vertical_plane", "two_nonparallel_vertical_planes", "one_horizontal_line",
                 "horizontal_angle_side_along_Y_apex_origin", "two_full_control_points"):
        assert paper.analyse_case(case, seed)[0].rank == EXPECTED[case][0]


def test_free_directions_in_words(table):
    assert table["one_vertical_line"]["free"] == [
        "scale", "rotation about Z", "translation along X", "translation along Y", "translation along Z"]
    assert table["one_known_distance"]["free"][:3] == [f"rotation about {a}" for a in "XYZ"]
    assert table["vertical_plane_parallel_to_XZ"]["free"][1] == "rotation about Y"
    assert table["horizontal_angle_side_along_Y_apex_origin"]["free"] == ["scale about the point (0.000, 0.000, 0.000)"]
    assert table["one_full_control_point"]["free"][0].startswith("scale about the point")
    assert table["two_full_control_points"]["free"][0].startswith("rotation about the axis")
    # X and Y free: the vertical axis of the free rotation may pass anywhere, no point is named
    assert table["three_heights_and_base"]["free"] == ["rotation about Z", "translation along X", "translation along Y"]
    assert table["known_shape_with_dimensions"]["fixed"] == ["scale"]


def test_one_vertical_plane_fixes_the_rotation_about_its_horizontal_trace():
    d, m = paper.analyse_case("one_vertical_plane", 0)
    n = m.scene.features["rock_face_1"]["normal"]
    trace = np.cross(n, [0.0, 0.0, 1.0])                   # horizontal, in the plane
    free_rotations = d.null_space[1:4]
    assert np.linalg.norm(trace @ free_rotations) < 1e-9    # that rotation is not free ...
    for axis in (np.array([0.0, 0.0, 1.0]), n):              # ... rotations about Z and about the normal are
        coeffs = np.linalg.lstsq(free_rotations, axis, rcond=None)[0]
        assert np.allclose(free_rotations @ coeffs, axis, atol=1e-9)
    assert 0.0 < d.fixed_fraction[1] < 1.0 and 0.0 < d.fixed_fraction[2] < 1.0 and d.fixed_fraction[3] < 1e-12


def _tilt_axis(d):
    """The unit rotation axis (object frame) of a rank-1 analysis's one fixed direction."""
    assert d.rank == 1
    v = np.linalg.svd(d.jacobian)[2][0]
    assert np.allclose(v[[0, 4, 5, 6]], 0.0, atol=1e-9)      # a pure rotation: no scale, no translation
    return v[1:4] / np.linalg.norm(v[1:4])


@pytest.mark.parametrize("case", ["one_vertical_plane", "one_horizontal_line"])
def test_a_single_vertical_plane_or_horizontal_line_fixes_one_tilt(case):
    # the paper: "no valuable information unless more than one (line or plane) are given"; alone, each
    # fixes exactly one rotation, and its axis is horizontal: a tilt, never the azimuth
    d, _ = paper.analyse_case(case, 0)
    axis = _tilt_axis(d)
    assert abs(axis[2]) < 1e-9 and d.fixed_fraction[3] < 1e-12


def test_a_vertical_plane_and_a_horizontal_line_level_unless_perpendicular():
    plane, m = paper.analyse_case("one_vertical_plane", 0)
    line, _ = paper.analyse_case("one_horizontal_line", 0)
    a, b = _tilt_axis(plane), _tilt_axis(line)
    assert abs(a @ b) < 0.99                                 # two different horizontal tilt axes ...
    both, _ = paper.analyse_case("vertical_plane_and_horizontal_line", 0)
    assert both.rank == 2 and both.determined == LEVEL       # ... level the model
    # the plane perpendicular to the line fixes the very tilt the line fixes: nothing is added
    perp, _ = paper.analyse_case("vertical_plane_perpendicular_to_horizontal_line", 0)
    assert perp.rank == 1 and perp.determined == ["phi"]
    assert abs(abs(_tilt_axis(perp) @ b) - 1.0) < 1e-9
    # the plane containing the line fixes the rotation about the line, the one the line leaves free
    containing, _ = paper.analyse_case("vertical_plane_containing_horizontal_line", 0)
    assert containing.rank == 2 and containing.determined == LEVEL


@pytest.mark.parametrize("seed", [1, 2])
def test_plane_and_line_pairs_do_not_depend_on_the_seed(seed):
    for case in ("vertical_plane_and_horizontal_line", "vertical_plane_perpendicular_to_horizontal_line",
                 "two_nonparallel_vertical_planes", "two_nonparallel_horizontal_lines"):
        d, _ = paper.analyse_case(case, seed)
        assert (d.rank, d.determined) == EXPECTED[case], case


def test_free_directions_are_symmetries_of_the_control():
    """Moving the true scene along a free direction keeps the conditions; along a fixed one it breaks them."""
    from photolib.model.rotation import rotation_about_line
    d, m = paper.analyse_case("one_horizontal_line", 0)
    P = np.array([m.scene.object_points[p] for p in m.items[0].points])
    for axis, kept in (((0, 0, 1), True), ((1, 0, 0), True), ((0, 1, 0), False)):   # the line runs along X
        Q = P @ rotation_about_line(axis, 0.3).T
        assert (np.ptp(Q[:, 2]) < 1e-12) == kept


def test_the_reference_point_is_the_control_point_centroid():
    d, _ = paper.analyse_case("one_full_control_point", 0)
    m = case_scene("one_full_control_point", 0)
    assert np.allclose(d.origin, m.scene.object_points["T01"])
    assert d.determined == ["Cx", "Cy", "Cz"]          # with O at the point, translations are not mixed in


def test_analyse_accepts_items_directly():
    sc = case_scene("one_vertical_line", 0).scene
    d = dt.analyse([sc.control["gnomon"], sc.control["base"]], sc.object_points, sc.camera_stations)
    assert d.rank == 3 and d.determined == ["s", "omega", "phi"]
    d = dt.analyse(ControlItem("horizontal_plane", ("D1", "D2", "D4")), sc.object_points)
    assert d.rank == 2


def test_analyse_bad_input():
    from photolib.model.control import ControlError
    pts = {"a": (0, 0, 0), "b": (1, 0, 0), "c": (0, 1, math.nan)}
    with pytest.raises(ControlError, match="unknown point id 'zz'"):
        dt.analyse([ControlItem("horizontal_plane", ("a", "b", "zz"), name="deck")], pts)
    with pytest.raises(ControlError, match="non-finite"):
        dt.analyse([ControlItem("horizontal_plane", ("a", "b", "c"), name="deck")], pts)
    with pytest.raises(ControlError, match="ControlItem"):
        dt.analyse(["deck"], pts)


def test_equivalences_and_claims():
    checks = {c["claim"]: c for c in paper.equivalences(seed=0)}
    contains = checks.pop("a horizontal line = a vertical plane CONTAINING it")
    assert not contains["holds"] and contains["sense"] == "same rank, different fixed subspace"
    assert contains["ranks"] == [1, 1] and contains["subspace_gap"] > 0.5
    perpendicular = checks["a horizontal line = the vertical plane PERPENDICULAR to it"]
    assert perpendicular["sense"] == "same rank and the same fixed subspace"
    for claim, c in checks.items():
        assert c["holds"], claim
    assert checks["one vertical line = two non-parallel vertical planes"]["ranks"] == [2, 2]
    assert len(checks) >= 15


def test_cli_json_table(capsys):
    assert main(["determinability", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    by_case = {r["case"]: r for r in rows}
    assert set(BRIEF_NAMES) <= set(by_case)
    for r in rows:
        assert {"case", "rank", "determined", "free", "singular_values"} <= set(r)
        assert set(r["determined"]) <= set(PARAMETERS) and all(isinstance(w, str) for w in r["free"])
    assert by_case["vertical_plane_parallel_to_XZ"]["determined"] == ["omega", "kappa"]


def test_cli_text_table(capsys):
    assert main(["determinability", "--equivalences"]) == 0
    out = capsys.readouterr().out
    assert "one_vertical_plane" in out and "rank" in out and "CONTAINING" in out


def test_fixed_subspaces_and_their_gap():
    d, _ = paper.analyse_case("one_horizontal_plane", 0)
    F = dt.fixed_subspace(d.jacobian, d.rank)
    assert F.shape == (7, 2) and np.allclose(F.T @ F, np.eye(2), atol=1e-12)
    assert dt.subspace_gap(F, F @ np.array([[0.6, -0.8], [0.8, 0.6]])) < 1e-12      # the same plane, another basis
    e = np.eye(7)
    assert abs(dt.subspace_gap(e[:, [1]], e[:, [2]]) - 1.0) < 1e-12 and dt.subspace_gap(e[:, [1]], e[:, [1, 2]]) == 1.0
    with pytest.raises(dt.InputError, match="shape"):
        dt.fixed_subspace(np.zeros((3, 6)), 1)
