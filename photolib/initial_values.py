"""Initial approximations of a bundle along the paper's path.

Relative orientation of a stereo pair from photo coordinates alone (one
photo held fixed, the base of unit length), the sequential absolute
orientation of that model with the relative control it holds
(photolib.absolute_orientation), then further photos by resection and
points by intersection (photolib.orientation).
"""
import numpy as np

from .bundle_terms import BundleError

__all__ = ["initial_values", "SEQUENTIAL_PRIORITY"]


def initial_values(bundle, pair=None, up=(0.0, 1.0, 0.0)):
    """Approximations along the paper's path; fills the bundle's missing values and returns a report.

    1. relative orientation of a stereo pair from photo coordinates alone
       (photolib.orientation: the left photo held fixed, the base of unit
       length) -- the pair with most common points, or ``pair``;
    2. the sequential absolute orientation of that model with the relative
       control whose points it holds (photolib.absolute_orientation: what the
       control cannot determine is held at s = 1, no rotation, no shift);
       ``up`` is a model vector on the upper side (the left camera's y axis);
    3. further photos by resection, further points by intersection, until
       every photo and point has a value.

    Values given by the user are kept.  Raises OrientationError (a
    ValueError) when no pair can be relatively oriented, BundleError when a
    photo or point cannot be reached.
    """
    from . import orientation
    from .generated.datum import exterior_orientation_similarity
    photo_ids, point_ids, xy, sigmas = bundle.observation_arrays()
    sigma = float(np.median(sigmas)) if len(xy) else None
    coords = {p: {} for p in bundle.photos}
    for k, j, c in zip(photo_ids, point_ids, xy):
        coords[k][j] = c
    pairs = [pair] if pair is not None else sorted(
        ((a, b) for i, a in enumerate(coords) for b in list(coords)[i + 1:]),
        key=lambda ab: -len(coords[ab[0]].keys() & coords[ab[1]].keys()))
    report = {"pair": None, "absolute_orientation": None, "resected": [], "intersected": 0}
    first_error = None
    for left, right in pairs[:5]:
        common = sorted(coords[left].keys() & coords[right].keys(), key=str)
        try:
            ro = orientation.relative_orientation({q: coords[left][q] for q in common},
                                                  {q: coords[right][q] for q in common},
                                                  bundle.photos[left]["interior"], bundle.photos[right]["interior"],
                                                  sigma=sigma, pair=(left, right))
            break
        except ValueError as error:
            first_error = first_error or error
    else:
        raise first_error or BundleError("initial values: no photo pair to orient relatively")
    report["pair"] = (left, right)
    model = dict(ro.model_points)
    exteriors = {left: np.asarray(ro.exterior_left, float), right: np.asarray(ro.exterior_right, float)}
    transform = _sequential_orientation(bundle, model, exteriors, up, report)
    points = {q: transform(np.asarray(x, float)) for q, x in model.items()}
    orientation_7 = report.pop("parameters")
    photos = {k: exterior_orientation_similarity(orientation_7, e, np.zeros(6), np.zeros(3))[0]
              for k, e in exteriors.items()}
    interiors = {k: bundle.photos[k]["interior"] for k in bundle.photos}
    for k, p in bundle.photos.items():                  # the user's values win
        if p["exterior"] is not None:
            photos[k] = p["exterior"]
    for q, p in bundle.points.items():
        if p["approximate"] is not None:
            points[q] = p["approximate"]
    while len(photos) < len(bundle.photos):
        known = {k: len(coords[k].keys() & points.keys()) for k in bundle.photos if k not in photos}
        k = max(known, key=known.get)
        if known[k] < 4:
            raise BundleError(f"initial values: photo {k!r} sees only {known[k]} points of the oriented ones; "
                              "it cannot be resected")
        ids = [q for q in coords[k] if q in points]
        photos[k] = np.asarray(orientation.resection({q: points[q] for q in ids}, {q: coords[k][q] for q in ids},
                                                     interiors[k], photo_id=k), float)
        report["resected"].append(k)
        _intersect_new(orientation, coords, photos, interiors, points, report)
    _intersect_new(orientation, coords, photos, interiors, points, report)
    missing = [q for q in bundle.points if q not in points]
    if missing:
        raise BundleError(f"initial values: points {missing[:5]} could not be intersected")
    for k in bundle.photos:
        bundle.photos[k]["exterior"] = np.asarray(photos[k], float)
    for q in bundle.points:
        bundle.points[q]["approximate"] = np.asarray(points[q], float)
    return report


def _sequential_orientation(bundle, model, exteriors, up, report):
    """X = s R x + C of the relative model from the control it holds (photolib.absolute_orientation)."""
    from .control import MIN_POINTS
    cameras = {k: np.asarray(e[3:], float) for k, e in exteriors.items()}
    known = set(model) | set(cameras)
    items = []
    for item in bundle.control:
        inside = [p for p in item.points if p in known]
        if len(inside) == len(item.points):
            items.append(item)
        elif len(inside) >= MIN_POINTS[item.kind] and item.kind not in ("distance", "angle", "horizontal_angle",
                                                                        "vertical_angle", "control_point"):
            from dataclasses import replace
            items.append(replace(item, points=tuple(inside)))
    report["parameters"] = np.array([1.0, 0, 0, 0, 0, 0, 0])
    report["absolute_orientation_items"], report["absolute_orientation_skipped"] = [], []
    parameters, R = _absolute_orientation(model, cameras, items, up, report)
    # Eq. (2): the scale from the known distances the model holds, where the orientation did not fix it
    lookup = {**model, **cameras}
    ratios = [item.value / np.linalg.norm(parameters[0] * np.subtract(lookup[item.points[0]], lookup[item.points[1]]))
              for item in items if item.kind == "distance"]
    ratios += _radius_ratios(items, lookup, parameters[0])
    if ratios and abs(np.median(ratios) - 1.0) > 1e-6:
        parameters[0] *= float(np.median(ratios))
        parameters[4:7] *= float(np.median(ratios))
        report["scale_from_distances"] = float(np.median(ratios))
    report["parameters"] = parameters
    return lambda x: parameters[0] * np.asarray(x, float) @ R.T + parameters[4:7]


def _radius_ratios(items, lookup, scale):
    """Eq. (2) with known radii: value / radius fitted to the model points of each valued sphere or circle.

    A radius fixes the scale only (not the attitude nor the position), so
    the sequential orientation skips it; the ratio still brings a model of
    unit base near the true size, which the bundle could not reach from far
    (the sphere conditions, Eq. (50), are far from linear in a large scale
    change).
    """
    from .bundle_terms import fit_circle, fit_sphere
    from .control import ControlError
    out = []
    for item in items:
        if item.kind not in ("sphere", "circle") or item.value is None:
            continue
        X = scale * np.array([lookup[p] for p in item.points], dtype=float)
        try:
            shape = fit_sphere(X, item.name) if item.kind == "sphere" else fit_circle(X, item.name)
        except ControlError:
            continue
        radius = np.sqrt(shape[:3] @ shape[:3] + shape[3]) if item.kind == "sphere" else shape[3]
        if np.isfinite(radius) and radius > 0:
            out.append(item.value / radius)
    return out


def _absolute_orientation(model, cameras, items, up, report):
    """(s, omega, phi, kappa, C) and R of the largest item set photolib.absolute_orientation accepts."""
    identity = np.array([1.0, 0, 0, 0, 0, 0, 0])
    if not items:
        return identity, np.eye(3)
    try:
        from .absolute_orientation import PARAMETERS, absolute_orientation
    except ImportError:                                   # the sequential system is not there
        return identity, np.eye(3)

    class _Model:
        model_points, camera_stations, sigma = model, cameras, None
    items = sorted(items, key=lambda i: SEQUENTIAL_PRIORITY.index(i.kind))
    result, used, errors = None, [], []
    for item in items:                    # the largest set of items the sequential solution accepts
        try:
            with np.errstate(all="ignore"):
                trial = absolute_orientation(_Model, used + [item], up=np.asarray(up, float))
        except ValueError as error:
            errors.append(f"{item.name}: {error}")
            continue
        unusable = _unusable(trial, PARAMETERS)
        if unusable:
            errors.append(f"{item.name}: {unusable}")
            continue
        result, used = trial, used + [item]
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


SEQUENTIAL_PRIORITY = ("control_point", "vertical_line", "horizontal_plane", "horizontal_angle", "distance",
                       "sphere", "horizontal_line", "vertical_plane", "vertical_angle", "angle", "circle",
                       "plane", "line")


def _intersect_new(orientation, coords, photos, interiors, points, report):
    """Intersect every point seen on two or more oriented photos that has no value yet."""
    new = sorted({q for k in photos for q in coords[k] if q not in points
                  and sum(q in coords[m] for m in photos) >= 2}, key=str)
    if not new:
        return
    index = {q: n for n, q in enumerate(new)}
    rows = [(k, q) for k in photos for q in coords[k] if q in index]
    keys = list(photos)
    X = orientation.intersect_points(np.array([photos[k] for k in keys]), np.array([interiors[k] for k in keys]),
                                     [keys.index(k) for k, _ in rows], [index[q] for _, q in rows],
                                     np.array([coords[k][q] for k, q in rows]), n_points=len(new),
                                     point_ids=new, on_bad="nan")
    for q, x in zip(new, X):
        if np.isfinite(x).all():
            points[q] = x
            report["intersected"] += 1
