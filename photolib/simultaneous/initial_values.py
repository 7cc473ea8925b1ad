"""Initial approximations of a bundle along the paper's path.

Relative orientation of a stereo pair from photo coordinates alone (one
photo held fixed, the base of unit length), further photos by resection
and points by intersection (photolib.simultaneous) until the whole block
stands in that model frame, then ONE sequential absolute orientation of
the whole block, as one model, with all the relative control and control
points it holds (photolib.sequential.absolute_orientation, Eq. (1)).  Orienting the
block rather than the first pair brings every control item to bear, also
when the pair with most common points carries none, and puts exactly held
control points where they are held.
"""
from dataclasses import replace

import numpy as np

from ..model.control import ControlError
from ..model.geometry import PARAMETERS
from ..model.kinds import KIND_TABLE, START_PRIORITY
from ..model.rotation import opk_from_matrix, rotation_opk
from ..sequential.absolute_orientation import absolute_orientation
from . import intersection, relative, resection
from .bundle_terms import BundleError
from .shapes import radius, start_values

__all__ = ["initial_values", "photo_in_object_space"]

# The block's absolute orientation only starts the bundle, which refines every value to its own
# tolerance: 1e-8 (relative corrections) saves a third of the orientation's iterations.
APPROXIMATION_TOLERANCE = 1e-8


def initial_values(bundle, pair=None, up=(0.0, 1.0, 0.0)):
    """Approximations along the paper's path; fills the bundle's missing values and returns a report.

    1. relative orientation of a stereo pair from photo coordinates alone
       (photolib.simultaneous: the left photo held fixed, the base of unit
       length) -- the pair with most common points, or ``pair``;
    2. further photos by resection, further points by intersection, in that
       model frame, until every photo and point has a value;
    3. the sequential absolute orientation of the whole block with all the
       control it holds (photolib.sequential.absolute_orientation: what the control
       cannot determine is held at s = 1, no rotation, no shift); ``up`` is
       a model vector on the upper side (the left camera's y axis).  When
       the control as a whole is refused, the largest set of items the
       solution accepts, tried one by one in ``START_PRIORITY`` (photolib.model.kinds).

    Values given by the user are kept.  Raises OrientationError (a
    ValueError) when no pair can be relatively oriented, BundleError when a
    photo or point cannot be reached.
    """
    photo_ids, point_ids, xy, sigmas = bundle.observation_arrays()
    sigma = float(np.median(sigmas)) if len(xy) else None
    coords = {p: {} for p in bundle.photos}
    for k, j, c in zip(photo_ids, point_ids, xy):
        coords[k][j] = c
    interiors = {k: bundle.photos[k]["interior"] for k in bundle.photos}
    report = {"pair": None, "absolute_orientation": None, "resected": [], "intersected": 0}
    left, right, ro = _relative_pair(bundle, coords, pair, sigma)
    report["pair"] = (left, right)
    points = {q: np.asarray(x, float) for q, x in ro.model_points.items()}
    photos = {left: np.asarray(ro.exterior_left, float), right: np.asarray(ro.exterior_right, float)}
    _build_block(bundle, coords, interiors, photos, points, report)
    scale, R, C = _sequential_orientation(bundle, points, photos, up, report)
    points = {q: scale * np.asarray(x, float) @ R.T + C for q, x in points.items()}
    photos = {k: photo_in_object_space(e, scale, R, C) for k, e in photos.items()}
    for k, p in bundle.photos.items():                  # the user's values win
        bundle.photos[k]["exterior"] = np.asarray(photos[k] if p["exterior"] is None else p["exterior"], float)
    known = _full_control_points(bundle)          # a control point on one photo is not intersected: it is known
    for q, p in bundle.points.items():
        value = p["approximate"] if p["approximate"] is not None else points.get(q, known.get(q))
        bundle.points[q]["approximate"] = np.asarray(value, float)
    return report


def photo_in_object_space(exterior, scale, R, C):
    """A model-frame photo (omega, phi, kappa, Xc, Yc, Zc) moved into object space by Eq. (1), X = s R x + C.

    The camera station moves like a point; the photo's rotation (object to
    camera, photo ~ M (X - Xc)) becomes M R^T.  The product is formed as
    matrices and only then read as omega, phi, kappa (photolib.model.rotation),
    so that a photo the block's orientation turns to phi = +-90 degrees
    keeps its attitude (composing the angles gives atan2(0, 0) there).
    """
    exterior = np.asarray(exterior, float)
    attitude = rotation_opk(*exterior[:3]) @ R.T
    return np.array([*opk_from_matrix(attitude), *(scale * R @ exterior[3:] + C)])


def _full_control_points(bundle):
    """{point id: (X, Y, Z)} of the object points whose three coordinates a control_point item gives."""
    return {item.points[0]: np.asarray(item.value, float) for item in bundle.control
            if item.kind == "control_point" and item.points[0] in bundle.points
            and item.value is not None and all(v is not None for v in item.value)}


def _relative_pair(bundle, coords, pair, sigma):
    """(left, right, RelativeOrientation) of ``pair``, or of the first of the five pairs with most common points."""
    pairs = [pair] if pair is not None else sorted(
        ((a, b) for i, a in enumerate(coords) for b in list(coords)[i + 1:]),
        key=lambda ab: -len(coords[ab[0]].keys() & coords[ab[1]].keys()))
    first_error = None
    for left, right in pairs[:5]:
        common = sorted(coords[left].keys() & coords[right].keys(), key=str)
        try:
            ro = relative.relative_orientation({q: coords[left][q] for q in common},
                                                  {q: coords[right][q] for q in common},
                                                  bundle.photos[left]["interior"], bundle.photos[right]["interior"],
                                                  sigma=sigma, pair=(left, right))
            return left, right, ro
        except ValueError as error:
            first_error = first_error or error
    raise first_error or BundleError("initial values: no photo pair to orient relatively")


def _build_block(bundle, coords, interiors, photos, points, report):
    """Resect the further photos and intersect the further points in the model frame (fills photos, points)."""
    _intersect_new(coords, photos, interiors, points, report)
    while len(photos) < len(bundle.photos):
        known = {k: len(coords[k].keys() & points.keys()) for k in bundle.photos if k not in photos}
        k = max(known, key=known.get)
        if known[k] < 4:
            raise BundleError(f"initial values: photo {k!r} sees only {known[k]} points of the oriented ones; "
                              "it cannot be resected")
        ids = [q for q in coords[k] if q in points]
        photos[k] = np.asarray(resection.resection({q: points[q] for q in ids}, {q: coords[k][q] for q in ids},
                                                     interiors[k], photo_id=k), float)
        report["resected"].append(k)
        _intersect_new(coords, photos, interiors, points, report)
    missing = [q for q in bundle.points if q not in points and q not in _full_control_points(bundle)]
    if missing:
        raise BundleError(f"initial values: points {missing[:5]} could not be intersected")


def _sequential_orientation(bundle, model, exteriors, up, report):
    """(s, R, C) of Eq. (1), X = s R x + C, of the block from the control it holds."""
    cameras = {k: np.asarray(e[3:], float) for k, e in exteriors.items()}
    known = set(model) | set(cameras)
    items = []
    for item in bundle.control:
        inside = [p for p in item.points if p in known]
        if len(inside) == len(item.points):
            items.append(item)
        elif KIND_TABLE[item.kind].partial and len(inside) >= KIND_TABLE[item.kind].min_points:
            items.append(replace(item, points=tuple(inside)))
    report["absolute_orientation_items"], report["absolute_orientation_skipped"] = [], []
    oriented = [item for item in items if KIND_TABLE[item.kind].sequential]   # not the simultaneous-only kinds
    parameters, R = _absolute_orientation(model, cameras, oriented, up, report)
    report["absolute_orientation_skipped"] += [f"{item.name}: a {item.kind} is a kind of the simultaneous system "
                                               "only" for item in items if not KIND_TABLE[item.kind].sequential]
    # Eq. (2): the scale from the known distances the model holds, where the orientation did not fix it
    lookup = {**model, **cameras}
    ratios = [item.value / np.linalg.norm(parameters[0] * np.subtract(lookup[item.points[0]], lookup[item.points[1]]))
              for item in items if item.kind == "distance"]
    ratios += _radius_ratios(items, lookup, parameters[0])
    if ratios and abs(np.median(ratios) - 1.0) > 1e-6:
        parameters[0] *= float(np.median(ratios))
        parameters[4:7] *= float(np.median(ratios))
        report["scale_from_distances"] = float(np.median(ratios))
    return float(parameters[0]), R, parameters[4:7]


def _radius_ratios(items, lookup, scale):
    """Eq. (2) with known radii: value / radius fitted to the model points of each valued shape (sphere, circle).

    A radius fixes the scale only (not the attitude nor the position), so
    the sequential orientation skips it; the ratio still brings a model of
    unit base near the true size, which the bundle could not reach from far
    (the sphere conditions, Eq. (50), are far from linear in a large scale
    change).
    """
    out = []
    for item in items:
        if KIND_TABLE[item.kind].shape is None or item.value is None:
            continue
        X = scale * np.array([lookup[p] for p in item.points], dtype=float)
        try:
            r = radius(item.kind, start_values(item.kind, X, item.name))
        except ControlError:
            continue
        if np.isfinite(r) and r > 0:
            out.append(item.value / r)
    return out


def _absolute_orientation(model, cameras, items, up, report):
    """(s, omega, phi, kappa, C) and R of the block from all its control at once, else the largest accepted set."""
    identity = np.array([1.0, 0, 0, 0, 0, 0, 0])
    if not items:
        return identity, np.eye(3)

    class _Model:
        model_points, camera_stations, sigma = model, cameras, None

    def orient(trial_items):
        """(result, None) or (None, why not)."""
        try:
            with np.errstate(all="ignore"):
                result = absolute_orientation(_Model, trial_items, up=np.asarray(up, float),
                                              tolerance=APPROXIMATION_TOLERANCE)
        except ValueError as error:
            return None, str(error)
        why = _unusable(result, PARAMETERS)
        return (None, why) if why else (result, None)

    items = sorted(items, key=lambda i: START_PRIORITY.index(i.kind))
    result, why = orient(items)               # the whole block as one model, all control at once
    used, errors = (items, []) if result is not None else ([], [f"all items together: {why}"])
    pending = list(items) if result is None else []
    while pending:                            # the largest set of items the sequential solution accepts
        refused = {}
        for item in pending:                  # an item refused alone may be accepted once others are in
            trial, why = orient(used + [item])
            if trial is None:
                refused[item.name] = why
                continue
            result, used = trial, used + [item]
        if len(refused) == len(pending):
            errors += [f"{name}: {why}" for name, why in refused.items()]
            break
        pending = [item for item in pending if item.name in refused]
    report["absolute_orientation"] = result
    report["absolute_orientation_items"] = [i.name for i in used]
    report["absolute_orientation_skipped"] = errors
    if result is None:                    # nothing determined: the model as it is (unit base, left photo fixed)
        return identity, np.eye(3)
    return np.array([result.parameters[p] for p in PARAMETERS], dtype=float), result.rotation


def _unusable(result, names):
    """Why an absolute orientation cannot start the bundle (None when it can).

    Every parameter must be determined, conditional on held ones, or held at
    its default (s = 1, no rotation, no shift): a parameter left 'free' (no
    held set fitted) has an arbitrary value, and a scale that is not
    positive and finite would collapse or explode the network.
    """
    free = [p for p in names if result.status.get(p) == "free"]
    if free:
        return f"the orientation leaves {', '.join(free)} undetermined and not held"
    values = np.array([result.parameters[p] for p in names], dtype=float)
    if not np.isfinite(values).all() or not 1e-9 < values[0] < 1e9:
        return f"the orientation is degenerate (s = {values[0]:.3g})"
    return None


def _intersect_new(coords, photos, interiors, points, report):
    """Intersect every point seen on two or more oriented photos that has no value yet."""
    new = sorted({q for k in photos for q in coords[k] if q not in points
                  and sum(q in coords[m] for m in photos) >= 2}, key=str)
    if not new:
        return
    index = {q: n for n, q in enumerate(new)}
    rows = [(k, q) for k in photos for q in coords[k] if q in index]
    keys = list(photos)
    X = intersection.intersect_points(np.array([photos[k] for k in keys]), np.array([interiors[k] for k in keys]),
                                     [keys.index(k) for k, _ in rows], [index[q] for _, q in rows],
                                     np.array([coords[k][q] for k, q in rows]), n_points=len(new),
                                     point_ids=new, on_bad="nan")
    for q, x in zip(new, X):
        if np.isfinite(x).all():
            points[q] = x
            report["intersected"] += 1
