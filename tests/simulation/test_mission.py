"""Simulated surface missions (photolib.simulation.mission)."""
import numpy as np
import pytest

from photolib.model.control import ControlItem
from photolib.simulation.mission import FRAME, mission_arrays, simulate_mission
from photolib.simultaneous.rays import in_front, project, rotation_matrices


@pytest.fixture(scope="module")
def mission():
    return simulate_mission(seed=5)


def position(mission, point_id):
    """Object point or camera station."""
    if point_id in mission.photos:
        return mission.photos[point_id].exterior[3:]
    return mission.object_points[point_id]


def positions(mission, item):
    return np.array([position(mission, p) for p in item.points])


def items(mission, kind):
    found = [c for c in mission.control if c.kind == kind]
    assert found, f"no {kind} control item"
    return found


def test_seeded_reproducibility():
    a, b, c = simulate_mission(seed=11), simulate_mission(seed=11), simulate_mission(seed=12)
    assert a.point_ids == b.point_ids and a.photo_ids == b.photo_ids
    assert np.array_equal(a.xy, b.xy) and np.array_equal(a.photo_index, b.photo_index)
    assert np.array_equal(a.exteriors(), b.exteriors())
    assert [i.value for i in a.control] == [i.value for i in b.control]
    assert not np.array_equal(a.exteriors(), c.exteriors())


def test_observations_are_in_front_inside_the_frame_and_on_two_photos(mission):
    counts = np.bincount(mission.point_index, minlength=len(mission.point_ids))
    assert counts.min() >= 2
    arrays = mission_arrays(mission)
    for k, photo in enumerate(mission.photo_ids):
        rows = arrays.photo_index == k
        points = arrays.object_points[arrays.point_index[rows]]
        exterior = mission.photos[photo].exterior
        assert in_front(exterior, points).all()
        computed = project(exterior, mission.photos[photo].interior, points)
        assert np.allclose(computed, mission.xy_true[rows], atol=1e-15)
        assert np.all(np.abs(computed) <= np.array(FRAME) / 2)
    # no pair (photo, point) twice
    pairs = mission.photo_index * len(mission.point_ids) + mission.point_index
    assert len(np.unique(pairs)) == len(pairs)


def test_noise_has_the_stated_sigma():
    m = simulate_mission(seed=1, n_photos=12, n_points=300)
    z = (m.xy - m.xy_true) / m.sigma_photo
    assert abs(z.std() - 1.0) < 0.05 and abs(z.mean()) < 0.05
    assert np.array_equal(simulate_mission(seed=1, sigma_photo=0.0).xy, simulate_mission(seed=1, sigma_photo=0.0).xy_true)


def test_camera_stations_are_a_convergent_surface_traverse(mission):
    exteriors = mission.exteriors()
    assert np.all(np.abs(exteriors[:, 5] - 1.5) < 0.15)               # about 1.5 m high
    assert np.all(np.abs(exteriors[:, 1]) < np.deg2rad(65))             # far from the phi = 90 deg lock
    R = rotation_matrices(exteriors)
    view = -R[:, 2]                                                     # the camera looks along -z
    to_centre = -exteriors[:, 3:] / np.linalg.norm(exteriors[:, 3:], axis=1, keepdims=True)
    assert np.all(np.einsum("ij,ij->i", view, to_centre) > 0.99)        # towards the scene centre
    distances = np.linalg.norm(mission.points_array()[None] - exteriors[:, None, 3:], axis=2)
    assert 2.0 < distances.min() and distances.max() < 20.0


def test_ids_by_role(mission):
    assert mission.photo_ids[:2] == ("P1", "P2")
    for role in ("gnomon_top", "deck_1", "rock_3", "boulder_1", "rim_1", "marker_1", "strut_2", "boom_1", "t0001"):
        assert role in mission.object_points


def test_control_items_validate_and_cover_every_kind(mission):
    kinds = {c.kind for c in mission.control}
    assert kinds >= {"distance", "vertical_line", "horizontal_plane", "vertical_plane", "plane", "sphere",
                     "circle", "horizontal_angle", "line", "horizontal_line", "angle"}
    assert mission.dropped_control == ()
    for item in mission.control:
        ControlItem(item.kind, item.points, item.value, item.sigma, item.name, item.axis)
        for p in item.points:
            assert p in mission.object_points or p in mission.photos, (item.name, p)
    spheres = items(mission, "sphere")
    assert any(s.value is not None for s in spheres) and any(s.value is None for s in spheres)
    assert any(all(p in mission.photos for p in d.points) for d in items(mission, "distance"))


def test_control_holds_the_true_geometry(mission):
    tol = 1e-12
    for item in items(mission, "distance"):
        a, b = positions(mission, item)
        assert abs(np.linalg.norm(a - b) - item.value) < tol and item.sigma > 0
    for item in items(mission, "horizontal_plane"):
        assert np.ptp(positions(mission, item)[:, 2]) < tol
    for item in items(mission, "vertical_plane"):
        xy = positions(mission, item)[:, :2]
        d = xy - xy[0]
        assert np.abs(d[2:, 0] * d[1, 1] - d[2:, 1] * d[1, 0]).max() < tol    # Eq. (33)
        assert np.ptp(positions(mission, item)[:, 2]) > 0.1
    for item in items(mission, "plane"):
        P = positions(mission, item)
        s = np.linalg.svd(P - P.mean(axis=0), compute_uv=False)
        assert s[2] < tol and s[1] > 0.1
        normal = np.linalg.svd(P - P.mean(axis=0))[2][2]
        assert 0.2 < abs(normal[2]) < 0.95                                      # inclined
    for item in items(mission, "vertical_line"):
        P = positions(mission, item)
        assert np.ptp(P[:, 0]) < tol and np.ptp(P[:, 1]) < tol and np.ptp(P[:, 2]) > 0.3
    for item in items(mission, "horizontal_line"):
        P = positions(mission, item)
        d = P[:, :2] - P[0, :2]
        assert np.ptp(P[:, 2]) < tol and np.abs(d[2:, 0] * d[1, 1] - d[2:, 1] * d[1, 0]).max() < tol
    for item in items(mission, "line"):
        P = positions(mission, item)
        assert np.linalg.norm(np.cross(P[2:] - P[0], P[1] - P[0]), axis=1).max() < tol
        direction = (P[1] - P[0]) / np.linalg.norm(P[1] - P[0])
        assert 0.2 < abs(direction[2]) < 0.95                                   # inclined
    for item in items(mission, "sphere"):
        P = positions(mission, item)
        A = np.column_stack([2 * P, np.ones(len(P))])                           # Eq. (50) linear in a, b, c, d
        abcd = np.linalg.lstsq(A, np.sum(P ** 2, axis=1), rcond=None)[0]
        radius = np.linalg.norm(P - abcd[:3], axis=1)
        assert np.ptp(radius) < 1e-9
        if item.value is not None:
            assert abs(radius[0] - item.value) < 1e-9
    for item in items(mission, "circle"):
        P = positions(mission, item)
        centre = P.mean(axis=0)                                                  # points spread round the rim
        _, s, Vt = np.linalg.svd(P - centre)
        assert s[2] < tol
        assert abs(Vt[2][2]) > np.cos(np.deg2rad(10))                           # roughly horizontal
        A = np.column_stack([2 * (P - P[0]) @ Vt[0], 2 * (P - P[0]) @ Vt[1], np.ones(len(P))])
        uv = np.column_stack([(P - P[0]) @ Vt[0], (P - P[0]) @ Vt[1]])
        sol = np.linalg.lstsq(A, np.sum(uv ** 2, axis=1), rcond=None)[0]
        assert np.ptp(np.linalg.norm(uv - sol[:2], axis=1)) < 1e-9
    for kind in ("angle", "horizontal_angle"):
        for item in items(mission, kind):
            a, b, c = positions(mission, item)
            theta = np.arccos(np.dot(b - a, c - a) / np.linalg.norm(b - a) / np.linalg.norm(c - a))
            assert abs(theta - item.value) < tol and item.sigma > 0
            if kind == "horizontal_angle":
                assert np.ptp([a[2], b[2], c[2]]) < tol


def test_noisy_control_perturbs_observed_values_only():
    exact, noisy = simulate_mission(seed=2), simulate_mission(seed=2, noisy_control=True)
    for a, b in zip(exact.control, noisy.control):
        if a.value is not None and a.sigma is not None:
            assert a.value != b.value and abs(a.value - b.value) < 6 * a.sigma
        else:
            assert a.value == b.value


def test_with_blunder(mission):
    planted, index = mission.with_blunder(17, size=1e-4)
    assert index == 17 and planted.blunders == ((17, 1e-4, 0.0),)
    diff = planted.xy - mission.xy
    assert np.array_equal(np.flatnonzero(np.any(diff != 0, axis=1)), [17])
    assert np.isclose(diff[17, 0], 1e-4) and diff[17, 1] == 0
    assert mission.blunders == ()
    again, random_index = mission.with_blunder()
    assert mission.with_blunder()[1] == random_index and 0 <= random_index < mission.n_observations
    assert np.isclose(np.linalg.norm(again.xy[random_index] - mission.xy[random_index]), 20 * mission.sigma_photo)
    with pytest.raises(IndexError):
        mission.with_blunder(mission.n_observations)


def test_arrays_and_observation_list_agree(mission):
    arrays = mission_arrays(mission)
    K, P = len(arrays.photo_ids), len(arrays.point_ids)
    assert arrays.exteriors.shape == (K, 6) and arrays.interiors.shape == (K, 3)
    assert arrays.object_points.shape == (P, 3) and arrays.xy.shape == (len(arrays.photo_index), 2)
    observations = mission.observations
    assert len(observations) == mission.n_observations
    n = 123
    assert observations[n].photo_id == arrays.photo_ids[arrays.photo_index[n]]
    assert observations[n].point_id == arrays.point_ids[arrays.point_index[n]]
    assert np.array_equal(observations[n].xy, arrays.xy[n])
    coords = mission.photo_coordinates("P2")
    assert len(coords) == np.sum(arrays.photo_index == 1)


def test_true_relative_orientation_reprojects(mission):
    truth = mission.true_relative_orientation("P2", "P3")
    assert abs(np.linalg.norm(truth.exterior_right[3:]) - 1.0) < 1e-15
    X = mission.points_array()
    x = truth.to_model(X)
    assert np.allclose(truth.to_object(x), X, atol=1e-12)
    interior = mission.photos["P3"].interior
    assert np.allclose(project(truth.exterior_right, interior, x),
                       project(mission.photos["P3"].exterior, interior, X), atol=1e-15)
    assert np.allclose(project(np.zeros(6), interior, x), project(mission.photos["P2"].exterior, interior, X),
                       atol=1e-15)


def test_benchmark_scene_small():
    m = simulate_mission(seed=0, n_photos=10, n_points=500, scene="benchmark")
    terrain = [p for p in m.point_ids if p.startswith("t")]
    assert len(terrain) == 500
    assert np.bincount(m.point_index).min() >= 2
    assert np.bincount(m.point_index).mean() > 4
    assert len({c.kind for c in m.control}) == 11


def test_bad_arguments():
    with pytest.raises(ValueError, match="unknown scene"):
        simulate_mission(scene="orbit")
    with pytest.raises(ValueError, match="at least 2 photos"):
        simulate_mission(n_photos=1)
    with pytest.raises(ValueError, match="sigma_photo"):
        simulate_mission(sigma_photo=-1.0)
