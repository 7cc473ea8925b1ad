"""The rectangle and the square: discrete shapes added as rows of the kinds table and their conditions.

A simulated bundle with a tilted solar panel (a rectangle A, B, C, D) and a
square hatch: noise-free photo coordinates give back corners that hold the
shape exactly, known sides fix the scale (the paper's "known shape without /
with dimensions": nothing / the scale of the seven parameters), bad input is
refused by name, and the sequential system names them simultaneous only.
"""
import numpy as np
import pytest

from photolib.model.control import ControlError, ControlItem
from photolib import conditions
from photolib.model.kinds import KIND_TABLE, valued_condition
from photolib.project import validate
from photolib.project.checks import Errors, ProjectError
from photolib.project.control_fields import control_items
from photolib.sequential.absolute_orientation import absolute_orientation
from photolib.simulation.mission import simulate_mission
from photolib.simultaneous.bundle import Bundle
from photolib.simultaneous.bundle_terms import BundleError
from photolib.simultaneous.rays import project

SIDES = (1.2, 0.8)
HATCH = 0.5
PANEL = ("A", "B", "C", "D")
SQUARE = ("H1", "H2", "H3", "H4")


def _corners(centre, sides, tilt):
    """Corners A, B, C, D in order of a rectangle of the given sides, tilted about its first side."""
    e1 = np.array([0.9, 0.3, 0.1])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross([0.0, 0.0, 1.0], e1)
    e2 = np.cos(tilt) * e2 / np.linalg.norm(e2) + np.sin(tilt) * np.cross(e1, e2 / np.linalg.norm(e2))
    A = centre - 0.5 * (sides[0] * e1 + sides[1] * e2)
    B = A + sides[0] * e1
    C = B + sides[1] * e2
    return np.array([A, B, C, A - B + C])


@pytest.fixture(scope="module")
def scene():
    m = simulate_mission(9, n_photos=4, n_points=30, sigma_photo=0.0)
    centre = np.mean(np.array(list(m.object_points.values())), axis=0)
    truth = {q: np.asarray(m.object_points[q], dtype=float) for q in m.point_ids}
    truth.update(zip(PANEL, _corners(centre + [0.0, 0.0, 0.4], SIDES, 0.5)))
    truth.update(zip(SQUARE, _corners(centre + [0.8, -0.5, 0.2], (HATCH, HATCH), -0.3)))
    return m, truth


def _bundle(scene, items, control_points=True, rng=None):
    """Noise-free photo coordinates of every point on every photo; start values off by 1 cm."""
    m, truth = scene
    rng = rng or np.random.default_rng(3)
    b = Bundle()
    for pid in m.photo_ids:
        photo = m.photos[pid]
        b.add_photo(pid, photo.interior[0], photo.interior[1:], exterior=photo.exterior)
    ids = list(truth)
    X = np.array([truth[q] for q in ids])
    for q, x in zip(ids, X):
        b.add_point(q, x + rng.normal(0, 0.01, 3))
    for pid in m.photo_ids:
        photo = m.photos[pid]
        for q, uv in zip(ids, project(photo.exterior, photo.interior, X)):
            b.add_photo_coordinates(pid, q, uv, 1e-6)
    if control_points:
        for q in _spread(m.point_ids, truth):
            b.add_control(ControlItem("control_point", (q,), value=tuple(truth[q]), name=f"cp {q}"))
    for item in items:
        b.add_control(item)
    return b


def _spread(ids, truth):
    """Three exact control points far apart and far from one line: the datum, with no defect."""
    X = np.array([truth[q] for q in ids])
    first = int(np.argmax(np.linalg.norm(X - X.mean(axis=0), axis=1)))
    second = int(np.argmax(np.linalg.norm(X - X[first], axis=1)))
    axis = (X[second] - X[first]) / np.linalg.norm(X[second] - X[first])
    off = X - X[first]
    third = int(np.argmax(np.linalg.norm(off - np.outer(off @ axis, axis), axis=1)))
    return [ids[first], ids[second], ids[third]]


def _sides(points, ids):
    A, B, C, D = (np.asarray(points[q]) for q in ids)
    return np.linalg.norm(B - A), np.linalg.norm(C - B), A - B + C - D, (B - A) @ (C - B)


def test_the_rectangle_and_the_square_are_rows_of_the_table():
    for name in ("rectangle", "square"):
        row = KIND_TABLE[name]
        assert row.exact_points == 4 and row.shape is None and row.value == "optional"
        assert row.sequential == () and not row.constraint   # sides observed, or exact without a sigma
        observed = [size for _, role, size in conditions.spec(valued_condition(name))["blocks"] if role == "observation"]
        assert observed == [row.values] == [2 if name == "rectangle" else 1]


def test_noise_free_photos_hold_the_rectangle_and_the_square_exactly(scene):
    _, truth = scene
    items = [ControlItem("rectangle", PANEL, name="panel"), ControlItem("square", SQUARE, name="hatch")]
    result = _bundle(scene, items).adjust()
    a, b, parallelogram, right = _sides(result.points, PANEL)
    assert np.abs(parallelogram).max() < 1e-10 and abs(right) < 1e-10
    assert abs(a - SIDES[0]) < 1e-8 and abs(b - SIDES[1]) < 1e-8
    a, b, parallelogram, right = _sides(result.points, SQUARE)
    assert np.abs(parallelogram).max() < 1e-10 and abs(right) < 1e-10 and abs(a - b) < 1e-10
    for q in PANEL + SQUARE:
        np.testing.assert_allclose(result.points[q], truth[q], atol=1e-8)


@pytest.mark.parametrize("sigma", [0.001, None])
def test_known_sides_fix_the_scale(scene, sigma):
    """Without control points: a rectangle leaves the seven parameters of Eq. (1) free; its sides (observed
    or exact) fix the scale, defect 6; so does a square's side."""
    free = _bundle(scene, [ControlItem("rectangle", PANEL, name="panel")], control_points=False).adjust()
    assert free.datum.defect == 7 and free.datum.status["scale"] == "free"
    for item in (ControlItem("rectangle", PANEL, value=list(SIDES), sigma=sigma, name="panel"),
                 ControlItem("square", SQUARE, value=HATCH, sigma=sigma, name="hatch")):
        known = _bundle(scene, [item], control_points=False).adjust()
        assert known.datum.defect == 6 and known.datum.status["scale"] == "fixed"
        a, b, _, _ = _sides(known.points, PANEL)
        assert abs(a - SIDES[0]) < 1e-8 and abs(b - SIDES[1]) < 1e-8


def test_the_sequential_system_names_them_simultaneous_only(scene):
    _, truth = scene

    class Model:
        model_points, camera_stations, sigma = {q: truth[q] for q in PANEL}, {}, None
    with pytest.raises(ControlError, match="a rectangle is a kind of the simultaneous system only"):
        absolute_orientation(Model, [ControlItem("rectangle", PANEL, name="panel")])


def test_three_points_are_refused_by_name():
    with pytest.raises(ControlError, match=r"'panel' \(rectangle\): needs exactly 4 point ids, got 3"):
        ControlItem("rectangle", PANEL[:3], name="panel")


def test_a_negative_side_is_refused_by_name():
    with pytest.raises(ControlError, match=r"'hatch' \(square\): a known length must be positive, got -0.5"):
        ControlItem("square", SQUARE, value=-0.5, name="hatch")
    with pytest.raises(ControlError, match=r"'panel' \(rectangle\): a known length must be positive, got -0.8"):
        ControlItem("rectangle", PANEL, value=[1.2, -0.8], name="panel")
    with pytest.raises(ControlError, match=r"'panel' \(rectangle\): value 'wide' is not a number"):
        ControlItem("rectangle", PANEL, value="wide", name="panel")


def test_collinear_corners_are_refused_by_name(scene):
    m, truth = scene
    line = dict(truth)
    line.update({q: truth["A"] + k * np.array([0.3, 0.1, 0.0]) for k, q in enumerate(PANEL)})
    b = _bundle((m, line), [ControlItem("rectangle", PANEL, name="panel")], rng=np.random.default_rng(0))
    for q in PANEL:
        b.points[q]["approximate"] = line[q]
    with pytest.raises(BundleError, match="'panel' .*corners A, B, C, D lie on one line: they make no rectangle"):
        b.adjust()


def test_a_wrong_number_of_sides_is_refused_by_name():
    with pytest.raises(ControlError, match=r"'panel' \(rectangle\): needs 2 numbers as its value, got \[1.2, 0.8, 0.5\]"):
        ControlItem("rectangle", PANEL, value=[1.2, 0.8, 0.5], name="panel")
    with pytest.raises(ControlError, match=r"'hatch' \(square\): needs one number as its value, got \[0.5, 0.5\]"):
        ControlItem("square", SQUARE, value=[0.5, 0.5], name="hatch")
    with pytest.raises(ControlError, match=r"'panel' \(rectangle\): needs one standard deviation or one per value"):
        ControlItem("rectangle", PANEL, value=[1.2, 0.8], sigma=[0.001, 0.002, 0.003], name="panel")


def _project_control(raw, length="mm"):
    errors = Errors("test")
    units = validate._units(errors, {"units": {"length": length, "photo_length": "mm", "angle": "deg"}})
    items, _ = control_items(errors, {"control": [raw]}, units, set(PANEL), set())
    return items, errors


def test_a_project_file_gives_the_sides_as_a_list_in_its_length_unit():
    items, errors = _project_control({"type": "rectangle", "points": list(PANEL), "value": [1200, 800],
                                      "sigma": 2, "name": "panel"})
    assert errors.count == 0
    np.testing.assert_allclose(items[0].value, SIDES)
    assert abs(items[0].sigma - 0.002) < 1e-15
    _, errors = _project_control({"type": "rectangle", "points": list(PANEL), "value": 1200, "name": "panel"})
    with pytest.raises(ProjectError, match="panel.*field 'value' of a rectangle must be a list of 2 numbers"):
        errors.raise_if_any()
    _, errors = _project_control({"type": "rectangle", "points": list(PANEL), "value": [1200, -800], "name": "panel"})
    with pytest.raises(ProjectError, match="panel"):
        errors.raise_if_any()
