"""The cylinder (a pipe, a mast): a shape kind added as one row of the kinds table and its conditions.

A simulated bundle with a mast of known axis and radius: noise-free photo
coordinates give back the axis and the radius, a known radius fixes the
scale, the datum matrix of the cylinder is tangent to its internal
conditions, bad points are refused by name, and the sequential system says
that the cylinder is a kind of the simultaneous system only.
"""
import numpy as np
import pytest

from photolib import conditions
from photolib.leastsquares import terms
from photolib.model.control import ControlError, ControlItem
from photolib.model.kinds import KIND_TABLE
from photolib.sequential.absolute_orientation import absolute_orientation
from photolib.simulation.mission import simulate_mission
from photolib.simultaneous import datum, shapes
from photolib.simultaneous.bundle import Bundle
from photolib.simultaneous.rays import project

RADIUS = 0.15


def _mast(mission):
    """A leaning mast among the terrain points: axis point a (a.d = 0), unit direction d, its points."""
    centre = np.mean(np.array(list(mission.object_points.values())), axis=0)
    d = np.array([0.15, -0.1, 1.0])
    d /= np.linalg.norm(d)
    e1 = np.cross(d, [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(d, e1)
    t = np.linspace(0.0, 2 * np.pi, 12, endpoint=False) + 0.3
    height = np.linspace(0.1, 1.2, 12)
    points = centre + np.outer(height, d) + RADIUS * (np.outer(np.cos(t), e1) + np.outer(np.sin(t), e2))
    a = centre - (centre @ d) * d
    return a, d, points


@pytest.fixture(scope="module")
def scene():
    m = simulate_mission(9, n_photos=4, n_points=30, sigma_photo=0.0)
    a, d, mast = _mast(m)
    truth = {q: np.asarray(m.object_points[q], dtype=float) for q in m.point_ids}
    truth.update({f"m{i}": X for i, X in enumerate(mast)})
    return m, a, d, truth


def _bundle(scene, items, control_points=True, rng=None):
    """Noise-free photo coordinates of every point on every photo that sees it; start values off by 1 cm."""
    m, _, _, truth = scene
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
        xy = project(photo.exterior, photo.interior, X)
        for q, uv in zip(ids, xy):
            b.add_photo_coordinates(pid, q, uv, 1e-6)
    if control_points:
        for q in _spread([q for q in ids if q not in MAST], truth):
            b.add_control(ControlItem("control_point", (q,), value=tuple(truth[q]), name=f"cp {q}"))
    for item in items:
        b.add_control(item)
    return b


MAST = tuple(f"m{i}" for i in range(12))


def _spread(ids, truth):
    """Three exact control points far apart and far from one line: the datum, with no defect."""
    X = np.array([truth[q] for q in ids])
    first = int(np.argmax(np.linalg.norm(X - X.mean(axis=0), axis=1)))
    second = int(np.argmax(np.linalg.norm(X - X[first], axis=1)))
    axis = (X[second] - X[first]) / np.linalg.norm(X[second] - X[first])
    off = X - X[first]
    third = int(np.argmax(np.linalg.norm(off - np.outer(off @ axis, axis), axis=1)))
    return [ids[first], ids[second], ids[third]]


def _axis(values):
    """(a, d) with d of positive Z: the same axis whatever the sign of d."""
    a, d = values[:3], values[3:6]
    return a, d * np.sign(d[2])


def test_the_cylinder_is_one_row_of_the_table():
    row = KIND_TABLE["cylinder"]
    assert row.shape.size == 7 and row.shape.units == ("length",) * 3 + ("1",) * 3 + ("length",)
    assert row.sequential == () and row.shape.fit == "conditions" and row.min_points == 6


def test_noise_free_photos_give_back_the_axis_and_the_radius(scene):
    _, a, d, truth = scene
    result = _bundle(scene, [ControlItem("cylinder", MAST, name="mast")]).adjust()
    values = result.shapes["mast"]
    got_a, got_d = _axis(values)
    np.testing.assert_allclose(got_d, d, atol=1e-9)
    np.testing.assert_allclose(got_a, a, atol=1e-8)
    r, sigma = result.shape_radius("mast")
    assert abs(r - RADIUS) < 1e-9 and sigma > 0
    assert result.covariance("mast").shape == (7, 7)
    for q in MAST:
        np.testing.assert_allclose(result.points[q], truth[q], atol=1e-8)
    assert result.max_misclosure < 1e-9


def test_a_known_radius_fixes_the_scale(scene):
    """Without control points: the radius unknown leaves the seven parameters of Eq. (1) free; known (observed
    or exact) it fixes the scale, defect 6."""
    free = _bundle(scene, [ControlItem("cylinder", MAST, name="mast")], control_points=False).adjust()
    assert free.datum.defect == 7 and free.datum.status["scale"] == "free"
    for sigma in (0.001, None):
        known = _bundle(scene, [ControlItem("cylinder", MAST, value=RADIUS, sigma=sigma, name="mast")],
                        control_points=False).adjust()
        assert known.datum.defect == 6 and known.datum.status["scale"] == "fixed"
        assert abs(known.shape_radius("mast")[0] - RADIUS) < 1e-9
        assert all(known.datum.status[t] == "free" for t in ("rotation about X", "rotation about Y",
                                                                "rotation about Z"))


def test_the_generic_fit_finds_the_cylinder_from_its_points(scene):
    _, a, d, truth = scene
    X = np.array([truth[q] for q in MAST])
    got_a, got_d = _axis(shapes.start_values("cylinder", X, "mast"))
    np.testing.assert_allclose(got_d, d, atol=1e-9)
    np.testing.assert_allclose(got_a, a, atol=1e-8)


def test_the_datum_matrix_of_a_cylinder_is_tangent_to_its_conditions(scene):
    """The similarity of Eq. (1) keeps a point on the cylinder and the axis conditions: J G = 0."""
    _, a, d, truth = scene
    X = np.array([truth[q] for q in MAST])
    values = np.r_[a, d, RADIUS]
    P = terms.Parameters(np.zeros((0, 6)), X, values[None, :], shape_kinds=["cylinder"],
                         shape_units=[KIND_TABLE["cylinder"].shape.units])
    G = datum.datum_matrix(P)
    _, J = conditions.evaluate("cylinder_axis", values[None, :])
    assert np.abs(J["cylinder"][0] @ G["shape"][0]).max() < 1e-12
    _, J = conditions.evaluate("cylinder", X, np.broadcast_to(values, (len(X), 7)))
    moved = (J["point_j"] @ G["point"]) + (J["cylinder"] @ G["shape"][0])
    assert np.abs(moved).max() < 1e-12


@pytest.mark.parametrize("points, words", [
    (np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [2, 1, 0], [0, 3, 0]], float), "lie on a plane"),
    (np.outer(np.arange(7.0), [1.0, 2.0, 0.5]), "lie on a line"),
])
def test_points_that_determine_no_cylinder_are_refused_by_name(points, words):
    with pytest.raises(ControlError, match=f"mast: the points {words}: they determine no cylinder"):
        shapes.start_values("cylinder", points, "mast")


def test_too_few_points_are_refused_by_name(scene):
    with pytest.raises(ControlError, match=r"'mast' \(cylinder\): too few points: needs at least 6, got 5"):
        ControlItem("cylinder", MAST[:5], name="mast")
    with pytest.raises(ControlError, match="mast: a cylinder needs at least 6 points, got 5"):
        shapes.start_values("cylinder", np.array([scene[3][q] for q in MAST[:5]]), "mast")


def test_the_sequential_system_names_the_cylinder_simultaneous_only(scene):
    _, _, _, truth = scene

    class Model:
        model_points, camera_stations, sigma = {q: truth[q] for q in MAST}, {}, None
    with pytest.raises(ControlError, match="a cylinder is a kind of the simultaneous system only"):
        absolute_orientation(Model, [ControlItem("cylinder", MAST, name="mast")])


def test_initial_values_skip_the_cylinder_in_the_sequential_orientation(scene):
    """The start of the bundle (photolib.simultaneous.initial_values) leaves the cylinder out of the sequential
    absolute orientation, says so, and the bundle still gives back the axis and the radius."""
    m, a, d, truth = scene
    b = Bundle()
    for pid in m.photo_ids:
        photo = m.photos[pid]
        b.add_photo(pid, photo.interior[0], photo.interior[1:])
    X = np.array(list(truth.values()))
    for q in truth:
        b.add_point(q)
    for pid in m.photo_ids:
        photo = m.photos[pid]
        for q, uv in zip(truth, project(photo.exterior, photo.interior, X)):
            b.add_photo_coordinates(pid, q, uv, 1e-6)
    b.add_control(ControlItem("cylinder", MAST, value=RADIUS, name="mast"))
    report = b.initial_values()
    assert any("mast: a cylinder is a kind of the simultaneous system only" in s
               for s in report["absolute_orientation_skipped"])
    result = b.adjust()
    assert abs(result.shape_radius("mast")[0] - RADIUS) < 1e-9
