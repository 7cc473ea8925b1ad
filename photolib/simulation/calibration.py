"""Simulated networks for self-calibration: one Brown camera shared by all photos.

:func:`calibration_network` photographs a field of object points with the
camera of photolib.simulation.mission given lens distortion (Brown, in metres
of the photo), projected by the generated ``brown_collinearity``.  Two
geometries: ``"convergent"`` (a ring of stations looking at the field's centre
with rolls of 0, 90, 180 and 270 degrees, over a field with relief: every
calibration parameter is determinable) and ``"parallel"`` (a grid of stations
looking straight down from one height, all with the same roll: a stretch of
the depths about the flight height changes f and leaves every image, so f is
not determinable from the camera heights, whatever the relief; the
principal point is hardly told from the tilts).
"""
import numpy as np

from ..generated.cameras import brown_collinearity
from ..simultaneous.bundle import Bundle
from ..simultaneous.calibration import PARAMETERS
from ..simultaneous.rays import rotation_matrices
from .mission import FOCAL_LENGTH, FRAME, SIGMA_PHOTO, look_at

__all__ = ["TRUE_CAMERA", "brown_project", "calibration_network"]

#: (f, x0, y0, k1, k2, k3, p1, p2) in metres of the photo: a 35 mm lens, about 30 um of radial distortion
#: at the corner of a 36 x 24 mm frame (k1 r^2 ~ 1e-3), decentring of a few um
TRUE_CAMERA = np.array([FOCAL_LENGTH, 1.2e-4, -8e-5, 3.0, -1.5e3, 4.0e5, 1.5e-2, -1.0e-2])


def brown_project(exterior, camera, object_points):
    """Photo coordinates (M, 2) of object points through a Brown camera: minus F of brown_collinearity at 0."""
    X = np.asarray(object_points, dtype=float).reshape(-1, 3)
    n = len(X)
    R = rotation_matrices(exterior)[0].reshape(1, 9)
    increment = np.r_[0.0, 0.0, 0.0, exterior[3:]]
    F, _ = brown_collinearity(np.broadcast_to(increment, (n, 6)), X, np.zeros((n, 2)),
                              np.broadcast_to(camera, (n, 8)), np.broadcast_to(R, (n, 9)))
    return -F


def _stations(geometry, tilt):
    if geometry == "convergent":
        azimuth = np.radians(np.arange(0, 360, 30))
        ring = np.column_stack([22 * np.cos(azimuth), 22 * np.sin(azimuth), np.full(len(azimuth), 18.0)])
        stations = np.vstack([ring, [[0.0, 0.0, 30.0], [3.0, -2.0, 28.0]]])
        rolls = np.radians(90.0) * (np.arange(len(stations)) % 4)
        targets = np.zeros((len(stations), 3))
        targets[-2:] = [[2.0, 1.0, 0.0], [-1.0, 2.0, 0.0]]     # the high ones slightly oblique (look_at)
        return stations, targets, rolls
    if geometry == "parallel":
        x, y = np.meshgrid(np.arange(-8.0, 8.1, 8.0), np.arange(-6.0, 6.1, 6.0))
        stations = np.column_stack([x.ravel(), y.ravel(), np.full(x.size, 30.0)])
        targets = stations * np.r_[1.0 - np.tan(tilt) * 30.0 / 10.0, 1.0 - np.tan(tilt) * 30.0 / 10.0, 0.0]
        targets[:, 1] += 1e-6                     # straight down (look_at needs a horizontal right axis)
        return stations, targets, np.zeros(len(stations))
    raise ValueError(f"calibration_network: geometry must be 'convergent' or 'parallel', got {geometry!r}")


def _field(geometry, rng, n_points, relief):
    xy = rng.uniform(-12, 12, (n_points, 2)) if geometry == "convergent" else rng.uniform(-16, 16, (n_points, 2))
    if relief is None:
        relief = 4.0 if geometry == "convergent" else 0.0
    return np.column_stack([xy, relief * rng.uniform(0, 1, n_points)])


def calibration_network(seed=0, geometry="convergent", sigma=SIGMA_PHOTO, camera=TRUE_CAMERA, free=PARAMETERS,
                        start=None, n_points=120, relief=None, perturb=(1e-3, 1e-2), tilt=0.0):
    """(Bundle, truth) of a simulated self-calibration network (see the module docstring).

    The bundle has one camera "C1" with the parameters ``free`` estimated,
    starting from ``start`` (default: the truth, with a free f 1 % long and
    a free principal point and distortion at zero); the photos start from the truth perturbed by ``perturb`` =
    (radians, metres), the points by the metres; the photo coordinates carry
    Gaussian noise ``sigma`` (seeded).  ``tilt`` (radians) turns the parallel
    views towards the field's centre (about ``tilt`` for a station 10 m
    off it): 0 is the exactly parallel case.  truth = {"photos", "points", "camera"}.
    """
    rng = np.random.default_rng(seed)
    stations, targets, rolls = _stations(geometry, tilt)
    X = _field(geometry, rng, n_points, relief)
    ids = [f"q{j + 1}" for j in range(len(X))]
    exteriors = np.array([look_at(s, t, r) for s, t, r in zip(stations, targets, rolls)])
    camera = np.asarray(camera, dtype=float)
    if start is None:
        start = np.array([0.0 if p in free else c for p, c in zip(PARAMETERS, camera)])
        start[0] = camera[0] * (1.01 if "f" in free else 1.0)
    start = np.asarray(start, dtype=float)
    bundle = Bundle()
    bundle.add_camera("C1", start[0], start[1:3], dict(zip(PARAMETERS[3:], start[3:])), free=free)
    rows, seen = [], np.zeros(len(X), dtype=int)
    for k, ext in enumerate(exteriors):
        xy = brown_project(ext, camera, X)
        in_front = (X - ext[3:]) @ rotation_matrices(ext)[0][2] < 0
        visible = np.flatnonzero(in_front & np.all(np.abs(xy) <= np.array(FRAME) / 2, axis=1))
        seen[visible] += 1
        rows.append((f"P{k + 1}", visible, xy))
    angle, length = perturb
    for (pid, _, _), ext in zip(rows, exteriors):
        bundle.add_photo(pid, exterior=ext + rng.normal(0.0, [angle] * 3 + [length] * 3), camera="C1")
    for j in np.flatnonzero(seen >= 2):
        bundle.add_point(ids[j], X[j] + rng.normal(0.0, length, 3))
    for pid, visible, xy in rows:
        visible = visible[seen[visible] >= 2]
        noisy = xy[visible] + sigma * rng.standard_normal((len(visible), 2))
        bundle.add_observations([pid] * len(visible), [ids[j] for j in visible], noisy, sigma if sigma > 0 else 1e-6)
    truth = {"photos": {pid: ext for (pid, _, _), ext in zip(rows, exteriors)},
             "points": {ids[j]: X[j] for j in np.flatnonzero(seen >= 2)}, "camera": camera}
    return bundle, truth


#: the sensor of calibration_project_dict: 6000 x 4000 pixels of 6 micrometres (36 x 24 mm)
PIXELS = (6000, 4000, 0.006)


def calibration_project_dict(seed=0, sigma=SIGMA_PHOTO, approximations=True):
    """A ``photolib-project`` dict (docs/project-format.md) of :func:`calibration_network`, convergent, in pixels.

    One Brown camera "C1" in pixels whose f (1 % long), principal point (the image centre) and distortion
    (zero) are free; photo coordinates in pixels (u right, v down, the first pixel's centre at (0, 0)) with
    ``sigma`` metres of the photo as their sigma in pixels; ``approximations`` writes the perturbed
    approximations of the network, else none (the adjustment finds them the paper's way).
    """
    bundle, _ = calibration_network(seed=seed, sigma=sigma)
    width, height, pitch = PIXELS
    centre = np.array([(width - 1) / 2, (height - 1) / 2])
    f_mm = TRUE_CAMERA[0] * 1e3
    free = lambda v: {"value": float(v), "free": True}
    camera = {"id": "C1", "model": "brown", "unit": "px", "width": width, "height": height, "pixel_pitch": pitch,
              "principal_distance": free(round(1.01 * f_mm / pitch, 3)),
              "principal_point": [free(centre[0]), free(centre[1])],
              "distortion": {k: free(0.0) for k in PARAMETERS[3:]}}
    photo_ids, point_ids, xy, _ = bundle.observation_arrays()
    u = xy[:, 0] * 1e3 / pitch + centre[0]
    v = centre[1] - xy[:, 1] * 1e3 / pitch
    names = ("omega", "phi", "kappa", "X", "Y", "Z")
    photos = [{"id": pid, "camera": "C1"} for pid in bundle.photos]
    points = [{"id": q} for q in bundle.points]
    if approximations:
        for photo, p in zip(photos, bundle.photos.values()):
            photo["exterior"] = dict(zip(names, (round(float(e), 9) for e in p["exterior"])))
        for point, p in zip(points, bundle.points.values()):
            point["approximate"] = [round(float(c), 6) for c in p["approximate"]]
    sigma_px = round((sigma if sigma > 0 else 1e-6) * 1e3 / pitch, 6)
    return {"format": "photolib-project", "version": 1,
            "title": f"simulated self-calibration network (seed {seed}): {len(photos)} convergent photos with "
                     "rolls of 0, 90, 180, 270 degrees, one shared Brown camera in pixels, f, principal point and "
                     "distortion free",
            "units": {"length": "m", "photo_length": "mm", "angle": "rad"}, "cameras": [camera],
            "photos": photos, "points": points,
            "photo_coordinates": [{"photo": p, "point": q, "x": round(float(a), 6), "y": round(float(b), 6),
                                   "sigma": sigma_px} for p, q, a, b in zip(photo_ids, point_ids, u, v)]}
