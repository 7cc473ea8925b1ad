"""The landing site's features, built once for both simulators (photolib.simulation.features)."""
import numpy as np

from photolib.simulation import features
from photolib.simulation.mission import simulate_mission
from photolib.simulation.stereo import surface_scene


def test_a_gnomon_is_vertical_with_its_length():
    points, (line, length) = features.gnomon(("a", "b", "c"), (1.0, 2.0, -0.5), (0.0, 0.2, 0.5), ("rod", "rod length"))
    P = np.array([points[p] for p in ("a", "b", "c")])
    assert np.ptp(P[:, 0]) == 0 and np.ptp(P[:, 1]) == 0
    assert line.kind == "vertical_line" and line.points == ("a", "b", "c") and line.name == "rod"
    assert length.kind == "distance" and length.points == ("a", "c") and abs(length.value - 0.5) < 1e-15


def test_points_lie_on_their_shapes():
    centre, normal = np.array([1.0, -2.0, 0.5]), features.unit([0.3, -0.2, 1.0])
    plane = np.array(features.on_plane(centre, normal, [(0.3, -0.1), (-0.5, 0.4)]))
    np.testing.assert_allclose((plane - centre) @ normal, 0.0, atol=1e-15)
    sphere = np.array(features.on_sphere(centre, 0.7, [0.1, 2.0, 4.0], [0.3, -0.2, 1.0]))
    np.testing.assert_allclose(np.linalg.norm(sphere - centre, axis=1), 0.7, rtol=1e-15)
    face = np.array(features.vertical_face((0.0, 1.0), -1.0, (0.6, 0.8, 0.0), [(1.0, 0.5), (-2.0, 1.5)]))
    np.testing.assert_allclose(face[:, :2], [[0.6, 1.8], [-1.2, -0.6]])
    assert abs(features.angle_at(np.zeros(3), [1.0, 0, 0], [0, 2.0, 0]) - np.pi / 2) < 1e-15


def test_both_simulators_build_their_gnomon_here():
    scene = surface_scene(0)
    mission = simulate_mission(0, n_photos=6, n_points=60)
    by_name = {c.name: c for c in mission.control}
    for item, coordinates in ((scene.control["gnomon"], scene.object_points),
                              (by_name["gnomon vertical"], mission.object_points)):
        P = np.array([coordinates[p] for p in item.points])
        assert np.ptp(P[:, 0]) == 0 and np.ptp(P[:, 1]) == 0      # exactly vertical, as features.gnomon builds it
    assert by_name["gnomon length"].value == np.linalg.norm(mission.object_points["gnomon_base"]
                                                           - mission.object_points["gnomon_top"])
