"""Seeded simulated surface missions for the simultaneous system (bundle).

A mission is a set of convergent photos taken by a rover or an astronaut
from camera stations about 1.5 m above the surface, the true object points
(terrain and man-made or natural features), the photo coordinates observed
with noise, and relative control of every kind with its true values.

Camera (a 35 mm-format close-range camera, the same for every photo):

* focal length f = 0.035 m, frame 0.036 x 0.024 m (x along the long side),
  principal point (x0, y0) = (0.0001, -0.00015) m from the frame centre;
* photo-coordinate noise sigma_photo = 5e-6 m (5 micrometres, about one
  pixel of a 5 micrometre sensor; 1.4e-4 rad, 1.4 mm at 10 m);
* a point is observed on a photo when it is in front of the camera (W < 0,
  see photolib.simultaneous) and inside the frame; no occlusion is modelled.

Object space: right-handed, Z up, metres.  Every camera looks within 60
degrees of the +Y direction (azimuth), so that phi of the omega-phi-kappa
angles stays well away from +-90 degrees (the gimbal lock of R_kappa R_phi
R_omega for a horizontal view along X).

Scenes:

* ``"surface"``: stations on an arc (radius about 9 m, south of the scene)
  looking at the scene centre; terrain points within 5 m of it (5-14 m from
  the cameras); a gnomon, a lander (level deck, a strut, a horizontal boom),
  a vertical rock face, an inclined slab, two boulders, a crater rim and three
  survey markers.
* ``"benchmark"``: a traverse along X (stations 2 m apart, alternately
  turned +-15 degrees so that neighbours converge) looking at a strip 4-20 m
  ahead; terrain points over the strip; one set of features every 40 m.

:func:`ring_mission` builds a ring network (stations on a circle looking
inward, every azimuth; 4 distances, a level platform and a vertical panel on
the far side of the pair with most common points) for the approximations of
large networks (benchmarks/approximations.py).

Point ids: ``t0001``... terrain; features by role (``gnomon_top``,
``deck_1``, ``rock_3``, ...; prefixed ``g2_``, ``g3_`` ... for the further
feature groups of the benchmark).  Photo ids ``P1``, ``P2``, ...
"""
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np

from ..model.control import ControlItem
from ..model.kinds import KIND_TABLE
from ..model.rotation import opk_from_matrix
from ..simultaneous.rays import project, rotation_matrices
from .features import along_segment, angle_at, gnomon, on_circle, on_plane, on_sphere, vertical_face

__all__ = ["FOCAL_LENGTH", "FRAME", "PRINCIPAL_POINT", "SIGMA_PHOTO", "PhotoTruth", "Observation",
    "Mission", "MissionArrays", "RelativeTruth", "simulate_mission", "ring_mission", "mission_arrays",
    "look_at"]

FOCAL_LENGTH = 0.035
FRAME = (0.036, 0.024)
PRINCIPAL_POINT = (0.0001, -0.00015)
SIGMA_PHOTO = 5e-6


@dataclass(frozen=True)
class PhotoTruth:
    """True orientation of one photo: interior (f, x0, y0), exterior (omega, phi, kappa, Xc, Yc, Zc)."""
    interior: np.ndarray
    exterior: np.ndarray


class Observation(NamedTuple):
    photo_id: str
    point_id: str
    xy: np.ndarray


class MissionArrays(NamedTuple):
    """The observations as arrays (index into photo_ids / point_ids)."""
    photo_ids: tuple
    point_ids: tuple
    photo_index: np.ndarray       # (N,)
    point_index: np.ndarray       # (N,)
    xy: np.ndarray                # (N, 2) observed photo coordinates
    interiors: np.ndarray         # (K, 3)
    exteriors: np.ndarray         # (K, 6) true
    object_points: np.ndarray     # (P, 3) true


@dataclass(frozen=True)
class RelativeTruth:
    """True relative orientation of a pair in the model frame of :func:`relative_orientation`.

    Model frame: the camera frame of the left photo, base of unit length.
    ``exterior_right`` = (omega, phi, kappa, bx, by, bz); object and model
    coordinates are related by Eq. (1): X = s R x + C.
    """
    exterior_right: np.ndarray
    scale: float
    rotation: np.ndarray
    translation: np.ndarray

    def to_object(self, model_points):
        return self.scale * np.asarray(model_points, float) @ self.rotation.T + self.translation

    def to_model(self, object_points):
        return (np.asarray(object_points, float) - self.translation) @ self.rotation / self.scale


@dataclass(frozen=True)
class Mission:
    """A simulated mission with its truth.

    ``photos`` {photo_id: PhotoTruth}; ``object_points`` {point_id: (3,)}
    true; the observations as arrays ``photo_index``, ``point_index`` (into
    ``photo_ids``, ``point_ids``), ``xy`` observed and ``xy_true``;
    ``control`` a list of ControlItem with true values (and sigmas where
    observed); ``blunders`` a tuple of (observation index, dx, dy) planted.
    """
    seed: int
    scene: str
    photos: dict
    object_points: dict
    photo_ids: tuple
    point_ids: tuple
    photo_index: np.ndarray
    point_index: np.ndarray
    xy: np.ndarray
    xy_true: np.ndarray
    control: list
    sigma_photo: float
    frame: tuple = FRAME
    blunders: tuple = ()
    dropped_control: tuple = field(default=())

    @property
    def n_observations(self):
        return len(self.xy)

    @property
    def observations(self):
        """List of Observation(photo_id, point_id, xy) (slow for large missions: use the arrays)."""
        return [Observation(self.photo_ids[k], self.point_ids[j], self.xy[n])
                for n, (k, j) in enumerate(zip(self.photo_index, self.point_index))]

    def photo_coordinates(self, photo_id):
        """{point_id: (x, y)} observed on one photo."""
        k = self.photo_ids.index(photo_id)
        rows = np.flatnonzero(self.photo_index == k)
        return {self.point_ids[self.point_index[n]]: self.xy[n] for n in rows}

    def exteriors(self):
        return np.array([self.photos[p].exterior for p in self.photo_ids])

    def interiors(self):
        return np.array([self.photos[p].interior for p in self.photo_ids])

    def points_array(self):
        return np.array([self.object_points[j] for j in self.point_ids])

    def true_relative_orientation(self, left, right):
        """RelativeTruth of the pair (left, right): rotation R_right R_left^T, unit base R_left (C_r - C_l)/s."""
        el, er = self.photos[left].exterior, self.photos[right].exterior
        Rl, Rr = rotation_matrices(np.vstack([el, er]))
        base = er[3:] - el[3:]
        scale = float(np.linalg.norm(base))
        exterior = np.concatenate([opk_from_matrix(Rr @ Rl.T), Rl @ base / scale])
        return RelativeTruth(exterior, scale, Rl.T.copy(), el[3:].copy())

    def with_blunder(self, index=None, size=None, direction=(1.0, 0.0)):
        """A new Mission with one observation displaced by ``size`` (default 20 sigma_photo).

        ``index`` None: a seeded random observation.  Returns (mission, index).
        """
        if index is None:
            index = int(np.random.default_rng([self.seed or 0, len(self.blunders) + 1]).integers(self.n_observations))
        if not 0 <= index < self.n_observations:
            raise IndexError(f"with_blunder: observation index {index} outside 0..{self.n_observations - 1}")
        size = 20.0 * self.sigma_photo if size is None else float(size)
        d = np.asarray(direction, dtype=float)
        d = size * d / np.linalg.norm(d)
        xy = self.xy.copy()
        xy[index] += d
        return replace(self, xy=xy, blunders=self.blunders + ((index, float(d[0]), float(d[1])),)), index


def mission_arrays(mission):
    """MissionArrays of a mission (photo and point indices, observed xy, true orientations and points)."""
    return MissionArrays(mission.photo_ids, mission.point_ids, mission.photo_index, mission.point_index,
                         mission.xy, mission.interiors(), mission.exteriors(), mission.points_array())


# ----------------------------------------------------------------------------
# cameras

def look_at(station, target, roll=0.0):
    """Exterior (6,) of a camera at ``station`` whose -z axis points at ``target``.

    Camera x to the right (horizontal), y up in the photo, then turned by
    ``roll`` about the viewing direction.  Rows of R are the camera axes in
    object space, so [U V W] = R (X - Xc).
    """
    station, target = np.asarray(station, float), np.asarray(target, float)
    view = target - station
    view /= np.linalg.norm(view)
    right = np.cross(view, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, view)
    c, s = np.cos(roll), np.sin(roll)
    right, up = c * right + s * up, -s * right + c * up
    R = np.vstack([right, up, -view])
    return np.concatenate([opk_from_matrix(R), station])


def _terrain_height(x, y):
    """A gently rolling surface (metres), with a shallow crater at (-2, -0.2)."""
    z = 0.12 * np.sin(0.7 * x + 0.3) * np.cos(0.5 * y) + 0.08 * np.cos(1.3 * x - 0.9 * y)
    r2 = (x + 2.0) ** 2 + (y + 0.2) ** 2
    return z - 0.25 * np.exp(-r2 / 0.8)


# ----------------------------------------------------------------------------
# features with their control

def _features(rng, origin, prefix, stations):
    """Feature points {id: xyz} and control items near ``origin`` (x, y) of the ground."""
    ox, oy = origin
    pts = {}
    control = []

    def ground(x, y):
        return float(_terrain_height(x, y))

    def add(name, xyz):
        pts[prefix + name] = np.asarray(xyz, dtype=float)
        return prefix + name

    def add_all(name, points):
        return [add(f"{name}_{i + 1}", xyz) for i, xyz in enumerate(points)]

    # gnomon: a vertical rod of known length, Eq. (39) with Eq. (30)
    gx, gy = ox - 1.0, oy - 1.5
    rod, items = gnomon([prefix + f"gnomon_{r}" for r in ("base", "mid", "top")], (gx, gy, ground(gx, gy)),
                        (0.02, 0.27, 0.52), (prefix + "gnomon vertical", prefix + "gnomon length"), sigma=0.0005)
    pts.update(rod)
    control.extend(items)
    # lander: level deck (Eq. 35), an inclined strut (Eq. 44-45), a horizontal boom (Eq. 41-42)
    lx, ly, deck_z = ox + 1.5, oy + 2.0, 1.1
    angles = np.deg2rad([200, 240, 280, 320, 0, 40]) + rng.uniform(-0.05, 0.05, 6)
    deck = [add(f"deck_{i + 1}", (lx + np.cos(a), ly + np.sin(a), deck_z)) for i, a in enumerate(angles)]
    control.append(ControlItem("horizontal_plane", deck, name=prefix + "lander deck"))
    top = np.array([lx + 0.9 * np.cos(np.deg2rad(250)), ly + 0.9 * np.sin(np.deg2rad(250)), deck_z - 0.15])
    foot = np.array([lx + 1.6 * np.cos(np.deg2rad(250)), ly + 1.6 * np.sin(np.deg2rad(250)), 0.0])
    foot[2] = ground(foot[0], foot[1]) + 0.05
    strut = add_all("strut", along_segment(top, foot, (0.0, 0.45, 1.0)))
    control.append(ControlItem("line", strut, name=prefix + "lander strut"))
    boom_dir = np.array([np.cos(np.deg2rad(20)), np.sin(np.deg2rad(20)), 0.0])
    boom = [add(f"boom_{i + 1}", (lx - 0.3, ly - 0.2, 1.6) + t * boom_dir) for i, t in enumerate((0.0, 0.35, 0.8))]
    control.append(ControlItem("horizontal_line", boom, name=prefix + "antenna boom"))
    # a known angle of the lander's design (Eq. 47): at the strut top between the foot and deck_1
    a, b, c = pts[strut[0]], pts[strut[2]], pts[deck[0]]
    control.append(ControlItem("angle", (strut[0], strut[2], deck[0]), value=angle_at(a, b, c), sigma=0.001,
                               name=prefix + "strut angle"))
    # a vertical rock face (Eq. 33), facing the cameras
    rx, ry = ox + 3.0, oy - 0.5
    along = np.array([np.cos(np.deg2rad(120)), np.sin(np.deg2rad(120)), 0.0])
    base_z = ground(rx, ry)
    offsets = zip(rng.uniform(0.0, 1.2, 5), rng.uniform(0.1, 0.9, 5))          # along the trace, height
    rock = add_all("rock", vertical_face((rx, ry), base_z, along, offsets))
    control.append(ControlItem("vertical_plane", rock, name=prefix + "rock face"))
    # an inclined slab (Eq. 37): normal tilted 35 degrees from the vertical
    sx, sy = ox - 2.6, oy + 1.6
    normal = np.array([np.sin(np.deg2rad(35)) * np.cos(np.deg2rad(-60)), np.sin(np.deg2rad(35)) * np.sin(np.deg2rad(-60)),
                       np.cos(np.deg2rad(35))])
    centre = np.array([sx, sy, ground(sx, sy) + 0.4])
    slab = add_all("slab", on_plane(centre, normal, rng.uniform(-0.5, 0.5, (5, 2))))
    control.append(ControlItem("plane", slab, name=prefix + "inclined slab"))
    # two boulders (Eq. 50): one of known radius, one of unknown radius
    for tag, (bx, by, radius, n, known) in {"boulder": (ox + 0.5, oy - 0.5, 0.4, 8, True),
                                            "stone": (ox - 0.6, oy + 2.6, 0.3, 6, False)}.items():
        centre = np.array([bx, by, ground(bx, by) + 0.8 * radius])
        azimuth = np.deg2rad(270) + rng.uniform(-1.2, 1.2, n)           # the side facing the cameras
        elevation = rng.uniform(0.0, 1.2, n)
        ids = add_all(tag, on_sphere(centre, radius, azimuth, elevation))
        control.append(ControlItem("sphere", ids, value=radius if known else None, sigma=0.002 if known else None,
                                   name=prefix + (f"boulder r={radius} m" if known else "boulder of unknown radius")))
    # a crater rim (Eq. 53-54): a circle tilted 3 degrees, radius unknown
    cx, cy, radius = ox - 2.0, oy - 0.2, 1.1
    tilt = np.deg2rad(3.0)
    normal = np.array([np.sin(tilt), 0.0, np.cos(tilt)])
    e1 = np.array([np.cos(tilt), 0.0, -np.sin(tilt)])
    e2 = np.cross(normal, e1)
    centre = np.array([cx, cy, ground(cx + radius, cy) + 0.05])
    rim = add_all("rim", on_circle(centre, radius, e1, e2,
                                   np.linspace(0, 2 * np.pi, 8, endpoint=False) + rng.uniform(-0.2, 0.2, 8)))
    control.append(ControlItem("circle", rim, name=prefix + "crater rim"))
    # three survey markers at equal height: a known horizontal angle at marker_1
    mz = 0.3
    m = [add(f"marker_{i + 1}", (ox + x, oy + y, mz)) for i, (x, y) in enumerate(((0.0, 0.8), (1.4, 0.5), (0.3, 2.0)))]
    control.append(ControlItem("horizontal_angle", m, value=angle_at(*(pts[p] for p in m)), sigma=0.0005,
                               name=prefix + "marker angle"))
    # a measured base between two camera stations (Eq. 27)
    (p1, c1), (p2, c2) = stations
    control.append(ControlItem("distance", (p1, p2), value=float(np.linalg.norm(c1 - c2)), sigma=0.001,
                               name=prefix + f"base {p1}-{p2}"))
    return pts, control


# ----------------------------------------------------------------------------
# scenes

def _surface_scene(rng, n_photos, n_terrain):
    span = np.deg2rad(min(120.0, 20.0 * (n_photos - 1)))
    azimuths = np.deg2rad(-90.0) + np.linspace(-span / 2, span / 2, n_photos)
    radius = 9.0 + rng.uniform(-0.3, 0.3, n_photos)
    stations = np.column_stack([radius * np.cos(azimuths), radius * np.sin(azimuths),
                                1.5 + rng.uniform(-0.1, 0.1, n_photos)])
    targets = np.column_stack([rng.uniform(-0.3, 0.3, (n_photos, 2)), np.full(n_photos, 0.3)])
    exteriors = np.array([look_at(s, t, r) for s, t, r in zip(stations, targets, rng.uniform(-0.03, 0.03, n_photos))])
    r = 5.0 * np.sqrt(rng.uniform(0, 1, n_terrain))
    a = rng.uniform(0, 2 * np.pi, n_terrain)
    xy = np.column_stack([r * np.cos(a), r * np.sin(a)])
    terrain = np.column_stack([xy, _terrain_height(xy[:, 0], xy[:, 1])])
    return exteriors, terrain, [(0.0, 0.0)], [(0, 1)]


def _benchmark_scene(rng, n_photos, n_terrain):
    spacing = 2.0
    length = spacing * (n_photos - 1)
    x = np.arange(n_photos) * spacing
    stations = np.column_stack([x, rng.uniform(-0.2, 0.2, n_photos), 1.5 + rng.uniform(-0.1, 0.1, n_photos)])
    turn = np.where(np.arange(n_photos) % 2 == 0, 1.0, -1.0) * np.tan(np.deg2rad(15.0)) * 11.0
    targets = np.column_stack([x + turn, np.full(n_photos, 11.0), np.zeros(n_photos)])
    exteriors = np.array([look_at(s, t, r) for s, t, r in zip(stations, targets, rng.uniform(-0.03, 0.03, n_photos))])
    xy = np.column_stack([rng.uniform(-3.0, length + 3.0, n_terrain), rng.uniform(4.0, 20.0, n_terrain)])
    terrain = np.column_stack([xy, _terrain_height(xy[:, 0] * 0.5, xy[:, 1] * 0.5)])
    n_groups = max(1, int(round(length / 40.0)))
    origins = [(length * (g + 0.5) / n_groups, 10.0) for g in range(n_groups)]
    pairs = [(min(int(round(o[0] / spacing)), n_photos - 2), min(int(round(o[0] / spacing)), n_photos - 2) + 1)
             for o in origins]
    return exteriors, terrain, origins, pairs


def _visibility(exteriors, interior, points, frame):
    """Photo coordinates and a visibility mask (K, P) of points (P, 3) on photos (K, 6)."""
    half = np.array(frame) / 2.0
    R = rotation_matrices(exteriors)
    xy = np.empty((len(exteriors), len(points), 2))
    seen = np.empty((len(exteriors), len(points)), dtype=bool)
    for k, ext in enumerate(exteriors):
        W = (points - ext[3:6]) @ R[k, 2]
        xy[k] = project(ext, interior, points)
        seen[k] = (W < 0) & np.all(np.abs(xy[k]) <= half, axis=1)
    return xy, seen


def simulate_mission(seed=0, n_photos=6, n_points=None, sigma_photo=SIGMA_PHOTO, scene="surface",
                     focal_length=FOCAL_LENGTH, principal_point=PRINCIPAL_POINT, frame=FRAME,
                     noisy_control=False):
    """A seeded simulated mission (see the module docstring for the scenes).

    ``n_points``: number of terrain points observed on >= 2 photos (default
    80 for "surface", 500 for "benchmark"); the feature points come on top.
    Points seen on fewer than 2 photos are dropped, and so are control items
    left with too few points (named in ``dropped_control``).
    ``noisy_control``: perturb each observed control value by its sigma
    (default False: true values).
    """
    if scene not in ("surface", "benchmark"):
        raise ValueError(f"simulate_mission: unknown scene {scene!r}; known: 'surface', 'benchmark'")
    if int(n_photos) < 2:
        raise ValueError(f"simulate_mission: needs at least 2 photos, got {n_photos}")
    if not (np.isfinite(sigma_photo) and sigma_photo >= 0):
        raise ValueError(f"simulate_mission: sigma_photo {sigma_photo} must be finite and >= 0")
    n_photos = int(n_photos)
    n_terrain = int(n_points) if n_points is not None else (80 if scene == "surface" else 500)
    rng = np.random.default_rng(seed)
    interior = np.array([focal_length, *principal_point], dtype=float)
    build = _surface_scene if scene == "surface" else _benchmark_scene
    exteriors, terrain, origins, pairs = build(rng, n_photos, int(np.ceil(1.5 * n_terrain)) + 20)
    photo_ids = tuple(f"P{k + 1}" for k in range(n_photos))

    features, control = {}, []
    for g, (origin, (a, b)) in enumerate(zip(origins, pairs)):
        stations = ((photo_ids[a], exteriors[a, 3:]), (photo_ids[b], exteriors[b, 3:]))
        pts, items = _features(rng, origin, "" if g == 0 else f"g{g + 1}_", stations)
        features.update(pts)
        control.extend(items)
    feature_xyz = np.array(list(features.values())).reshape(-1, 3)

    xy_t, seen_t = _visibility(exteriors, interior, terrain, frame)
    keep_t = np.flatnonzero(seen_t.sum(axis=0) >= 2)
    if len(keep_t) < n_terrain:
        raise ValueError(f"simulate_mission: only {len(keep_t)} of {n_terrain} terrain points are seen on 2 photos")
    keep_t = keep_t[:n_terrain]
    xy_f, seen_f = _visibility(exteriors, interior, feature_xyz, frame)
    keep_f = seen_f.sum(axis=0) >= 2

    width = max(4, len(str(n_terrain)))
    point_ids = tuple([p for p, k in zip(features, keep_f) if k] + [f"t{i + 1:0{width}d}" for i in range(n_terrain)])
    points = np.vstack([feature_xyz[keep_f], terrain[keep_t]])
    seen = np.hstack([seen_f[:, keep_f], seen_t[:, keep_t]])
    xy_all = np.concatenate([xy_f[:, keep_f], xy_t[:, keep_t]], axis=1)
    photo_index, point_index = np.nonzero(seen)
    xy_true = xy_all[photo_index, point_index]
    xy_obs = xy_true + sigma_photo * rng.standard_normal(xy_true.shape)

    known = set(point_ids) | set(photo_ids)
    kept_control, dropped = [], []
    for item in control:
        remaining = [p for p in item.points if p in known]
        if len(remaining) == len(item.points):
            kept_control.append(item)
        elif KIND_TABLE[item.kind].partial and len(remaining) >= KIND_TABLE[item.kind].min_points:
            kept_control.append(replace(item, points=tuple(remaining)))
        else:
            dropped.append(item.name)
    if noisy_control:
        kept_control = [_perturb(item, rng) for item in kept_control]

    return Mission(
        seed=seed, scene=scene,
        photos={p: PhotoTruth(interior.copy(), exteriors[k].copy()) for k, p in enumerate(photo_ids)},
        object_points={j: points[i].copy() for i, j in enumerate(point_ids)},
        photo_ids=photo_ids, point_ids=point_ids,
        photo_index=photo_index.astype(int), point_index=point_index.astype(int),
        xy=xy_obs, xy_true=xy_true, control=kept_control, sigma_photo=float(sigma_photo),
        frame=tuple(frame), dropped_control=tuple(dropped))


def ring_mission(seed=0, n_photos=50, n_points=5000, sigma_photo=SIGMA_PHOTO, radius=10.0, crowd=0.3):
    """A seeded ring network: ``n_photos`` stations on a circle looking inward and down at the ground.

    ``n_points`` terrain points 0.4 to 0.8 ``radius`` from the centre, a share
    ``crowd`` of them crowded in front of the stations at azimuth 0, so that
    the pair with most common points sees none of the control; the control
    stands on the far side (azimuth 180 degrees): 4 known distances
    (``bar_1`` ... ``bar_4``), a level platform (``hplane_table``, 6 points)
    and a vertical panel (``vplane_panel``, 6 points).  Every point is seen
    on >= 2 photos (the others are dropped); the ring starts 3 degrees off
    the X axis so that no view is horizontal along +-X.
    """
    if int(n_photos) < 4 or int(n_points) < 10:
        raise ValueError(f"ring_mission: needs >= 4 photos and >= 10 points, got {n_photos}, {n_points}")
    rng = np.random.default_rng(seed)
    interior = np.array([FOCAL_LENGTH, *PRINCIPAL_POINT])
    azimuths = np.deg2rad(3.0) + np.linspace(0.0, 2 * np.pi, int(n_photos), endpoint=False)
    ring = np.column_stack([np.cos(azimuths), np.sin(azimuths), np.zeros(len(azimuths))])
    stations = radius * ring + [0.0, 0.0, 2.0]
    targets = 0.66 * radius * ring
    exteriors = np.array([look_at(c, t, r) for c, t, r in zip(stations, targets, rng.uniform(-0.03, 0.03, len(ring)))])
    n_crowd = int(crowd * n_points)
    r = radius * np.sqrt(rng.uniform(0.16, 0.64, 2 * n_points))
    a = rng.uniform(0.0, 2 * np.pi, 2 * n_points)
    crowd_xy = np.column_stack([rng.uniform(0.5, 0.7, 2 * n_crowd) * radius, rng.uniform(-1.0, 1.0, 2 * n_crowd)])
    xy = np.vstack([crowd_xy, np.column_stack([r * np.cos(a), r * np.sin(a)])])
    terrain = np.column_stack([xy, _terrain_height(xy[:, 0], xy[:, 1])])
    far = np.array([-0.6 * radius, 0.0])
    table = [np.r_[far + [0.3 * np.cos(t), 0.3 * np.sin(t) - 0.5], 0.3]
             for t in np.linspace(0, 2 * np.pi, 6, endpoint=False)]
    panel = [np.r_[far + [-0.3, u], h] for u, h in zip(np.linspace(-0.1, 0.6, 6), (0.1, 0.7, 0.3, 0.6, 0.2, 0.5))]
    features = {f"table_{i + 1}": p for i, p in enumerate(table)} | {f"panel_{i + 1}": p for i, p in enumerate(panel)}
    ids = list(features)
    control = [ControlItem("horizontal_plane", ids[:6], name="hplane_table"),
               ControlItem("vertical_plane", ids[6:], name="vplane_panel")]
    for n, (a_, b_) in enumerate([(0, 3), (1, 4), (6, 11), (7, 10)]):
        d = float(np.linalg.norm(features[ids[a_]] - features[ids[b_]]))
        control.append(ControlItem("distance", (ids[a_], ids[b_]), value=d, sigma=0.001, name=f"bar_{n + 1}"))
    feature_xyz = np.array(list(features.values()))
    xy_t, seen_t = _visibility(exteriors, interior, terrain, FRAME)
    xy_f, seen_f = _visibility(exteriors, interior, feature_xyz, FRAME)
    if (seen_f.sum(axis=0) < 2).any():
        raise ValueError(f"ring_mission: control points seen on fewer than 2 photos: {seen_f.sum(axis=0)}")
    keep = np.flatnonzero(seen_t.sum(axis=0) >= 2)
    keep = np.r_[keep[keep < 2 * n_crowd][:n_crowd], keep[keep >= 2 * n_crowd][:n_points - n_crowd]]
    if len(keep) < n_points:
        raise ValueError(f"ring_mission: only {len(keep)} of {n_points} points are seen on 2 photos")
    photo_ids = tuple(f"P{k + 1}" for k in range(len(ring)))
    point_ids = tuple(ids + [f"t{i + 1:05d}" for i in range(len(keep))])
    points = np.vstack([feature_xyz, terrain[keep]])
    seen = np.hstack([seen_f, seen_t[:, keep]])
    photo_index, point_index = np.nonzero(seen)
    xy_true = np.concatenate([xy_f, xy_t[:, keep]], axis=1)[photo_index, point_index]
    xy_obs = xy_true + sigma_photo * rng.standard_normal(xy_true.shape)
    return Mission(
        seed=seed, scene="ring",
        photos={p: PhotoTruth(interior.copy(), exteriors[k].copy()) for k, p in enumerate(photo_ids)},
        object_points={j: points[i].copy() for i, j in enumerate(point_ids)},
        photo_ids=photo_ids, point_ids=point_ids, photo_index=photo_index.astype(int),
        point_index=point_index.astype(int), xy=xy_obs, xy_true=xy_true, control=control,
        sigma_photo=float(sigma_photo))


def _perturb(item, rng):
    if item.value is None or item.sigma is None:
        return item
    return replace(item, value=float(item.value + item.sigma * rng.standard_normal()))
