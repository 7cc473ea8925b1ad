"""Seeded simulation of relatively oriented stereo models of a lunar/planetary surface scene.

A :class:`Scene` lives in OBJECT space (right-handed, Z up).  Its frame is
defined by the lander, as the paper's known horizontal angle suggests
(Eq. (23)-(25)): the origin is the deck corner ``D1``, the deck edge
``D1 -> D2`` runs along +X and ``D1 -> D4`` along +Y; the deck is the plane
Z = 0 and the ground lies about 1.2 m below it.  The scene holds

* terrain points ``T01 ...`` on gently rolling ground;
* the lander: its deck (a horizontal plane, three horizontal edges), four
  vertical legs (vertical lines), a front and a back panel parallel to the
  XZ-plane, a side panel parallel to the YZ-plane, a slanted strut (an
  inclined line) and the stereo camera pair on its mast (the base is a known
  distance, Eq. (3));
* a gnomon: a vertical rod of known length;
* two rock faces (vertical planes at seeded azimuths) and an inclined slab;
* a boulder (sphere) and a crater rim (a near-horizontal circle).

Every piece of relative control is a :class:`photolib.model.control.ControlItem`
carrying its TRUE value (distances, angles, radii).

:func:`stereo_model` maps a scene into an arbitrary model frame, the inverse
of Eq. (1) X = s R x + C with a seeded (s, omega, phi, kappa, C), and adds
Gaussian noise of standard deviation ``noise_sigma`` (model units) to every
model coordinate (object points and camera stations).  :func:`case_scene`
builds the stereo model of one named case of the paper, with only that
case's control items.
"""
from dataclasses import dataclass, field, replace
import math

import numpy as np

from ..model.control import EXACT_POINTS, MIN_POINTS, ControlError, ControlItem
from ..model.geometry import principal_axes
from ..model.rotation import rotation_opk
from .features import along_segment, angle_at, gnomon, on_circle, on_plane, on_sphere, unit, vertical_face

__all__ = ["Scene", "StereoModel", "surface_scene", "stereo_model", "case_scene", "CASES",
    "random_similarity", "extend_plane"]

DECK_HEIGHT = 1.2          # deck above the ground near the lander (m)
BASE = 1.0                 # stereo base on the mast (m)


@dataclass
class Scene:
    """An object-space scene: points, camera stations and its relative control.

    ``object_points`` and ``camera_stations`` map ids to (3,) arrays in the
    object frame; ``control`` maps item names to ControlItems with true
    values; ``features`` holds the true geometry behind each item (normals,
    directions, centres, radii) for plots and checks.
    """
    object_points: dict
    camera_stations: dict
    control: dict
    features: dict
    seed: int

    @property
    def coordinates(self):
        """Object points and camera stations in one lookup."""
        return {**self.object_points, **self.camera_stations}


@dataclass
class StereoModel:
    """A relatively oriented stereo model: model coordinates with noise and the truth.

    ``true_parameters`` are the seven parameters of Eq. (1) X = s R x + C
    (R = R_kappa R_phi R_omega) that map the noise-free model back onto the
    scene; ``sigma`` is the standard deviation of the noise added to each
    model coordinate; ``items`` are the control items of the case (all the
    scene's control for a full model).
    """
    model_points: dict
    camera_stations: dict
    true_parameters: dict
    sigma: float
    items: list
    scene: Scene
    true_model_points: dict
    true_camera_stations: dict
    case: str = ""
    seed: int = 0
    control: dict = field(default_factory=dict)

    @property
    def coordinates(self):
        """Model points and model camera stations in one lookup."""
        return {**self.model_points, **self.camera_stations}

    @property
    def true_rotation(self):
        p = self.true_parameters
        return rotation_opk(p["omega"], p["phi"], p["kappa"])

    @property
    def true_translation(self):
        p = self.true_parameters
        return np.array([p["Cx"], p["Cy"], p["Cz"]])

    def to_object(self, xyz):
        """Eq. (1) with the true parameters: model coordinates (..., 3) -> object."""
        x = np.asarray(xyz, dtype=float)
        return self.true_parameters["s"] * x @ self.true_rotation.T + self.true_translation

    def object_point(self, pid):
        """True object coordinates of a point or camera station id."""
        return np.asarray(self.scene.coordinates[pid], dtype=float)


# --------------------------------------------------------------------------- scene

def _ground(rng):
    """A smooth seeded ground height function Z(X, Y) about 1.2 m below the deck."""
    a, b = rng.uniform(0.05, 0.15, size=2)
    fx, fy = rng.uniform(0.2, 0.5, size=2)
    px, py = rng.uniform(0, 2 * np.pi, size=2)

    def height(X, Y):
        return -DECK_HEIGHT + a * np.sin(fx * X + px) + b * np.cos(fy * Y + py)
    return height


def _extra_fractions(line_points):
    """Fractions in (0, 1) of the points a line gets beyond its first three."""
    n = max(int(line_points) - 3, 0)
    return tuple(float(t) for t in np.linspace(0.1, 0.9, n + 2)[1:-1]) if n else ()


def _lander(points, control, features, line_points=3):
    deck = {"D1": (0, 0, 0), "D2": (2, 0, 0), "D3": (2, 2, 0), "D4": (0, 2, 0),
            "D5": (1, 0, 0), "D6": (1, 1, 0), "D7": (0, 1, 0), "D8": (1, 2, 0)}
    points.update({k: np.array(v, float) for k, v in deck.items()})
    edges = {"deck_edge_x": ("D1", "D2", "D5"), "deck_edge_y": ("D1", "D4", "D7"), "deck_edge_back": ("D4", "D3", "D8")}
    for name, ids in edges.items():           # more points between the ends when line_points > 3
        fractions = _extra_fractions(line_points)
        extra = tuple(f"{name}_{j}" for j in range(1, len(fractions) + 1))
        points.update(zip(extra, along_segment(points[ids[0]], points[ids[1]], fractions)))
        control[name] = ControlItem("horizontal_line", ids + tuple(extra), name=name)
    control["deck"] = ControlItem("horizontal_plane", ("D1", "D2", "D3", "D4", "D6", "D8"), name="deck")
    control["deck_corner"] = ControlItem("horizontal_angle", ("D1", "D2", "D4"), value=math.pi / 2,
                                         name="deck_corner")
    control["deck_corner_along_Y"] = ControlItem("horizontal_angle", ("D1", "D4", "D2"), value=math.pi / 2,
                                                 axis="Y", name="deck_corner_along_Y")
    control["deck_corner_along_X"] = ControlItem("horizontal_angle", ("D1", "D2", "D4"), value=math.pi / 2,
                                                 axis="X", name="deck_corner_along_X")
    control["apex_origin"] = ControlItem("control_point", ("D1",), value=(0.0, 0.0, 0.0), name="apex_origin")
    features["deck"] = {"normal": np.array([0.0, 0.0, 1.0])}
    # legs: vertical lines just outside the deck corners, down to the ground
    for k, (x, y) in enumerate(((-0.1, -0.1), (2.1, -0.1), (2.1, 2.1), (-0.1, 2.1)), start=1):
        heights = (-0.15, -0.65, -1.15) + tuple(-0.15 - t for t in _extra_fractions(line_points))
        ids = tuple(f"L{k}{chr(ord('a') + j)}" for j in range(len(heights)))
        for pid, z in zip(ids, heights):
            points[pid] = np.array([x, y, z])
        control[f"leg_{k}"] = ControlItem("vertical_line", ids, name=f"leg_{k}")
    # panels below the deck: front and back parallel to XZ, side parallel to YZ
    panel_uv = ((0.35, -0.25), (1.65, -0.25), (1.0, -0.9), (0.4, -0.8), (1.6, -0.7), (1.0, -0.4))
    for name, const, axis, prefix in (("front_panel", 0.3, "XZ", "F"), ("back_panel", 1.7, "XZ", "B"),
                                      ("side_panel", 0.3, "YZ", "S")):
        ids = tuple(f"{prefix}{k}" for k in range(1, len(panel_uv) + 1))
        for pid, (u, z) in zip(ids, panel_uv):
            points[pid] = np.array([u, const, z]) if axis == "XZ" else np.array([const, u, z])
        control[name] = ControlItem("vertical_plane", ids, axis=axis, name=name)
        features[name] = {"normal": np.array([0.0, 1.0, 0.0]) if axis == "XZ" else np.array([1.0, 0.0, 0.0])}
    for name in ("back_panel",):  # the back panel is used as a plain vertical plane too
        features[name]["parallel_to"] = "front_panel"
    control["panel_angle"] = ControlItem(
        "vertical_angle", ("F3", "F1", "F2"),
        value=angle_at(points["F3"], points["F1"], points["F2"]), name="panel_angle")
    # a slanted strut from the deck edge to a foot pad: an inclined line
    top, foot = np.array([2.3, 0.5, -0.2]), np.array([3.1, 0.9, -1.1])
    ids = ("U1", "U2", "U3", "U4")
    points.update(zip(ids, along_segment(top, foot, (0.0, 1.0, 0.35, 0.7))))
    control["strut"] = ControlItem("line", ids, name="strut")
    features["strut"] = {"direction": unit(foot - top)}
    # the stereo pair on the mast, base along X
    cameras = {"camera_left": np.array([1.0 - BASE / 2, 1.0, 1.5]),
               "camera_right": np.array([1.0 + BASE / 2, 1.0, 1.5])}
    control["base"] = ControlItem("distance", ("camera_left", "camera_right"), value=BASE, name="base")
    return cameras


def _rock_face(name, prefix, centre, azimuth, ground, points, control, features, n=6):
    """A vertical face: points spread along its horizontal trace and in height."""
    t = np.array([math.cos(azimuth), math.sin(azimuth), 0.0])
    uv = [(-1.2, 0.2), (1.2, 0.3), (0.1, 1.5), (-0.7, 1.0), (0.8, 1.1), (0.0, 0.6), (-1.0, 1.4), (1.0, 0.7)][:n]
    ids = tuple(f"{prefix}{k}" for k in range(1, n + 1))
    points.update(zip(ids, vertical_face(centre, ground(*centre), t, uv)))
    control[name] = ControlItem("vertical_plane", ids, name=name)
    features[name] = {"normal": np.array([-t[1], t[0], 0.0]), "azimuth": azimuth}


def surface_scene(seed=0, line_points=3):
    """A seeded extraterrestrial surface scene in object space (Z up); see the module docstring.

    ``line_points`` is the number of points on the gnomon, each leg and each
    deck edge (default 3; more points lie between the first ones).
    """
    rng = np.random.default_rng(np.random.SeedSequence([1970, int(seed)]))
    ground = _ground(rng)
    points, control, features = {}, {}, {}
    cameras = _lander(points, control, features, line_points)
    # terrain points around the lander (not under it)
    xy = rng.uniform([-8.0, -10.0], [8.0, 6.0], size=(60, 2))
    xy = xy[(np.abs(xy[:, 0] - 1.0) > 2.0) | (np.abs(xy[:, 1] - 1.0) > 2.0)][:30]
    for k, (x, y) in enumerate(xy, start=1):
        points[f"T{k:02d}"] = np.array([x, y, ground(x, y)])
    # gnomon: a vertical rod of known length
    g = np.array([3.0, -3.0]) + rng.uniform(-0.5, 0.5, size=2)
    length = 0.5
    heights = (0.0, 0.3 * length, length) + tuple(length * t for t in _extra_fractions(line_points))
    ids = tuple(f"G{k}" for k in range(1, len(heights) + 1))      # base, low, top, then any further ones
    rod, items = gnomon(ids, (g[0], g[1], ground(*g)), heights, ("gnomon", "gnomon_length"), length=length)
    points.update(rod)
    control.update((item.name, item) for item in items)
    # two rock faces at seeded, well separated azimuths, never along an axis
    a1 = math.radians(rng.uniform(20, 70))
    a2 = a1 + math.radians(rng.uniform(50, 110))
    _rock_face("rock_face_1", "R", np.array([-4.0, 3.0]), a1, ground, points, control, features)
    _rock_face("rock_face_2", "Q", np.array([5.0, 3.5]), a2, ground, points, control, features)
    # an inclined slab
    tilt, az = math.radians(rng.uniform(25, 40)), rng.uniform(0, 2 * np.pi)
    normal = np.array([math.sin(tilt) * math.cos(az), math.sin(tilt) * math.sin(az), math.cos(tilt)])
    centre = np.array([5.0, -5.0, ground(5.0, -5.0) + 0.5])
    uv = ((-1.0, -0.8), (1.0, -0.6), (0.1, 1.0), (-0.6, 0.5), (0.7, 0.4), (0.0, -0.1))
    ids = tuple(f"P{k}" for k in range(1, len(uv) + 1))
    points.update(zip(ids, on_plane(centre, normal, uv)))
    control["slab"] = ControlItem("plane", ids, name="slab")
    features["slab"] = {"normal": normal}
    # a boulder: points on its upper, visible part
    radius = rng.uniform(0.4, 0.6)
    bc = np.array([-2.5, -4.5, ground(-2.5, -4.5) + 0.6 * radius])
    ids = tuple(f"K{k}" for k in range(1, 9))
    azimuths = [2 * np.pi * k / 8 + 0.3 for k in range(8)]
    elevations = [math.radians(e) for e in (60, 10, 35, -15, 50, 0, 25, -10)]
    points.update(zip(ids, on_sphere(bc, radius, azimuths, elevations)))
    control["boulder"] = ControlItem("sphere", ids, name="boulder")
    control["boulder_sized"] = ControlItem("sphere", ids, value=radius, name="boulder_sized")
    features["boulder"] = {"centre": bc, "radius": radius}
    # a crater rim: a near-horizontal circle
    rim_radius = rng.uniform(2.5, 3.5)
    cc = np.array([-3.0, -9.0, ground(-3.0, -9.0) + 0.2])
    tilt, az = math.radians(rng.uniform(0, 3)), rng.uniform(0, 2 * np.pi)
    normal = np.array([math.sin(tilt) * math.cos(az), math.sin(tilt) * math.sin(az), math.cos(tilt)])
    e1 = unit(np.cross(normal, [1.0, 0.0, 0.0]))
    e2 = np.cross(normal, e1)
    ids = tuple(f"C{k}" for k in range(1, 9))
    angles = [2 * np.pi * k / 8 + rng.uniform(-0.2, 0.2) for k in range(8)]
    points.update(zip(ids, on_circle(cc, rim_radius, e1, e2, angles)))
    control["crater_rim"] = ControlItem("circle", ids, name="crater_rim")
    control["crater_rim_sized"] = ControlItem("circle", ids, value=rim_radius, name="crater_rim_sized")
    features["crater_rim"] = {"centre": cc, "radius": rim_radius, "normal": normal}
    # a known (general) angle between three terrain points
    control["terrain_angle"] = ControlItem(
        "angle", ("T01", "T02", "T03"),
        value=angle_at(points["T01"], points["T02"], points["T03"]), name="terrain_angle")
    return Scene(object_points=points, camera_stations=cameras, control=control,
                 features=features, seed=int(seed))


# --------------------------------------------------------------------------- model frame

def random_similarity(rng):
    """Seeded true parameters of Eq. (1): the model frame is arbitrary in scale, attitude, position.

    s is log-uniform in [0.2, 5], omega and phi uniform in [-0.6, 0.6] rad (the
    model z axis stays within about 50 degrees of the vertical, so "up" is the
    model's +z side, as for photographs taken from a lander), kappa uniform in
    [-pi, pi), C normal with 5 m standard deviation.
    """
    s = float(np.exp(rng.uniform(np.log(0.2), np.log(5.0))))
    omega, phi = (float(v) for v in rng.uniform(-0.6, 0.6, size=2))
    kappa = float(rng.uniform(-np.pi, np.pi))
    C = rng.normal(0.0, 5.0, size=3)
    return {"s": s, "omega": omega, "phi": phi, "kappa": kappa,
            "Cx": float(C[0]), "Cy": float(C[1]), "Cz": float(C[2])}


def _to_model(X, p):
    R = rotation_opk(p["omega"], p["phi"], p["kappa"])
    C = np.array([p["Cx"], p["Cy"], p["Cz"]])
    return (np.asarray(X, float) - C) @ R / p["s"]   # x = R^T (X - C) / s, inverse of Eq. (1)


def stereo_model(seed=0, noise_sigma=0.0, scene=None, items=None, parameters=None):
    """A relatively oriented stereo model of ``scene`` in a seeded arbitrary frame.

    Parameters
    ----------
    seed : int
        Seeds the scene (when ``scene`` is None), the model frame and the noise.
    noise_sigma : float
        Standard deviation of the Gaussian noise added to every model
        coordinate, in model units (>= 0).
    scene : Scene, optional
        Default ``surface_scene(seed)``.
    items : list of ControlItem, optional
        The control items the model carries (default: all of the scene's).
    parameters : dict, optional
        True (s, omega, phi, kappa, Cx, Cy, Cz); default :func:`random_similarity`.

    Returns
    -------
    StereoModel
        Model coordinates x = R^T (X - C) / s plus noise, the true parameters.
    """
    if not (np.isfinite(noise_sigma) and noise_sigma >= 0):
        raise ValueError(f"stereo_model: noise_sigma must be finite and >= 0, got {noise_sigma}")
    scene = surface_scene(seed) if scene is None else scene
    rng = np.random.default_rng(np.random.SeedSequence([2024, int(seed)]))
    p = dict(random_similarity(rng) if parameters is None else parameters)

    def noisy(coords):
        true = {k: _to_model(v, p) for k, v in coords.items()}
        return true, {k: v + rng.normal(0.0, noise_sigma, size=3) for k, v in true.items()}

    true_points, points = noisy(scene.object_points)
    true_cameras, cameras = noisy(scene.camera_stations)
    items = list(scene.control.values()) if items is None else list(items)
    return StereoModel(model_points=points, camera_stations=cameras, true_parameters=p,
                       sigma=float(noise_sigma), items=items, scene=scene,
                       true_model_points=true_points, true_camera_stations=true_cameras,
                       seed=int(seed), control=dict(scene.control))


# --------------------------------------------------------------------------- paper cases

def _sphere_without(scene):
    return [scene.control["boulder"]]


CASES = {
    # name: (what the paper does, builder scene -> list of control items)
    "one_known_distance": ("scale from the base, Eq. (2)-(3)", lambda sc: [sc.control["base"]]),
    "one_vertical_plane": ("rotation about the trace, Eq. (5)-(12)", lambda sc: [sc.control["rock_face_1"]]),
    "vertical_plane_parallel_to_XZ": ("omega, kappa, Eq. (13)-(14)", lambda sc: [sc.control["front_panel"]]),
    "vertical_plane_parallel_to_YZ": ("phi, kappa, Eq. (14) for the YZ-plane", lambda sc: [sc.control["side_panel"]]),
    "two_nonparallel_vertical_planes": ("omega, phi, Eq. (15)-(17)",
                                        lambda sc: [sc.control["rock_face_1"], sc.control["rock_face_2"]]),
    "two_parallel_vertical_planes": ("parallel planes cannot level, Eq. (15)-(17)",
                                     lambda sc: [replace(sc.control["front_panel"], axis=""),
                                                 replace(sc.control["back_panel"], axis="")]),
    "one_horizontal_plane": ("omega, phi, Eq. (18)-(19)", lambda sc: [sc.control["deck"]]),
    "one_inclined_plane": ("nothing", lambda sc: [sc.control["slab"]]),
    "one_vertical_line": ("omega, phi, Eq. (20)-(21)", lambda sc: [sc.control["gnomon"]]),
    "two_vertical_lines": ("omega, phi, Eq. (20)-(21)", lambda sc: [sc.control["leg_1"], sc.control["leg_3"]]),
    "one_horizontal_line": ("single rotation, Eq. (22)", lambda sc: [sc.control["deck_edge_x"]]),
    "two_nonparallel_horizontal_lines": ("omega, phi, Eq. (22)",
                                         lambda sc: [sc.control["deck_edge_x"], sc.control["deck_edge_y"]]),
    "two_parallel_horizontal_lines": ("parallel lines cannot level, Eq. (22)",
                                      lambda sc: [sc.control["deck_edge_x"], sc.control["deck_edge_back"]]),
    "one_inclined_line": ("nothing", lambda sc: [sc.control["strut"]]),
    "known_angle": ("nothing: angles survive relative orientation", lambda sc: [sc.control["terrain_angle"]]),
    "known_horizontal_angle": ("as a horizontal plane: omega, phi", lambda sc: [sc.control["deck_corner"]]),
    "known_vertical_angle": ("as a vertical plane: one rotation", lambda sc: [sc.control["panel_angle"]]),
    "horizontal_angle_side_along_Y_apex_origin": (
        "omega, phi, kappa by Eq. (23)-(25), translations by the apex",
        lambda sc: [sc.control["deck_corner_along_Y"], sc.control["apex_origin"]]),
    "known_shape_without_dimensions": ("nothing", _sphere_without),
    "known_shape_with_dimensions": ("scale", lambda sc: [sc.control["boulder_sized"]]),
    "known_circle_with_radius": ("scale", lambda sc: [sc.control["crater_rim_sized"]]),
    # combinations (general solver, photolib.sequential.absolute_orientation)
    "horizontal_plane_and_vertical_plane": ("omega, phi: a vertical plane adds nothing once levelled",
                                            lambda sc: [sc.control["deck"], sc.control["rock_face_1"]]),
    "horizontal_plane_and_plane_parallel_to_XZ": ("omega, phi, kappa",
                                                  lambda sc: [sc.control["deck"], sc.control["front_panel"]]),
    # "no valuable information unless more than one (line or plane) are given": one tilt each, combined
    "vertical_plane_and_horizontal_line": ("omega, phi: the face's trace is not perpendicular to the edge",
                                           lambda sc: [sc.control["rock_face_1"], sc.control["deck_edge_x"]]),
    "vertical_plane_containing_horizontal_line": ("omega, phi: the plane fixes the tilt the line leaves free",
                                                  lambda sc: [replace(sc.control["front_panel"], axis=""),
                                                              sc.control["deck_edge_x"]]),
    "vertical_plane_perpendicular_to_horizontal_line": ("one tilt: both fix the rotation about the same axis",
                                                        lambda sc: [replace(sc.control["side_panel"], axis=""),
                                                                    sc.control["deck_edge_x"]]),
    "base_and_angle_along_Y_apex_origin": ("all seven: scale by the base, the rest by the angle and apex",
                                           lambda sc: [sc.control["base"], sc.control["deck_corner_along_Y"],
                                                       sc.control["apex_origin"]]),
    "one_full_control_point": ("the three translations", lambda sc: _control_points(sc, ("T01",))),
    "two_full_control_points": ("all but the rotation about the line through them",
                                lambda sc: _control_points(sc, ("T01", "T05"))),
    "three_full_control_points": ("all seven", lambda sc: _control_points(sc, ("T01", "T05", "T09"))),
    "three_heights_and_base": ("s, omega, phi and Cz from three known heights and the base",
                               lambda sc: [sc.control["base"]] + _control_points(sc, ("T01", "T05", "T09"),
                                                                                 known="Z")),
    "everything": ("all seven, redundantly", lambda sc: [sc.control[n] for n in (
        "base", "gnomon_length", "deck", "front_panel", "gnomon", "leg_1", "rock_face_1", "rock_face_2",
        "deck_edge_y", "deck_corner_along_Y", "apex_origin", "boulder_sized", "crater_rim", "slab", "strut")]),
}


def _control_points(scene, ids, known="XYZ"):
    """Full (or partial: only the coordinates in ``known``) control points with their true coordinates."""
    items = []
    for pid in ids:
        X = scene.object_points[pid]
        value = tuple(float(X[k]) if "XYZ"[k] in known else None for k in range(3))
        items.append(ControlItem("control_point", (pid,), value=value, name=f"control_{pid}"))
    return items


def _truncate(item, n_points):
    if n_points is None or item.kind in EXACT_POINTS:
        return item
    n = max(int(n_points), MIN_POINTS[item.kind])
    return replace(item, points=item.points[:n])


def case_scene(name, seed=0, noise_sigma=0.0, n_points=None):
    """The stereo model of one named case of the paper, carrying only that case's control.

    ``name`` is a key of :data:`CASES` (the names of the determinability
    table); ``n_points`` keeps the first n points of every item with a point
    list (at least the item's minimum), e.g. 3 for the unique case of a
    vertical plane; lines (gnomon, legs, deck edges) get that many points.
    """
    if name not in CASES:
        raise KeyError(f"unknown case {name!r}; known: {', '.join(CASES)}")
    scene = surface_scene(seed, line_points=max(3, int(n_points or 3)))
    items = [_truncate(item, n_points) for item in CASES[name][1](scene)]
    model = stereo_model(seed, noise_sigma, scene=scene, items=items)
    model.case = name
    return model


# --------------------------------------------------------------------------- more points on a plane

def _in_plane_basis(P):
    """Centroid, two in-plane unit vectors and the unit normal of points P (n, 3) (SVD)."""
    centre, sv, Vt = principal_axes(P)
    if len(P) < 3 or sv[1] <= 1e-9 * sv[0]:
        raise ControlError("the points do not span a plane")
    return centre, Vt[0], Vt[1], Vt[2]


def extend_plane(scene, item, n_points, seed=0, prefix=None):
    """A copy of ``scene`` with ``item`` grown to ``n_points`` points on its true plane.

    The new points are seeded, spread uniformly over the rectangle that the
    item's points span in their plane (for a vertical plane: along its trace
    and in height), named ``<prefix>1, <prefix>2, ...`` (default: the item's
    name and '+').  Returns ``(scene, item)``: the new Scene (the original is
    unchanged; the new item also replaces the old one in ``scene.control``)
    and the grown ControlItem.  Fewer points than the item has: the first
    ``n_points`` are kept.
    """
    n_points = int(n_points)
    if n_points < 3:
        raise ControlError(f"{item.label}: a plane needs at least 3 points, asked for {n_points}")
    if n_points <= len(item.points):
        grown = replace(item, points=item.points[:n_points])
        return replace(scene, control={**scene.control, item.name: grown}), grown
    P = np.array([scene.coordinates[p] for p in item.points], dtype=float)
    centre, e1, e2, _ = _in_plane_basis(P)
    if item.kind == "vertical_plane":              # in-plane axes: the horizontal trace and the vertical
        normal = np.cross(e1, e2)
        e1 = np.array([-normal[1], normal[0], 0.0]) / np.hypot(normal[0], normal[1])
        e2 = np.array([0.0, 0.0, 1.0])
    u, v = (P - centre) @ e1, (P - centre) @ e2
    rng = np.random.default_rng(np.random.SeedSequence([1970, int(seed), n_points]))
    extra = n_points - len(item.points)
    uv = rng.uniform([u.min(), v.min()], [u.max(), v.max()], size=(extra, 2))
    prefix = prefix or f"{item.name}+"
    new = {f"{prefix}{k}": centre + a * e1 + b * e2 for k, (a, b) in enumerate(uv, start=1)}
    clash = set(new) & set(scene.coordinates)
    if clash:
        raise ControlError(f"{item.label}: new point ids {sorted(clash)} exist already (choose another prefix)")
    grown = replace(item, points=item.points + tuple(new))
    scene = replace(scene, object_points={**scene.object_points, **new},
                    control={**scene.control, item.name: grown})
    return scene, grown
