"""A simulated planetary mapping strip: a thousand vertical photos from orbit, relative control only.

Camera stations on a straight track along X at ``altitude`` above a hilly
terrain, ``base`` apart, each photo looking straight down (R close to the
identity: the camera's -z axis, its viewing direction, is -Z) with small
random attitudes; the camera of photolib.simulation.mission (f = 0.035 m,
frame 0.036 x 0.024 m, x along the track).  Terrain points are spread over
the strip, within ``half_width`` of the track, each observed on every photo
whose frame it falls in (about footprint / base photos, 10 by default:
1,000 photos x 100,000 points give about 1 M image points).

Relative control, the only control: a measured distance between two points
(sigma 1 cm) every ``distance_every`` photos along the track, and a level
plane (``hplane_floor``: 6 points at one height, a crater floor) in the middle
of the strip.  Photo ids ``P1``...; point ids ``s000001``..., the floor
``floor_1``...``floor_6``.  :func:`planetary_strip` returns a
photolib.simulation.mission.Mission.
"""
import numpy as np

from ..model.control import ControlItem
from ..simultaneous.rays import project
from .mission import FOCAL_LENGTH, FRAME, PRINCIPAL_POINT, SIGMA_PHOTO, Mission, PhotoTruth

__all__ = ["planetary_strip"]


def _terrain(x, y):
    """Heights of rolling planetary terrain (metres)."""
    return 40.0 * np.sin(x / 1700.0) * np.cos(y / 900.0) + 15.0 * np.sin(x / 430.0 + y / 310.0)


def planetary_strip(seed=0, n_photos=1000, n_points=100_000, altitude=2000.0, views=10.0, half_width=600.0,
                    distance_every=100, sigma_photo=SIGMA_PHOTO):
    """A seeded strip (see the module docstring); ``views`` sets the base: footprint along the track / views."""
    if int(n_photos) < 4 or int(n_points) < 10:
        raise ValueError(f"planetary_strip: needs >= 4 photos and >= 10 points, got {n_photos}, {n_points}")
    if not (altitude > 0 and views >= 2 and half_width > 0):
        raise ValueError(f"planetary_strip: altitude {altitude}, views {views} (>= 2) and half_width {half_width} "
                         "must be positive")
    rng = np.random.default_rng(seed)
    n_photos, n_points = int(n_photos), int(n_points)
    interior = np.array([FOCAL_LENGTH, *PRINCIPAL_POINT])
    footprint = altitude * FRAME[0] / FOCAL_LENGTH
    base = footprint / views
    x = base * np.arange(n_photos)
    stations = np.column_stack([x, rng.uniform(-5.0, 5.0, n_photos), altitude + rng.uniform(-10.0, 10.0, n_photos)])
    exteriors = np.column_stack([rng.normal(0.0, 0.005, (n_photos, 3)), stations])

    floor_x = x[n_photos // 2]
    floor = np.column_stack([floor_x + 60.0 * np.cos(np.arange(6) * np.pi / 3),
                             60.0 * np.sin(np.arange(6) * np.pi / 3), np.full(6, _terrain(floor_x, 0.0))])
    terrain = np.column_stack([rng.uniform(x[0] - 0.3 * footprint, x[-1] + 0.3 * footprint, n_points),
                               rng.uniform(-half_width, half_width, n_points)])
    terrain = np.column_stack([terrain, _terrain(terrain[:, 0], terrain[:, 1])])
    pairs = [(k, k + 1) for k in range(0, n_points - 1, max(2, n_points // max(1, n_photos // distance_every)))]
    points = np.vstack([floor, terrain])
    point_ids = tuple([f"floor_{i + 1}" for i in range(6)] + [f"s{j + 1:06d}" for j in range(n_points)])

    photo_index, point_index, xy = _observe(exteriors, interior, points, base, footprint)
    seen = np.bincount(point_index, minlength=len(points))
    if (seen[:6] < 2).any():
        raise ValueError(f"planetary_strip: the floor is seen on fewer than 2 photos: {seen[:6]}")
    keep = seen >= 2
    renumber = np.cumsum(keep) - 1
    mask = keep[point_index]
    photo_index, point_index, xy_true = photo_index[mask], renumber[point_index[mask]], xy[mask]
    points, point_ids = points[keep], tuple(p for p, k in zip(point_ids, keep) if k)
    xy_obs = xy_true + sigma_photo * rng.standard_normal(xy_true.shape)

    known = set(point_ids)
    control = [ControlItem("horizontal_plane", [f"floor_{i + 1}" for i in range(6)], name="hplane_floor")]
    truth = dict(zip(point_ids, points))
    for n, (a, b) in enumerate(pairs):
        ids = (f"s{a + 1:06d}", f"s{b + 1:06d}")
        if all(i in known for i in ids):
            d = float(np.linalg.norm(truth[ids[0]] - truth[ids[1]]))
            control.append(ControlItem("distance", ids, value=d, sigma=0.01, name=f"distance_{n + 1}"))
    photo_ids = tuple(f"P{k + 1}" for k in range(n_photos))
    return Mission(seed=seed, scene="strip",
                   photos={p: PhotoTruth(interior.copy(), exteriors[k].copy()) for k, p in enumerate(photo_ids)},
                   object_points={q: points[j].copy() for j, q in enumerate(point_ids)},
                   photo_ids=photo_ids, point_ids=point_ids, photo_index=photo_index.astype(int),
                   point_index=point_index.astype(int), xy=xy_obs, xy_true=xy_true, control=control,
                   sigma_photo=float(sigma_photo), frame=tuple(FRAME))


def _observe(exteriors, interior, points, base, footprint):
    """(photo index, point index, photo coordinates) of every point inside a frame, photo by photo order."""
    reach = int(np.ceil(0.75 * footprint / base)) + 1
    nearest = np.rint((points[:, 0] - exteriors[0, 3]) / base).astype(int)
    photos, indices, coordinates = [], [], []
    half = np.array(FRAME) / 2.0
    for offset in range(-reach, reach + 1):
        k = nearest + offset
        valid = np.flatnonzero((k >= 0) & (k < len(exteriors)))
        xy = project(exteriors[k[valid]], interior, points[valid])
        inside = np.all(np.abs(xy) <= half, axis=1)
        photos.append(k[valid][inside])
        indices.append(valid[inside])
        coordinates.append(xy[inside])
    photo_index, point_index = np.concatenate(photos), np.concatenate(indices)
    order = np.lexsort((point_index, photo_index))
    return photo_index[order], point_index[order], np.concatenate(coordinates)[order]
