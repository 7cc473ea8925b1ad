"""From control items to the terms of the simultaneous system: records, batches, shape fits.

Each control item of a :class:`photolib.simultaneous.bundle.Bundle` becomes condition
instances (:class:`Record`: the generated function, the unknowns it
touches, its observed value and sigma or none for a constraint); records
of the same condition and kind are batched into one
:class:`photolib.leastsquares.terms.Term`.  The shapes' extra parameters start from
the fit their kind names (photolib.simultaneous.shapes): the algebraic fits
:func:`fit_sphere` (Eq. (50)) and :func:`fit_circle` (Eq. (53)) here.
"""
from dataclasses import dataclass

import numpy as np

from .. import conditions
from ..leastsquares import errors, terms as adj
from ..sequential.closed_forms import circle_fit, sphere_fit

__all__ = ["BundleError", "PHOTO_COORDINATES", "fit_sphere", "fit_circle"]

PHOTO_COORDINATES = "photo coordinates"
FLAT = 1e-9                     # singular values below FLAT x the largest: the points span fewer dimensions


class BundleError(errors.InputError):
    """Bad bundle input; the message names the photo, point or item."""


# ----------------------------------------------------------------------------
# algebraic fits for the start values of the sphere and the circle (photolib.simultaneous.shapes)


def fit_sphere(points, label="sphere"):
    """(a, b, c, d) of Eq. (50), X^2+Y^2+Z^2 = 2aX + 2bY + 2cZ + d: the sphere fit of both systems
    (:func:`photolib.sequential.closed_forms.sphere_fit`, naming ``label``), as the shape parameters."""
    centre, radius = sphere_fit(points, label)
    return np.r_[centre, radius ** 2 - centre @ centre]


def fit_circle(points, label="circle"):
    """(X0, Y0, Z0, R) of Eq. (53): the circle fit of both systems (the plane, then the algebraic circle in
    it: :func:`photolib.sequential.closed_forms.circle_fit`, naming ``label``), as the shape parameters."""
    centre, radius, _ = circle_fit(np.asarray(points, dtype=float), label)
    return np.r_[centre, radius]



@dataclass
class Record:
    """One condition instance before batching: generated function, unknown refs, observation."""
    name: str
    refs: tuple                   # ("photo"|"station"|"point"|"shape", index) per unknown block
    value: object = None          # observed value(s) or None
    sigma: object = None          # None: exact (a constraint)
    rows: tuple = None            # the rows of F kept (partial control points), None: all
    label: str = ""
    kind: str = ""
    components: tuple = None      # the observed components of the value (partial control points), None: all


class Label:
    def __init__(self, label):
        self.label = label


def _n_observed(term):
    return term.observed_size


def vector(value, size, label):
    if value is None:
        return None
    v = np.asarray(value, dtype=float).reshape(-1)
    if v.shape != (size,) or not np.isfinite(v).all():
        raise BundleError(f"{label}: needs {size} finite numbers, got {value}")
    return v


def _sigma(value, size, label):
    if value is None:
        return None
    s = np.broadcast_to(np.asarray(value, dtype=float), (size,)).copy()
    if not (np.isfinite(s) & (s > 0)).all():
        raise BundleError(f"{label}: standard deviations {value} must be positive and finite")
    return s


def control_point_records(item, ref):
    value = [np.nan if v is None else float(v) for v in item.value]
    sigmas = item.sigma if isinstance(item.sigma, (tuple, list)) else (item.sigma,) * 3
    observed = tuple(c for c in range(3) if item.value[c] is not None and sigmas[c] is not None)
    exact = tuple(c for c in range(3) if item.value[c] is not None and sigmas[c] is None)
    value = np.nan_to_num(np.array(value))
    ref = ("photo", ref[1]) if ref[0] == "station" else ref
    name = "observed_exterior" if ref[0] == "photo" else "point_coordinates"
    shift = 3 if ref[0] == "photo" else 0
    full = np.r_[np.zeros(3), value] if shift else value
    out = []
    if observed:
        sig = np.array([s if s is not None else 1.0 for s in sigmas], dtype=float)
        full_sigma = np.r_[np.ones(3), sig] if shift else sig
        known = tuple(shift + c for c in observed)          # F = X - l: row c is observation c
        out.append(Record(name, (ref,), full, full_sigma, known, item.name, item.kind, components=known))
    if exact:
        out.append(Record(name, (ref,), full, None, tuple(shift + c for c in exact), item.name, item.kind))
    return out


def batch(records):
    """Terms from records: one per (condition, kinds of unknowns, exact or observed, rows, components, kind).

    The control kind is part of the key: an angle of a horizontal_angle item
    and a general angle are the same condition, Eq. (47), but the term's
    ``kind`` names them in the statistics.
    """
    buckets = {}
    for rec in records:
        key = (rec.name, tuple(r[0] for r in rec.refs), rec.sigma is None, rec.rows, rec.components, rec.kind)
        buckets.setdefault(key, []).append(rec)
    terms = []
    for (name, kinds, exact, rows, components, _), recs in buckets.items():
        spec = conditions.spec(name)
        args, u = [], 0
        for block, role, size in spec["blocks"]:
            if role == "observation":
                values = np.array([np.asarray(r.value, dtype=float) for r in recs]).reshape(len(recs), -1)
                values = values[:, 0] if size == 1 else values
                sigma = None if exact else np.array([np.broadcast_to(np.asarray(r.sigma, dtype=float), (size,))
                                                     for r in recs]).reshape(values.shape)
                args.append(adj.Observed(values, sigma, None if exact else components))
            elif role == "constant":
                raise ValueError(f"{name}: constant blocks are not used by control conditions")
            else:
                kind = kinds[u]
                index = np.array([r.refs[u][1] for r in recs], dtype=int)
                if kind == "station":
                    args.append(adj.Unknown("photo", index, (3, 6)))
                else:                                   # a shape: its parameters, the size of the block
                    args.append(adj.Unknown(kind, index, (0, size) if kind == "shape" else None))
                u += 1
        terms.append(adj.Term(name, args, [r.label for r in recs], recs[0].kind, rows))
    return terms
