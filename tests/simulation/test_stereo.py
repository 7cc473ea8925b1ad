"""The simulated surface scenes and stereo models (photolib.simulation.stereo)."""
import math

import numpy as np
import pytest

from photolib.simulation import stereo as simulate
from photolib.model.control import MIN_POINTS, ControlItem
from photolib.model.geometry import PARAMETERS
from photolib.model.rotation import is_rotation


def _P(scene, item):
    return np.array([scene.coordinates[p] for p in item.points])


def test_scene_is_reproducible_and_seeded():
    a, b, c = simulate.surface_scene(3), simulate.surface_scene(3), simulate.surface_scene(4)
    assert a.object_points.keys() == b.object_points.keys()
    assert all(np.array_equal(a.object_points[k], b.object_points[k]) for k in a.object_points)
    assert not np.allclose(a.object_points["R1"], c.object_points["R1"])


def test_scene_geometry_matches_its_control():
    sc = simulate.surface_scene(7)
    c = sc.control
    deck = _P(sc, c["deck"])
    assert np.ptp(deck[:, 2]) < 1e-12                                  # horizontal plane
    for k in range(1, 5):
        leg = _P(sc, c[f"leg_{k}"])
        assert np.ptp(leg[:, 0]) < 1e-12 and np.ptp(leg[:, 1]) < 1e-12   # vertical lines
    for name in ("rock_face_1", "rock_face_2"):
        P = _P(sc, c[name])
        n = sc.features[name]["normal"]
        assert abs(n[2]) < 1e-12 and np.ptp(P @ n) < 1e-12               # vertical planes
    assert abs(np.cross(sc.features["rock_face_1"]["normal"], sc.features["rock_face_2"]["normal"])[2]) > 0.5
    assert np.ptp(_P(sc, c["front_panel"])[:, 1]) < 1e-12 and c["front_panel"].axis == "XZ"
    assert np.ptp(_P(sc, c["side_panel"])[:, 0]) < 1e-12 and c["side_panel"].axis == "YZ"
    slab = _P(sc, c["slab"])
    n = sc.features["slab"]["normal"]
    assert np.ptp(slab @ n) < 1e-12 and 0.3 < abs(n[2]) < 0.95        # inclined plane
    strut = _P(sc, c["strut"])
    assert np.linalg.svd(strut - strut.mean(0), compute_uv=False)[1] < 1e-12
    ball = sc.features["boulder"]
    assert np.allclose(np.linalg.norm(_P(sc, c["boulder"]) - ball["centre"], axis=1), ball["radius"])
    assert c["boulder_sized"].value == pytest.approx(ball["radius"])
    rim = sc.features["crater_rim"]
    R = _P(sc, c["crater_rim"])
    assert np.allclose(np.linalg.norm(R - rim["centre"], axis=1), rim["radius"])
    assert np.ptp((R - rim["centre"]) @ rim["normal"]) < 1e-12


def test_known_values_are_true():
    sc = simulate.surface_scene(2)
    c = sc.control
    cams = _P(sc, c["base"])
    assert np.linalg.norm(cams[1] - cams[0]) == pytest.approx(c["base"].value)
    g = _P(sc, c["gnomon_length"])
    assert np.linalg.norm(g[1] - g[0]) == pytest.approx(c["gnomon_length"].value)
    for name in ("deck_corner", "panel_angle", "terrain_angle"):
        P = _P(sc, c[name])
        a, b = P[1] - P[0], P[2] - P[0]
        assert math.acos(a @ b / np.linalg.norm(a) / np.linalg.norm(b)) == pytest.approx(c[name].value)
    side = _P(sc, c["deck_corner_along_Y"])
    assert np.allclose((side[1] - side[0])[[0, 2]], 0.0) and side[1, 1] > side[0, 1]   # along +Y
    assert np.allclose(sc.object_points["D1"], 0.0)                   # the apex is the origin


def test_stereo_model_inverts_eq1_and_adds_the_stated_noise():
    m = simulate.stereo_model(5, noise_sigma=0.01)
    p = m.true_parameters
    assert set(p) == set(PARAMETERS)
    assert 0.2 <= p["s"] <= 5 and abs(p["omega"]) <= 0.6 and abs(p["phi"]) <= 0.6 and abs(p["kappa"]) <= math.pi
    assert is_rotation(m.true_rotation)
    for pid, x in m.true_model_points.items():
        assert np.allclose(m.to_object(x), m.scene.object_points[pid], atol=1e-12)
    for cid, x in m.true_camera_stations.items():
        assert np.allclose(m.to_object(x), m.scene.camera_stations[cid], atol=1e-12)
    noise = np.array([m.model_points[k] - m.true_model_points[k] for k in m.model_points]).ravel()
    assert abs(noise.std() / 0.01 - 1) < 0.1 and abs(noise.mean()) < 0.003
    assert m.coordinates.keys() == m.model_points.keys() | m.camera_stations.keys()


def test_stereo_model_is_reproducible_and_noise_free_when_asked():
    a, b = simulate.stereo_model(11, 0.0), simulate.stereo_model(11, 0.0)
    assert a.true_parameters == b.true_parameters
    assert all(np.array_equal(a.model_points[k], a.true_model_points[k]) for k in a.model_points)
    assert simulate.stereo_model(12).true_parameters != a.true_parameters
    with pytest.raises(ValueError):
        simulate.stereo_model(1, noise_sigma=-1.0)


@pytest.mark.parametrize("name", list(simulate.CASES))
def test_every_case_scene_builds(name):
    m = simulate.case_scene(name, seed=1, noise_sigma=1e-3)
    assert m.case == name and m.items and all(isinstance(i, ControlItem) for i in m.items)
    ids = {p for i in m.items for p in i.points}
    assert ids <= m.coordinates.keys()


def test_case_scene_truncates_to_the_unique_case():
    m = simulate.case_scene("one_vertical_plane", 0, n_points=3)
    assert len(m.items[0].points) == 3
    m = simulate.case_scene("one_vertical_line", 0, n_points=1)       # never below the minimum
    assert len(m.items[0].points) == MIN_POINTS["vertical_line"]
    with pytest.raises(KeyError):
        simulate.case_scene("no_such_case")


def test_extend_plane_puts_new_points_on_the_true_plane():
    scene = simulate.surface_scene(0)
    item = scene.control["rock_face_1"]
    grown_scene, grown = simulate.extend_plane(scene, item, 12, seed=1)
    assert len(grown.points) == 12 and grown.points[:len(item.points)] == item.points
    assert grown_scene.control["rock_face_1"] is grown and scene.control["rock_face_1"] is item
    n = scene.features["rock_face_1"]["normal"]
    P = np.array([grown_scene.object_points[p] for p in grown.points])
    np.testing.assert_allclose((P - P[0]) @ n, 0.0, atol=1e-12)
    with pytest.raises(simulate.ControlError, match="rock_face_1.*at least 3"):
        simulate.extend_plane(scene, item, 2)
