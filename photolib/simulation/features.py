"""The features of a landing site, built once for both simulators.

The stereo scene of the sequential system (photolib.simulation.stereo) and
the photo missions of the bundle (photolib.simulation.mission) place the
same kinds of features -- a gnomon, the lander's struts and edges, rock
faces, an inclined slab, boulders, a crater rim -- each with its own layout,
point ids and item names.  The points of each feature are computed here
from its layout (the callers draw the seeded numbers), and a gnomon comes
with both of its control items.
"""
import numpy as np

from ..model.control import ControlItem

__all__ = ["unit", "angle_at", "gnomon", "along_segment", "vertical_face", "on_plane", "on_sphere", "on_circle"]


def unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def angle_at(apex, p2, p3):
    """The angle (rad) at ``apex`` between the directions to p2 and p3."""
    a, b = np.asarray(p2) - apex, np.asarray(p3) - apex
    return float(np.arccos(np.clip(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)), -1.0, 1.0)))


def gnomon(ids, foot, heights, names, length=None, sigma=None):
    """A vertical rod: points {id: (x, y, z + h)} above ``foot`` (x, y, z) and its two control items.

    The vertical line through every point, Eq. (39), and the known distance
    between the first and the third point, Eq. (27), of value ``length``
    (default: the distance of the two points) and ``sigma``; ``names`` the
    two item names (line, length).
    """
    x, y, z = foot
    points = {pid: np.array([x, y, z + h], dtype=float) for pid, h in zip(ids, heights)}
    value = float(np.linalg.norm(points[ids[0]] - points[ids[2]])) if length is None else length
    return points, [ControlItem("vertical_line", tuple(ids), name=names[0]),
                    ControlItem("distance", (ids[0], ids[2]), value=value, sigma=sigma, name=names[1])]


def along_segment(a, b, fractions):
    """Points a + t (b - a) for each fraction t (a strut, an edge)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return [a + t * (b - a) for t in fractions]


def vertical_face(centre, base, trace, offsets):
    """Points of a vertical face: (along its horizontal ``trace``, height above ``base``) from (x, y) ``centre``."""
    cx, cy = centre
    return [np.array([cx + u * trace[0], cy + u * trace[1], base + h]) for u, h in offsets]


def on_plane(centre, normal, uv):
    """Points centre + u e1 + v e2 of the plane through ``centre`` with ``normal`` (e1 horizontal)."""
    e1 = unit(np.cross(normal, [0.0, 0.0, 1.0]))
    e2 = np.cross(normal, e1)
    return [centre + u * e1 + v * e2 for u, v in uv]


def on_sphere(centre, radius, azimuths, elevations):
    """Points of a sphere at the given azimuths and elevations (rad)."""
    return [centre + radius * np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
            for a, e in zip(azimuths, elevations)]


def on_circle(centre, radius, e1, e2, angles):
    """Points centre + r (cos t e1 + sin t e2) of a circle in the plane of e1, e2."""
    return [centre + radius * (np.cos(t) * e1 + np.sin(t) * e2) for t in angles]
