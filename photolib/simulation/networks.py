"""A small simulated network of convergent photos, for scenes the surface mission does not hold.

:func:`small_network` photographs given object points from given camera
stations (a tiny two-photo bundle, a line parallel to the YZ-plane, ...)
with the camera of photolib.simulation.mission, and returns the Bundle
with seeded approximations and the truth.
"""
import numpy as np

from ..simultaneous.bundle import Bundle
from ..simultaneous.rays import project, rotation_matrices
from .mission import FOCAL_LENGTH, FRAME, PRINCIPAL_POINT, SIGMA_PHOTO, look_at

__all__ = ["small_network"]


def small_network(points, stations, target=None, sigma=SIGMA_PHOTO, seed=0, perturb=(1e-3, 1e-2),
                  focal_length=FOCAL_LENGTH, principal_point=PRINCIPAL_POINT, frame=FRAME):
    """A Bundle of convergent photos of ``points`` {id: (3,)} from ``stations`` (K, 3).

    Every camera looks at ``target`` (default: the centroid of the points),
    as :func:`photolib.simulation.mission.look_at` builds it; a point is observed where
    it is in front of the camera and inside the frame, with Gaussian noise
    ``sigma`` (seeded).  The approximations are the truth perturbed by
    ``perturb`` = (radians, metres), seeded.  Returns (bundle, truth) with
    truth = {"photos": {id: (6,)}, "points": {id: (3,)}}.
    """
    ids = list(points)
    X = np.array([points[q] for q in ids], dtype=float).reshape(-1, 3)
    stations = np.asarray(stations, dtype=float).reshape(-1, 3)
    target = X.mean(axis=0) if target is None else np.asarray(target, dtype=float)
    rng = np.random.default_rng(seed)
    interior = np.array([focal_length, *principal_point], dtype=float)
    exteriors = np.array([look_at(s, target) for s in stations])
    photo_ids = [f"P{k + 1}" for k in range(len(stations))]
    R = rotation_matrices(exteriors)
    bundle = Bundle()
    seen = np.zeros(len(ids), dtype=int)
    rows = []
    for k, (pid, ext) in enumerate(zip(photo_ids, exteriors)):
        xy = project(ext, interior, X)
        visible = ((X - ext[3:]) @ R[k, 2] < 0) & np.all(np.abs(xy) <= np.array(frame) / 2, axis=1)
        seen += visible
        rows.append((pid, np.flatnonzero(visible), xy))
    lonely = [ids[j] for j in np.flatnonzero(seen < 2)]
    if lonely:
        raise ValueError(f"small_network: points {lonely[:5]} are seen on fewer than two photos")
    angle, length = perturb
    for pid, ext in zip(photo_ids, exteriors):
        approx = ext + rng.normal(0.0, [angle] * 3 + [length] * 3)
        bundle.add_photo(pid, focal_length, principal_point, exterior=approx)
    for q, x in zip(ids, X):
        bundle.add_point(q, x + rng.normal(0.0, length, 3))
    for pid, visible, xy in rows:
        noisy = xy[visible] + sigma * rng.standard_normal((len(visible), 2))
        bundle.add_observations([pid] * len(visible), [ids[j] for j in visible], noisy, sigma if sigma > 0 else 1e-6)
    truth = {"photos": dict(zip(photo_ids, exteriors)), "points": dict(zip(ids, X))}
    return bundle, truth
