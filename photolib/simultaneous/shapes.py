"""Shape parameters in the simultaneous system: start values, points moved onto a shape, its radius.

A kind with shape parameters (sphere, circle, ...) has a
:class:`photolib.model.kinds.Shape` in the table of kinds, and everything
here reads it, so that a new shape is one row of that table and its
conditions in the catalogue:

- :func:`start_values`: the fit the row names (photolib.simultaneous.bundle_terms:
  ``fit_sphere``, Eq. (50); ``fit_circle``, Eq. (53)) or the generic rule :func:`fit_conditions`:
  least squares of the shape's own point conditions over its parameters,
  the points held and its internal conditions exact;
- :func:`onto_shape`: the points of a shape moved onto it (the approach,
  photolib.simultaneous.approach), radially for spheres and circles, to the
  nearest point of its conditions otherwise;
- :func:`radius`, :func:`radius_gradient`: the radius and its gradient from
  the known-radius condition, dr = -dF/dp / (dF/dr).

Imports photolib.model and photolib.leastsquares only.
"""
import numpy as np

from .. import conditions
from ..leastsquares.iterate import shape_scales
from ..model import geometry
from ..model.control import ControlError
from ..model.kinds import KIND_TABLE
from .bundle_terms import FLAT, fit_circle, fit_sphere

__all__ = ["shape_of", "FITS", "fit_conditions", "start_values", "onto_shape",
           "radius", "radius_gradient"]

MAX_ITERATIONS = 60


def shape_of(kind):
    """The :class:`photolib.model.kinds.Shape` of ``kind``; ControlError for a kind without shape parameters."""
    row = KIND_TABLE[kind].shape
    if row is None:
        raise ControlError(f"kind {kind!r} has no shape parameters")
    return row


def _block(name, role):
    return next(b for b, r, _ in conditions.spec(name)["blocks"] if r == role)


# ----------------------------------------------------------------------------
# start values


FITS = {"fit_sphere": fit_sphere, "fit_circle": fit_circle, "conditions": None}


def start_values(kind, points, label):
    """The start values of the shape parameters of item ``label`` from approximate points (n, 3)."""
    rule = shape_of(kind).fit
    if rule == "conditions":
        return fit_conditions(kind, points, label)
    return FITS[rule](points, label)


def _check_points(kind, shape, P, label):
    need = KIND_TABLE[kind].min_points
    if P.ndim != 2 or P.shape[1] != 3 or not np.isfinite(P).all():
        raise ControlError(f"{label}: the points of a {kind} need finite (X, Y, Z)")
    if len(P) < need:
        raise ControlError(f"{label}: a {kind} needs at least {need} points, got {len(P)}")
    s = geometry.principal_axes(P).singular_values
    words = {0: "coincide", 1: "lie on a line", 2: "lie on a plane"}
    for dimension in range(shape.spans):
        if s[dimension] <= FLAT * s[0] or s[0] == 0:
            raise ControlError(f"{label}: the points {words[dimension]}: they determine no {kind}")


def _starts(shape, P):
    """Start vectors of the generic fit from the principal axes of the points, one per principal axis
    when the shape has a direction: the position at the centroid, a direction along the axis, a length
    (radius) the RMS distance of the points from the position (or from the line along the direction),
    squared lengths and other numbers 0."""
    centroid, _, axes = geometry.principal_axes(P)
    units = shape.units
    has_direction = any(units[i:i + 3] == ("1", "1", "1") for i in range(len(units)))
    out = []
    for axis in (axes if has_direction else axes[:1]):
        x, i, direction = np.zeros(len(units)), 0, None
        while i < len(units):
            if units[i:i + 3] == ("length",) * 3 and i == 0:
                x[:3], i = centroid, 3
            elif units[i:i + 3] == ("1",) * 3:
                x[i:i + 3], direction, i = axis, axis, i + 3
            else:
                if units[i] == "length":
                    offset = P - centroid
                    if direction is not None:
                        offset = offset - np.outer(offset @ direction, direction)
                    x[i] = np.sqrt(np.mean(np.sum(offset ** 2, axis=1)))
                i += 1
        out.append(x)
    return out


def _point_rows(shape, P, x):
    """(F (m,), J (m, k)) of the shape's point conditions over all its points at parameters x."""
    F, J = [], []
    for name in shape.conditions:
        rows = conditions.instances(name, len(P))
        args, column = [], 0
        for block, role, _ in conditions.spec(name)["blocks"]:
            if role == "shape":
                args.append(np.broadcast_to(x, (len(rows), len(x))))
            else:
                args.append(P[rows[:, column]])
                column += 1
        f, j = conditions.evaluate(name, *args)
        F.append(f.reshape(-1))
        J.append(j[_block(name, "shape")].reshape(-1, len(x)))
    return np.concatenate(F), np.concatenate(J)


def _internal_rows(shape, x):
    """(C (c,), J (c, k)) of the shape's internal conditions at x."""
    if not shape.internal:
        return np.zeros(0), np.zeros((0, len(x)))
    C, J = [], []
    for name in shape.internal:
        f, j = conditions.evaluate(name, x[None, :])
        C.append(f.reshape(-1))
        J.append(j[_block(name, "shape")].reshape(-1, len(x)))
    return np.concatenate(C), np.concatenate(J)


def _unit_rows(J):
    norm = np.linalg.norm(J, axis=1)
    return J / np.where(norm > 0, norm, 1.0)[:, None]


def _least_squares(shape, P, x, size):
    """(x, sum F^2) of the shape's point conditions, internal conditions exact; None when singular.

    Gauss-Newton on the bordered normal equations in unit-free parameters
    (photolib.leastsquares.iterate.shape_scales), the step halved while the sum
    of squares grows.
    """
    x = x.copy()
    for _ in range(MAX_ITERATIONS):
        scales = shape_scales(shape.units, x, size)
        F, J = _point_rows(shape, P, x)
        C, Jc = _internal_rows(shape, x)
        Js, Jcs = J * scales, Jc * scales
        if not (np.isfinite(F).all() and np.isfinite(Js).all() and np.isfinite(Jcs).all()):
            return None
        s = np.linalg.svd(np.vstack([_unit_rows(Js), _unit_rows(Jcs)]), compute_uv=False)
        if s[-1] <= FLAT * s[0]:
            return None
        k, c = len(x), len(C)
        N = np.block([[Js.T @ Js, Jcs.T], [Jcs, np.zeros((c, c))]])
        step = scales * np.linalg.lstsq(N, np.r_[-Js.T @ F, -C], rcond=None)[0][:k]
        cost, t = F @ F, 1.0
        while t > 1e-4 and _cost(shape, P, x + t * step) > cost + C @ C:
            t /= 2
        x = x + t * step
        if np.max(np.abs(t * step / scales)) < 1e-13:
            F, _ = _point_rows(shape, P, x)
            return x, float(F @ F)
    return None


def _cost(shape, P, x):
    F, _ = _point_rows(shape, P, x)
    C, _ = _internal_rows(shape, x)
    value = F @ F + C @ C
    return value if np.isfinite(value) else np.inf


def fit_conditions(kind, points, label):
    """The generic start values of a shape: least squares of its point conditions, the points (n, 3) held.

    From every start of :func:`_starts` the best regular solution; ControlError
    naming the item when the points are too few, span too few dimensions
    (the row's ``spans``) or determine no shape.
    """
    shape = shape_of(kind)
    P = np.asarray(points, dtype=float)
    _check_points(kind, shape, P, label)
    size = float(np.abs(P - P.mean(axis=0)).max())
    fits = [fit for fit in (_least_squares(shape, P, x0, size) for x0 in _starts(shape, P)) if fit is not None]
    if not fits:
        raise ControlError(f"{label}: the points determine no {kind} (its conditions have no regular "
                           "least-squares solution through them)")
    x, cost = min(fits, key=lambda fit: fit[1])
    for i in range(3, shape.size):              # a length the conditions hold for either sign (a radius): > 0
        flipped = x.copy()
        flipped[i] = -flipped[i]
        if shape.units[i] == "length" and x[i] < 0 and _cost(shape, P, flipped) <= cost * (1 + 1e-9) + 1e-300:
            x = flipped
    return x


# ----------------------------------------------------------------------------
# points onto the shape; the radius


def _onto_conditions(shape, X, values):
    """The points (n, 3) moved to the nearest point of the shape's one-point conditions (Newton steps of
    minimum norm, F + J dX = 0); conditions over several points leave them as they are."""
    X = np.array(X, dtype=float)
    names = [n for n in shape.conditions if len(conditions.point_blocks(n)) == 1]
    for _ in range(20 if names else 0):
        for name in names:
            point = conditions.point_blocks(name)[0]
            F, J = conditions.evaluate(name, X, np.broadcast_to(values, (len(X), len(values))))
            X = X - (np.linalg.pinv(J[point]) @ F[:, :, None])[:, :, 0]
    return X


def onto_shape(params, s, shape_refs):
    """Move the points of shape s that are on no other shape onto it (in place).

    ``shape_refs``: the (kind, index) members of every shape ("station" or "point").
    Used by the approach (photolib.simultaneous.approach.approach_start) so that the start satisfies the shape.

    An exact shape condition that is not satisfied feels the scale in proportion to its misclosure
    (photolib.simultaneous.datum.analyse); the first solve then absorbs the misclosure by the cheapest motion --
    with photo coordinates far stiffer than the observed distances, a change of scale many times the
    network -- and the adjustment creeps back at a rate of about 0.65 per iteration.  On the shape,
    the condition is invariant to the similarity and the scale is left to the distances.
    """
    shared = np.zeros(len(params.points), dtype=int)          # the number of shapes each point is on
    for refs in shape_refs:
        for kind, n in refs:
            shared[n] += kind == "point"
    refs = shape_refs[s]
    X = np.array([params.photos[n, 3:] if kind == "station" else params.points[n] for kind, n in refs])
    kind = params.shape_kinds[s]
    shape = shape_of(kind)
    values = params.shapes[s, :shape.size]
    if shape.onto == "sphere":
        moved = geometry.onto_sphere(X, values[:3], radius(kind, values))
    elif shape.onto == "circle":
        moved = geometry.onto_circle(X, values[:3], radius(kind, values), geometry.fit_circle(X).normal)
    else:
        moved = _onto_conditions(shape, X, values)
    for (kind, n), x in zip(refs, moved):
        if kind == "point" and shared[n] == 1:
            params.points[n] = x


def radius(kind, values):
    """The radius of shape parameters ``values`` of ``kind``: the parameter the row names, or its function
    of photolib.model.geometry (the sphere's sqrt(a^2 + b^2 + c^2 + d))."""
    shape = shape_of(kind)
    if shape.radius_of in shape.names:
        return float(values[shape.names.index(shape.radius_of)])
    return float(getattr(geometry, shape.radius_of)(values[:shape.size]))


def radius_gradient(kind, values, r):
    """dr/dp (k,) of the radius r at shape parameters p: -dF/dp / (dF/dr) of the known-radius condition."""
    shape = shape_of(kind)
    _, J = conditions.evaluate(shape.radius, np.asarray(values[:shape.size], dtype=float), r)
    return -J[_block(shape.radius, "shape")].reshape(shape.size) / J[_block(shape.radius, "observation")].reshape(1)
