"""Projection, relative orientation, resection and intersection (photolib.simultaneous)."""
import dataclasses

import numpy as np
import pytest

from photolib.simultaneous import intersection
from photolib.simultaneous import rays
from photolib.simultaneous import relative
from photolib.simultaneous import resection
from photolib.generated.collinearity import collinearity
from photolib.simulation.mission import look_at, simulate_mission
from photolib.model.rotation import rotation_opk

INTERIOR = np.array([0.035, 0.0001, -0.00015])


def noise_free(mission):
    return dataclasses.replace(mission, xy=mission.xy_true)


def true_coords(mission, photo_id):
    return noise_free(mission).photo_coordinates(photo_id)


@pytest.fixture(scope="module")
def mission():
    return simulate_mission(seed=3)


# ----------------------------------------------------------------------------
# sign conventions

def test_camera_looks_along_minus_z_and_image_is_positive():
    exterior = np.zeros(6)
    points = np.array([[0.1, 0.2, -2.0], [0.1, 0.2, 2.0]])
    xy = rays.project(exterior, INTERIOR, points)
    f, x0, y0 = INTERIOR
    # x = x0 - f U/W with W = -2: a point right of and above the axis images right and up
    assert np.allclose(xy[0], [x0 + f * 0.1 / 2.0, y0 + f * 0.2 / 2.0], rtol=0, atol=1e-15)
    assert rays.in_front(exterior, points).tolist() == [True, False]


def test_project_is_minus_generated_misclosure_and_matches_rotation():
    rng = np.random.default_rng(0)
    exterior = np.concatenate([rng.uniform(-0.5, 0.5, 3), rng.uniform(-2, 2, 3)])
    points = rng.uniform(-5, 5, (20, 3))
    F, _ = collinearity(exterior, points, np.zeros(2), INTERIOR)
    xy = rays.project(exterior, INTERIOR, points)
    assert np.array_equal(xy, -F)
    U, V, W = (rotation_opk(*exterior[:3]) @ (points - exterior[3:]).T)
    assert np.allclose(xy[:, 0], INTERIOR[1] - INTERIOR[0] * U / W, atol=1e-15)
    assert np.allclose(xy[:, 1], INTERIOR[2] - INTERIOR[0] * V / W, atol=1e-15)
    assert np.array_equal(rays.in_front(exterior, points), W < 0)


def test_look_at_target_images_at_principal_point():
    exterior = look_at((3.0, -8.0, 1.5), (0.0, 0.0, 0.3))
    target = np.array([[0.0, 0.0, 0.3]])
    assert rays.in_front(exterior, target)[0]
    assert np.allclose(rays.project(exterior, INTERIOR, target)[0], INTERIOR[1:], atol=1e-15)
    above = np.array([[0.0, 0.0, 1.3]])        # higher in object space: up (+y) in the photo
    assert rays.project(exterior, INTERIOR, above)[0, 1] > INTERIOR[2]


# ----------------------------------------------------------------------------
# relative orientation

def test_relative_orientation_noise_free_recovers_the_model(mission):
    left, right = "P1", "P2"
    ro = relative.relative_orientation(true_coords(mission, left), true_coords(mission, right),
                                mission.photos[left].interior, mission.photos[right].interior, pair=(left, right))
    truth = mission.true_relative_orientation(left, right)
    assert np.array_equal(ro.exterior_left, np.zeros(6))
    assert abs(np.linalg.norm(ro.base) - 1.0) < 1e-15
    assert np.allclose(ro.exterior_right, truth.exterior_right, rtol=0, atol=1e-12)
    R_rel = rotation_opk(*ro.exterior_right[:3])
    R_true = rotation_opk(*mission.photos[right].exterior[:3]) @ rotation_opk(*mission.photos[left].exterior[:3]).T
    assert np.abs(R_rel - R_true).max() < 1e-12
    model = np.array([ro.model_points[i] for i in ro.point_ids])
    true_points = np.array([mission.object_points[i] for i in ro.point_ids])
    size = np.ptp(true_points, axis=0).max()
    assert np.abs(truth.to_object(model) - true_points).max() < 1e-9 * size
    assert np.abs(ro.residuals).max() < 1e-15
    assert ro.redundancy == len(ro.point_ids) - 5
    assert len(ro.point_ids) > 50


def test_relative_orientation_from_initial_values_with_five_points(mission):
    left, right = "P2", "P3"
    truth = mission.true_relative_orientation(left, right)
    cl, cr = true_coords(mission, left), true_coords(mission, right)
    ids = ["t0001", "deck_1", "rock_2", "gnomon_top", "boulder_3", "rim_2", "t0010"]
    ids = [i for i in ids if i in cl and i in cr][:5]
    start = truth.exterior_right + np.array([0.02, -0.02, 0.01, 0.05, 0.05, -0.05])
    ro = relative.relative_orientation({i: cl[i] for i in ids}, {i: cr[i] for i in ids},
                                INTERIOR, INTERIOR, initial=start)
    assert ro.redundancy == 0 and np.isnan(ro.sigma0)
    assert np.allclose(ro.exterior_right, truth.exterior_right, atol=1e-9)


def test_relative_orientation_with_noise_has_sigma0_near_one():
    sigma0 = []
    for seed in range(4):
        m = simulate_mission(seed=seed)
        for left, right in (("P1", "P2"), ("P3", "P4")):
            ro = relative.relative_orientation(m.photo_coordinates(left), m.photo_coordinates(right),
                                        INTERIOR, INTERIOR, sigma=m.sigma_photo)
            truth = m.true_relative_orientation(left, right)
            assert np.abs(ro.exterior_right - truth.exterior_right).max() < 0.01
            sigma0.append(ro.sigma0)
    assert 0.8 < np.mean(sigma0) < 1.2
    assert 0.6 < min(sigma0) and max(sigma0) < 1.4


def test_relative_orientation_sigma_none_gives_rms_in_metres(mission):
    ro = relative.relative_orientation(mission.photo_coordinates("P1"), mission.photo_coordinates("P2"), INTERIOR, INTERIOR)
    assert 0.5 * mission.sigma_photo < ro.sigma0 < 1.5 * mission.sigma_photo


def _pair(points, second=(3.0, -8.0, 1.5), noise=0.0, seed=0):
    rng = np.random.default_rng(seed)
    e1, e2 = look_at((0.0, -9.0, 1.5), (0.0, 0.0, 0.3)), look_at(second, (0.0, 0.0, 0.3))
    ids = [f"p{i}" for i in range(len(points))]
    x1 = rays.project(e1, INTERIOR, points) + noise * rng.standard_normal((len(points), 2))
    x2 = rays.project(e2, INTERIOR, points) + noise * rng.standard_normal((len(points), 2))
    return dict(zip(ids, x1)), dict(zip(ids, x2))


def _scene(n=30, relief=1.0, seed=1):
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-4, 4, (n, 2)), relief * rng.uniform(-0.5, 1.5, n)])


def test_relative_orientation_too_few_points():
    left, right = _pair(_scene(7))
    with pytest.raises(rays.OrientationError, match="at least 8 common points.*5 suffice with initial"):
        relative.relative_orientation(left, right, INTERIOR, INTERIOR, pair=("A", "B"))
    with pytest.raises(rays.OrientationError, match="at least 5"):
        relative.relative_orientation(dict(list(left.items())[:4]), right, INTERIOR, INTERIOR, initial=np.r_[0, 0, 0, 1, 0, 0])


def test_relative_orientation_nan_names_the_point():
    left, right = _pair(_scene(20))
    left["p4"] = np.array([np.nan, 0.0])
    with pytest.raises(rays.OrientationError, match="NaN.*p4"):
        relative.relative_orientation(left, right, INTERIOR, INTERIOR)


@pytest.mark.parametrize("noise", [0.0, 5e-6])
@pytest.mark.parametrize("case", ["coplanar", "zero base", "collinear"])
def test_relative_orientation_degenerate_geometry(case, noise):
    points = _scene(30)
    second = (3.0, -8.0, 1.5)
    if case == "coplanar":
        points[:, 2] = 0.3 * points[:, 0] - 0.2 * points[:, 1]
    elif case == "collinear":
        points = np.outer(np.linspace(-3, 3, 30), [1.0, 0.3, 0.1])
    else:
        second = (0.0, -9.0, 1.5)
    left, right = _pair(points, second, noise)
    with pytest.raises(rays.OrientationError, match="degenerate geometry"):
        relative.relative_orientation(left, right, INTERIOR, INTERIOR)


def test_relative_orientation_non_convergence(mission):
    truth = mission.true_relative_orientation("P1", "P2")
    start = truth.exterior_right + np.array([0.1, 0.1, -0.1, 0.0, 0.2, 0.1])
    with pytest.raises(rays.OrientationError, match="did not converge in 2 iterations"):
        relative.relative_orientation(mission.photo_coordinates("P1"), mission.photo_coordinates("P2"),
                               INTERIOR, INTERIOR, initial=start, max_iterations=2)


def test_relative_orientation_bad_sigma_and_interior():
    left, right = _pair(_scene(20))
    with pytest.raises(rays.OrientationError, match="sigma"):
        relative.relative_orientation(left, right, INTERIOR, INTERIOR, sigma=0.0)
    with pytest.raises(rays.OrientationError, match="f > 0"):
        relative.relative_orientation(left, right, [0.0, 0.0, 0.0], INTERIOR)


# ----------------------------------------------------------------------------
# resection

def test_resection_dlt_recovers_exterior_to_round_off(mission):
    for photo in mission.photo_ids:
        exterior = resection.resection(mission.object_points, true_coords(mission, photo), INTERIOR, photo_id=photo)
        assert np.abs(exterior - mission.photos[photo].exterior).max() < 1e-10


def test_resection_from_poor_initial_guess(mission):
    truth = mission.photos["P4"].exterior
    start = truth + np.array([0.3, -0.3, 0.3, 2.0, 1.5, -1.0])
    exterior = resection.resection(mission.object_points, true_coords(mission, "P4"), INTERIOR, initial=start)
    assert np.abs(exterior - truth).max() < 1e-10


def test_resection_coplanar_points_use_the_homography(mission):
    coords = {k: v for k, v in true_coords(mission, "P3").items() if k.startswith("deck_")}
    assert len(coords) >= 4
    exterior = resection.resection(mission.object_points, coords, INTERIOR)
    assert np.abs(exterior - mission.photos["P3"].exterior).max() < 1e-9


def test_resection_with_noise_covariance(mission):
    exterior, covariance, sigma0 = resection.resection(mission.object_points, mission.photo_coordinates("P2"), INTERIOR,
                                               sigma=mission.sigma_photo, return_covariance=True)
    error = exterior - mission.photos["P2"].exterior
    assert 0.7 < sigma0 < 1.3
    assert np.all(np.abs(error) < 5 * np.sqrt(np.diag(covariance)))


def test_resection_errors(mission):
    coords = true_coords(mission, "P1")
    ids = [i for i in coords if i.startswith("t")]
    with pytest.raises(rays.OrientationError, match="at least 4"):
        resection.resection(mission.object_points, {i: coords[i] for i in ids[:3]}, INTERIOR, photo_id="P1")
    cube = {f"c{i}": np.array(c, float) for i, c in enumerate([(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 1)])}
    cube_xy = dict(zip(cube, rays.project(mission.photos["P1"].exterior, INTERIOR, np.array(list(cube.values())))))
    with pytest.raises(rays.OrientationError, match="6 points that are not coplanar"):
        resection.resection(cube, cube_xy, INTERIOR)
    bad = dict(mission.object_points)
    bad[ids[2]] = np.array([0.0, np.inf, 0.0])
    with pytest.raises(rays.OrientationError, match=f"NaN or infinite.*{ids[2]}"):
        resection.resection(bad, coords, INTERIOR)
    line = {f"q{i}": np.array([0.3 * i, 0.1 * i, 0.05 * i]) for i in range(8)}
    exterior = mission.photos["P1"].exterior
    line_xy = dict(zip(line, rays.project(exterior, INTERIOR, np.array(list(line.values())))))
    with pytest.raises(rays.OrientationError, match="collinear|degenerate"):
        resection.resection(line, line_xy, INTERIOR)


# ----------------------------------------------------------------------------
# intersection

def test_intersection_recovers_points(mission):
    m = noise_free(mission)
    for j in (0, 17, len(m.point_ids) - 1):
        rows = np.flatnonzero(m.point_index == j)
        exteriors = [m.photos[m.photo_ids[k]].exterior for k in m.photo_index[rows]]
        X = intersection.intersection(exteriors, m.xy[rows], INTERIOR, point_id=m.point_ids[j])
        assert np.abs(X - m.object_points[m.point_ids[j]]).max() < 1e-11


def test_intersect_points_vectorized(mission):
    m = noise_free(mission)
    X = intersection.intersect_points(m.exteriors(), m.interiors(), m.photo_index, m.point_index, m.xy, point_ids=m.point_ids)
    assert np.abs(X - m.points_array()).max() < 1e-11
    Xn = intersection.intersect_points(mission.exteriors(), mission.interiors(), mission.photo_index, mission.point_index,
                            mission.xy)
    assert 1e-5 < np.median(np.abs(Xn - m.points_array())) < 1e-2


def test_intersection_errors(mission):
    e1 = mission.photos["P1"].exterior
    e2 = mission.photos["P2"].exterior
    point = np.array([[0.5, 0.5, 0.2]])
    x1, x2 = rays.project(e1, INTERIOR, point)[0], rays.project(e2, INTERIOR, point)[0]
    with pytest.raises(rays.OrientationError, match="'rock_9'.*at least 2 rays"):
        intersection.intersection([e1], [x1], INTERIOR, point_id="rock_9")
    with pytest.raises(rays.OrientationError, match="'rock_9'.*near-parallel"):
        intersection.intersection([e1, e1], [x1, x1], INTERIOR, point_id="rock_9")
    with pytest.raises(rays.OrientationError, match="NaN"):
        intersection.intersection([e1, e2], [x1, [np.nan, 0.0]], INTERIOR, point_id="rock_9")
    # the same rays seen from a camera turned round: the point lies behind it
    behind = e2.copy()
    behind[3:] = 2 * point[0] - e2[3:]
    with pytest.raises(rays.OrientationError, match="behind a camera"):
        intersection.intersection([e1, behind], [x1, x2], INTERIOR)


def test_intersect_points_nan_mode_marks_bad_points(mission):
    m = noise_free(mission)
    keep = ~((m.point_index == 0) & (m.photo_index > 0))        # point 0 keeps a single ray
    X = intersection.intersect_points(m.exteriors(), m.interiors(), m.photo_index[keep], m.point_index[keep], m.xy[keep],
                           n_points=len(m.point_ids), on_bad="nan")
    assert np.isnan(X[0]).all() and np.isfinite(X[1:]).all()
    with pytest.raises(rays.OrientationError, match=f"fewer than 2 rays: \\['{m.point_ids[0]}'\\]"):
        intersection.intersect_points(m.exteriors(), m.interiors(), m.photo_index[keep], m.point_index[keep], m.xy[keep],
                           point_ids=m.point_ids)


def test_relative_orientation_covariance_covers_the_errors():
    z = []
    for seed in range(6):
        m = simulate_mission(seed=seed)
        ro = relative.relative_orientation(m.photo_coordinates("P2"), m.photo_coordinates("P3"),
                                    INTERIOR, INTERIOR, sigma=m.sigma_photo)
        error = ro.exterior_right - m.true_relative_orientation("P2", "P3").exterior_right
        assert np.linalg.matrix_rank(ro.covariance, tol=1e-14) == 5
        assert abs(ro.base @ ro.covariance[3:, 3:] @ ro.base) < 1e-20      # no variance off the sphere
        z.extend(error[:3] / np.sqrt(np.diag(ro.covariance)[:3]))
    assert np.sqrt(np.mean(np.square(z))) < 2.0
    assert np.max(np.abs(z)) < 4.5
