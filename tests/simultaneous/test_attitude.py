"""Any camera attitude: the bundle, resection and relative orientation at every attitude.

The solvers carry a photo's attitude as R and correct it by the local
increment R <- R(dtheta) R0 (photolib.simultaneous.attitude), so a camera looking along
+-X (phi = +-90 degrees, the omega-phi-kappa gimbal lock), straight up or
straight down is as good as any other.  Scenes: a horizontal ring of 8
stations around a level floor with a scale bar (the failure of issue 8),
turned through every azimuth; a nadir block; cameras under a dome looking
up; seeded random attitudes for resection, relative orientation and small
bundles; and the invariance of the datum-invariant result when the whole
scene turns about Z.
"""
import numpy as np
import pytest

from photolib.simultaneous import datum
from photolib.simultaneous.bundle import Bundle
from photolib.model.control import ControlItem
from photolib.simultaneous.relative import relative_orientation
from photolib.simultaneous.resection import resection
from photolib.model.rotation import apply_rotation_increment, opk_from_matrix, rotation_opk

INTERIOR = np.array([0.035, 0.0, 0.0])
SIGMA = 2e-6                      # photo-coordinate standard deviation (m)


# --------------------------------------------------------------------------
# scene helpers
# --------------------------------------------------------------------------

def looking(view, roll=0.0):
    """R of a camera whose -z axis points along ``view`` (any direction, also +-Z), turned by ``roll``."""
    view = np.asarray(view, float) / np.linalg.norm(view)
    helper = np.array([0.0, 0.0, 1.0]) if abs(view[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    right = np.cross(view, helper)
    right /= np.linalg.norm(right)
    up = np.cross(right, view)
    c, s = np.cos(roll), np.sin(roll)
    return np.vstack([c * right + s * up, -s * right + c * up, -view])


def rotation_about_z(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def random_rotation(rng):
    Q, T = np.linalg.qr(rng.normal(size=(3, 3)))
    Q = Q * np.sign(np.diag(T))
    return Q if np.linalg.det(Q) > 0 else -Q


def exterior(R, station):
    return np.concatenate([opk_from_matrix(R), station])


def photo_coordinates(R, station, points):
    """x = x0 - f U / W, y = y0 - f V / W with [U V W] = R (X - Xc), Eq. (26), from R itself."""
    UVW = (points - station) @ R.T
    return INTERIOR[1:] - INTERIOR[0] * UVW[:, :2] / UVW[:, 2:]


def make_bundle(rotations, stations, points, rng, approximate=True, control=(), noise=SIGMA, turn=0.01):
    """A bundle of photos (R, station) seeing every point; approximations the truth perturbed, or none.

    Approximate attitudes are the true ones turned by about ``turn`` radians (0: the true attitudes).
    """
    b = Bundle()
    for k, (R, C) in enumerate(zip(rotations, stations)):
        ext = None
        if approximate:
            ext = exterior(apply_rotation_increment(R, rng.normal(0, turn, 3)), C + rng.normal(0, 0.02, 3))
        b.add_photo(f"S{k + 1}", INTERIOR[0], INTERIOR[1:], exterior=ext)
    for j, X in enumerate(points):
        b.add_point(f"p{j + 1}", X + rng.normal(0, 0.02, 3) if approximate else None)
    for k, (R, C) in enumerate(zip(rotations, stations)):
        xy = photo_coordinates(R, C, points) + rng.normal(0, noise, (len(points), 2))
        b.add_observations([f"S{k + 1}"] * len(points), [f"p{j + 1}" for j in range(len(points))], xy, SIGMA)
    for item in control:
        b.add_control(item)
    return b


def ring_scene(turn=0.0, seed=0):
    """The 8-station horizontal ring of issue 8 (radius 2.5 m, height 0.3 m, 22 points), turned about Z.

    The first station lies on +X at ``turn`` = 0 (it and the fifth look along -+X).
    """
    rng = np.random.default_rng(seed)
    azimuths = np.arange(8) * np.pi / 4
    stations = np.column_stack([2.5 * np.cos(azimuths), 2.5 * np.sin(azimuths), np.full(8, 0.3)])
    floor = np.column_stack([rng.uniform(-0.5, 0.5, (12, 2)), np.zeros(12)])
    others = np.column_stack([rng.uniform(-0.5, 0.5, (10, 2)), rng.uniform(0.1, 0.6, 10)])
    points = np.vstack([floor, others])
    Rz = rotation_about_z(turn)
    stations, points = stations @ Rz.T, points @ Rz.T
    rotations = [looking([0.0, 0.0, 0.3] - C) for C in stations]
    return rotations, stations, points


FLOOR = ControlItem("horizontal_plane", tuple(f"p{j + 1}" for j in range(12)), name="floor")


def ring_bundle(turn, seed=0, approximate=False):
    rotations, stations, points = ring_scene(turn, seed)
    bar = ControlItem("distance", ("p13", "p14"), value=float(np.linalg.norm(points[12] - points[13])),
                      sigma=1e-4, name="scale bar")
    rng = np.random.default_rng(100 + seed)      # the same noise at every turn
    return make_bundle(rotations, stations, points, rng, approximate, [bar, FLOOR]), points


def distances(result, ids):
    X = np.array([result.points[i] for i in ids])
    return np.linalg.norm(X[:, None] - X[None], axis=2)


POINT_IDS = [f"p{j + 1}" for j in range(22)]


# --------------------------------------------------------------------------
# the horizontal ring at every azimuth
# --------------------------------------------------------------------------

@pytest.mark.parametrize("degrees", [0, 10, 45, 90, 135, 180, 225, 270, 315])
def test_horizontal_ring_at_every_azimuth(degrees):
    """Stations look along +-X and +-Y (phi = +-90 deg at 0, 90, 180, 270): the bundle converges from
    its own initial values and recovers the true shape; the datum analysis is right at gimbal lock."""
    b, points = ring_bundle(np.radians(degrees))
    r = b.adjust()
    assert r.converged and r.iterations <= 8
    assert 0.7 < r.sigma0 < 1.4
    truth = np.linalg.norm(points[:, None] - points[None], axis=2)
    assert np.abs(distances(r, POINT_IDS) - truth).max() < 1e-3       # the bar: sigma 0.1 mm
    free = {n for n, s in r.datum.status.items() if s == "free"}
    assert free == {"rotation about Z", "translation along X", "translation along Y", "translation along Z"}


def test_ring_reports_gimbal_lock_with_the_rotation_matrix():
    """At azimuth 0 stations S1 and S5 look along -X and +X: the summary and the result say so and give R.

    (Approximations near the truth: inner constraints keep the azimuth of the approximations.)"""
    b, _ = ring_bundle(0.0, approximate=True)
    r = b.adjust()
    assert r.gimbal_lock() == ["S1", "S5"]
    text = r.summary()
    assert "gimbal lock" in text and "'S1'" in text and "R = [" in text
    for pid in ("S1", "S5"):
        R = r.rotations[pid]
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
        np.testing.assert_allclose(rotation_opk(*r.photos[pid][:3]), R, atol=1e-9)
        assert np.isfinite(r.attitude_covariance(pid)).all()
    assert all(np.isfinite(r.covariance(pid)).all() for pid in r.photos if pid not in ("S1", "S5"))


def test_ring_turned_is_the_same_network():
    """Invariance: the whole scene turned about Z gives the same sigma0, redundancy, point distances and
    residuals (the photo coordinates are the same; only the datum and the attitudes differ)."""
    reference = None
    for degrees in (0, 10, 45, 90, 180, 270):
        b, _ = ring_bundle(np.radians(degrees), approximate=True)
        r = b.adjust()
        values = (r.sigma0, r.redundancy, distances(r, POINT_IDS), r.photo_residuals)
        if reference is None:
            reference = values
            continue
        assert values[1] == reference[1]
        assert abs(values[0] - reference[0]) < 1e-9 * reference[0]
        np.testing.assert_allclose(values[2], reference[2], atol=1e-10)
        np.testing.assert_allclose(values[3], reference[3], atol=1e-12)


def test_ring_minimal_constraints_on_photos_at_gimbal_lock():
    """Holding the station of S1 (looking along -X) and X of S3 fixes the datum; the shape is the inner one."""
    inner = ring_bundle(0.0, approximate=True)[0].adjust()
    b, _ = ring_bundle(0.0, approximate=True)
    held = b.adjust(datum=[datum.hold_photo("S1", ("Xc", "Yc", "Zc")), datum.hold_photo("S3", ("Xc",))])
    assert held.converged
    assert abs(held.sigma0 - inner.sigma0) < 1e-9 * inner.sigma0
    np.testing.assert_allclose(distances(held, POINT_IDS), distances(inner, POINT_IDS), atol=1e-9)


# --------------------------------------------------------------------------
# cameras looking straight down and straight up
# --------------------------------------------------------------------------

def shape_error(result, points):
    """Largest |distance - true distance| between the points after removing the scale (free or not)."""
    ids = [f"p{j + 1}" for j in range(len(points))]
    truth = np.linalg.norm(points[:, None] - points[None], axis=2)
    shape = distances(result, ids)
    scale = np.median(shape[truth > 0] / truth[truth > 0])
    return float(np.abs(shape / scale - truth).max())


def test_nadir_block_with_horizontal_views():
    """A 3 x 3 block of vertical photos (straight down, kappa 0, 90, 180, -90 deg) and two ground photos
    looking horizontally along +X and -X at it; from the truth perturbed and from its own approximations."""
    rng = np.random.default_rng(7)
    stations = np.array([[x, y, 10.0] for x in (-2.0, 0.0, 2.0) for y in (-2.0, 0.0, 2.0)]
                        + [[-9.0, 0.0, 0.8], [9.0, 0.0, 0.8]])
    rotations = [looking([0, 0, -1], roll=np.pi / 2 * (k % 4)) for k in range(9)] + \
        [looking([1, 0, 0], roll=0.05), looking([-1, 0, 0], roll=-0.05)]
    points = np.column_stack([rng.uniform(-3, 3, (30, 2)), rng.uniform(0, 1.5, 30)])
    points[:4, 2] = 0.2
    level = ControlItem("horizontal_plane", ("p1", "p2", "p3", "p4"), name="level")
    for approximate in (True, False):
        r = make_bundle(rotations, stations, points, np.random.default_rng(8), approximate, [level]).adjust()
        assert r.converged and 0.7 < r.sigma0 < 1.4
        assert shape_error(r, points) < 2e-3
        assert r.datum.status["rotation about X"] == "fixed" and r.datum.status["rotation about Y"] == "fixed"


def test_cameras_along_every_axis():
    """Six cameras around an object look straight down, straight up and horizontally along +-X and +-Y."""
    rng = np.random.default_rng(11)
    views = np.array([[0, 0, -1], [0, 0, 1], [1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]], float)
    stations = -8.0 * views
    rotations = [looking(v, roll=r) for v, r in zip(views, rng.uniform(-np.pi, np.pi, 6))]
    points = rng.uniform(-1.5, 1.5, (20, 3))
    bar = ControlItem("distance", ("p1", "p2"), value=float(np.linalg.norm(points[0] - points[1])), sigma=1e-4)
    for approximate in (True, False):      # true attitudes (exactly along the axes), or its own approximations
        r = make_bundle(rotations, stations, points, np.random.default_rng(12), approximate, [bar], turn=0).adjust()
        assert r.converged and 0.6 < r.sigma0 < 1.5
        assert shape_error(r, points) < 1e-3
        assert r.datum.defect == 6


def test_cameras_under_a_ceiling_looking_straight_up():
    """Cameras look straight up at a ceiling (any kappa) and two look along +-X at it from its sides."""
    rng = np.random.default_rng(13)
    stations = np.array([[x, y, 0.0] for x, y in ((-1, -1), (1, -1), (-1, 1), (1, 1))] + [[-9, 0, 2.5], [9, 0, 2.5]],
                        float)
    rotations = [looking([0, 0, 1], roll=r) for r in rng.uniform(-np.pi, np.pi, 4)] + \
        [looking([1, 0, 0]), looking([-1, 0, 0])]
    points = np.column_stack([rng.uniform(-3, 3, (25, 2)), rng.uniform(2.0, 3.0, 25)])
    ceiling = ControlItem("horizontal_plane", ("p1", "p2", "p3", "p4", "p5"), name="ceiling")
    points[:5, 2] = 3.0
    for approximate in (True, False):      # true attitudes (exactly up and along +-X), or its own approximations
        r = make_bundle(rotations, stations, points, np.random.default_rng(14), approximate, [ceiling],
                        turn=0).adjust()
        assert r.converged and 0.6 < r.sigma0 < 1.5
        assert shape_error(r, points) < 2e-3


def test_opk_of_a_matrix_reproduces_it_near_gimbal_lock():
    """omega, phi, kappa of R give back R to round-off for phi 1e-3 ... 1e-15 from +-90 deg and at it."""
    for gap in [0.0] + [10.0 ** -k for k in range(3, 16)]:
        for sign in (1.0, -1.0):
            R = rotation_opk(0.7, sign * (np.pi / 2 - gap), -2.1)
            np.testing.assert_allclose(rotation_opk(*opk_from_matrix(R)), R, rtol=0, atol=1.5e-15)


# --------------------------------------------------------------------------
# seeded random attitudes
# --------------------------------------------------------------------------

def random_camera(rng):
    """A random attitude R (any rotation), a station, and 12 points in front of the camera."""
    R = random_rotation(rng)
    C = rng.uniform(-5, 5, 3)
    camera_frame = np.column_stack([rng.uniform(-2, 2, (12, 2)), rng.uniform(-12, -6, 12)])
    camera_frame[:, :2] *= -camera_frame[:, 2:] / 10.0
    return R, C, C + camera_frame @ R


def angle_between(R1, R2):
    """The angle of R1 R2^T for small angles, to round-off: |R1 - R2|_F / sqrt(2)."""
    return float(np.linalg.norm(R1 - R2) / np.sqrt(2.0))


SEEDS = range(120)


def test_resection_at_random_attitudes():
    """120 random attitudes (also at and near gimbal lock): resection from the DLT start recovers R and C."""
    failures = []
    for seed in SEEDS:
        rng = np.random.default_rng(seed)
        R, C, X = random_camera(rng)
        if seed % 10 == 0:                    # exactly looking along +-X: phi = +-90 deg
            R = looking([1.0 if seed % 20 else -1.0, 0, 0], roll=rng.uniform(-np.pi, np.pi))
            X = C + np.column_stack([rng.uniform(-2, 2, (12, 2)), rng.uniform(-12, -6, 12)]) @ R
        xy = photo_coordinates(R, C, X)
        ext = resection(dict(enumerate(X)), dict(enumerate(xy)), INTERIOR)
        if angle_between(rotation_opk(*ext[:3]), R) > 1e-8 or np.abs(ext[3:] - C).max() > 1e-7:
            failures.append(seed)
    assert not failures


def test_resection_from_a_start_across_gimbal_lock():
    """Starts 2 deg off for cameras at and next to phi = +-90 deg: the increment reaches the lock exactly."""
    rng = np.random.default_rng(3)
    for true_phi in (np.pi / 2, np.pi / 2 - 1e-9, -np.pi / 2):
        R = rotation_opk(0.3, true_phi, -0.7)
        C = np.array([1.0, 2.0, 3.0])
        X = C + np.column_stack([rng.uniform(-2, 2, (10, 2)), rng.uniform(-12, -6, 10)]) @ R
        xy = photo_coordinates(R, C, X)
        start = np.concatenate([opk_from_matrix(apply_rotation_increment(R, [0.02, -0.03, 0.02])), C + 0.1])
        ext = resection(dict(enumerate(X)), dict(enumerate(xy)), INTERIOR, initial=start)
        assert angle_between(rotation_opk(*ext[:3]), R) < 1e-12 and np.abs(ext[3:] - C).max() < 1e-11
        noisy = xy + rng.normal(0, SIGMA, xy.shape)
        _, cov, sigma0 = resection(dict(enumerate(X)), dict(enumerate(noisy)), INTERIOR, initial=start,
                                   sigma=SIGMA, return_covariance=True)
        assert 0.2 < sigma0 < 3 and np.isfinite(cov[1, 1]) and np.isfinite(cov[3:, 3:]).all()


def test_relative_orientation_at_random_attitudes():
    """120 random pairs: the relative rotation R_r R_l^T and the base direction are recovered."""
    failures = []
    for seed in SEEDS:
        rng = np.random.default_rng(1000 + seed)
        R_left = random_rotation(rng)
        if seed % 10 == 0:
            R_left = looking([0, 1.0 if seed % 20 else -1.0, 0])       # the left camera along +-Y
        C_left = rng.uniform(-3, 3, 3)
        X = C_left + np.column_stack([rng.uniform(-3, 3, (15, 2)), rng.uniform(-14, -8, 15)]) @ R_left
        base = R_left.T @ np.array([2.0, rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5)])
        C_right = C_left + base
        R_right = apply_rotation_increment(R_left, rng.uniform(-0.25, 0.25, 3))
        if seed % 10 == 0:            # the right photo at gimbal lock in the model (left camera) frame:
            R_relative = rotation_opk(0.0, np.pi / 2, 0.4)        # it looks along the left camera's -x
            centre = np.array([0.0, 0.0, -10.0])                  # left camera frame
            X = C_left + (centre + rng.uniform(-2, 2, (15, 3))) @ R_left
            base = (centre + 10.0 * R_relative[2]) @ R_left
            C_right, R_right = C_left + base, R_relative @ R_left
        xl, xr = photo_coordinates(R_left, C_left, X), photo_coordinates(R_right, C_right, X)
        try:
            ro = relative_orientation(dict(enumerate(xl)), dict(enumerate(xr)), INTERIOR, INTERIOR)
        except ValueError:
            failures.append(seed)
            continue
        expected_base = R_left @ base / np.linalg.norm(base)
        if angle_between(ro.rotation_right, R_right @ R_left.T) > 1e-7 or \
                np.abs(ro.base - expected_base).max() > 1e-7:
            failures.append(seed)
    assert not failures


def random_network(seed, n_photos=3, n_points=12):
    """Cameras at random attitudes about a cloud of points (every camera sees every point)."""
    rng = np.random.default_rng(5000 + seed)
    points = rng.uniform(-1.5, 1.5, (n_points, 3))
    rotations, stations = [], []
    for _ in range(n_photos):
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        station = 8.0 * direction
        rotations.append(looking(-station + rng.normal(0, 0.3, 3), roll=rng.uniform(-np.pi, np.pi)))
        stations.append(station)
    return rotations, np.array(stations), points


def test_bundle_at_random_attitudes():
    """120 small free networks (3 photos at random attitudes, 12 points): each converges and recovers
    the shape, and the similarity-free quantities do not depend on the attitudes."""
    failures = []
    for seed in SEEDS:
        rotations, stations, points = random_network(seed)
        if seed % 10 == 0:                                  # one camera exactly along +-X or +-Y
            view = [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]][(seed // 10) % 4]
            stations[0] = -8.0 * np.array(view, float)
            rotations[0] = looking(view, roll=0.3 * seed)
        rng = np.random.default_rng(seed)
        b = make_bundle(rotations, stations, points, rng, True, noise=0.0)
        try:
            r = b.adjust(statistics=False)
        except ValueError:
            failures.append(seed)
            continue
        truth = np.linalg.norm(points[:, None] - points[None], axis=2)
        shape = distances(r, [f"p{j + 1}" for j in range(12)])
        scale = shape[0, 1] / truth[0, 1]
        if not r.converged or np.abs(shape / scale - truth).max() > 1e-8 or r.sigma0 > 1e-3:
            failures.append(seed)
    assert not failures


def test_photo_covariances_at_gimbal_lock_and_away_from_it():
    """omega, phi, kappa covariances are finite away from gimbal lock; the increment's everywhere; at the
    lock only phi and the station keep a finite standard deviation (the ring at azimuth 0, true attitudes)."""
    rotations, stations, points = ring_scene(0.0)
    bar = ControlItem("distance", ("p13", "p14"), value=float(np.linalg.norm(points[12] - points[13])), sigma=1e-4)
    b = make_bundle(rotations, stations, points, np.random.default_rng(2), True, [bar, FLOOR], turn=0)
    for k in (0, 2):                                   # the held stations at their true values
        b.set_exterior(f"S{k + 1}", exterior(rotations[k], stations[k]))
    r = b.adjust(datum=[datum.hold_photo("S1", ("Xc", "Yc", "Zc")), datum.hold_photo("S3", ("Xc",))])
    assert set(r.gimbal_lock()) == {"S1", "S5"}
    Q = r.photo_covariances()
    Q_increment = r.photo_covariances(attitude=True)
    assert np.isfinite(Q_increment).all() and np.all(np.diagonal(Q_increment, axis1=1, axis2=2)[:, :3] > 0)
    for k, pid in enumerate(r.photos):
        if pid in ("S1", "S5"):
            assert np.isfinite(Q[k, 1, 1]) and np.isfinite(Q[k, 3:, 3:]).all()
        else:
            assert np.isfinite(Q[k]).all() and np.all(np.diag(Q[k])[:3] > 0)
            np.testing.assert_allclose(r.covariance(pid), Q[k], rtol=1e-9, atol=1e-30)


def test_report_and_result_file_say_gimbal_lock_and_give_R():
    """The adjust command's report and result file (photolib.report) on the ring at azimuth 0."""
    from types import SimpleNamespace

    from photolib.project.files import format_json
    from photolib.project.convert import project_from_mission, to_bundle
    from photolib.report.bundle import bundle_report, bundle_result_dict
    rotations, stations, points = ring_scene(0.0)
    rng = np.random.default_rng(4)
    xy = np.vstack([photo_coordinates(R, C, points) for R, C in zip(rotations, stations)])
    bar = ControlItem("distance", ("p13", "p14"), value=float(np.linalg.norm(points[12] - points[13])), sigma=1e-4)
    mission = SimpleNamespace(
        photo_ids=[f"S{k + 1}" for k in range(8)], photos={f"S{k + 1}": SimpleNamespace(interior=INTERIOR)
                                                         for k in range(8)},
        point_ids=POINT_IDS, sigma_photo=SIGMA, photo_index=np.repeat(np.arange(8), 22),
        point_index=np.tile(np.arange(22), 8), xy=xy + rng.normal(0, SIGMA, xy.shape), control=[bar, FLOOR])
    project = project_from_mission(mission, exterior={f"S{k + 1}": exterior(R, C + 0.01) for k, (R, C)
                                                      in enumerate(zip(rotations, stations))},
                                   approximate={p: X + 0.01 for p, X in zip(POINT_IDS, points)})
    result = to_bundle(project).adjust()
    text = bundle_report(project, result).to_text()
    assert "gimbal lock" in text and "photo 'S1'" in text and "photo 'S5'" in text and "R = [" in text
    photos = {p["id"]: p for p in bundle_result_dict(project, result)["photos"]}
    assert photos["S1"]["gimbal_lock"] and "gimbal_lock" not in photos["S2"]
    np.testing.assert_allclose(photos["S5"]["rotation_matrix"], result.rotations["S5"])
    format_json(bundle_result_dict(project, result))           # plain JSON: no NaN from omega, kappa


def test_photo_held_at_gimbal_lock():
    """hold_photo of S1 (looking along -X: phi = 90 deg) holds its attitude as a whole; omega or kappa
    alone cannot be held there and the error says why."""
    rotations, stations, points = ring_scene(0.0)
    bar = ControlItem("distance", ("p13", "p14"), value=float(np.linalg.norm(points[12] - points[13])), sigma=1e-4)

    def bundle():
        b = make_bundle(rotations, stations, points, np.random.default_rng(2), True, [bar, FLOOR], turn=0)
        b.set_exterior("S1", exterior(rotations[0], stations[0] + 0.01))
        return b
    r = bundle().adjust(datum=[datum.hold_photo("S1")])
    assert r.converged and r.surplus_constraints == 2
    np.testing.assert_allclose(r.rotations["S1"], rotations[0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(r.photos["S1"][3:], stations[0] + 0.01, rtol=0, atol=1e-12)
    with pytest.raises(datum.DatumError, match="photo 'S1' looks along .*gimbal lock.*hold omega, phi and kappa"):
        bundle().adjust(datum=[datum.hold_photo("S1", ("kappa", "Xc", "Yc", "Zc"))])
