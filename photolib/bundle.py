"""The simultaneous system: a bundle of photos with relative control.

A :class:`Bundle` holds photos with known interior orientation (focal
length, principal point) and unknown exterior orientation (omega, phi,
kappa, Xc, Yc, Zc; R = R_kappa R_phi R_omega), object points, photo
coordinates, and any number of control items (photolib.control), each
turned into the paper's conditions:

================  ===========================================================
kind              conditions in the simultaneous system
================  ===========================================================
distance          Eq. (27) cameras, (30) points, (32) camera-point; observed
                  with its sigma, exact without
angle             Eq. (47)-(49), observed (exact without sigma)
horizontal_angle  Eq. (47) if valued, and Eq. (35) on its three points
vertical_angle    Eq. (47) if valued, and Eq. (33) on its three points
vertical_plane    Eq. (33), n - 2 constraints
horizontal_plane  Eq. (35), n - 1 constraints
plane             Eq. (37) (corrected), n - 3 constraints
vertical_line     Eq. (39), 2 (n - 1) constraints
horizontal_line   Eq. (41) and (42), 2n - 3 constraints
line              Eq. (44)-(46) corrected: 2 (n - 2) constraints
sphere            Eq. (50) for every point with shape parameters (a, b, c, d);
                  the radius, if valued, by ``sphere_radius``
circle            Eq. (53) for every point and Eq. (54) for every point i >= 3,
                  shape parameters (X0, Y0, Z0, R); the radius if valued
control_point     observed coordinates (full or partial) with sigmas, or exact
================  ===========================================================

Ids in a control item may name object points or photos (a photo id stands
for its camera station).  Where a condition has reference points (points 1,
2 of Eq. (33), (42), (44); 1, 2, 3 of Eq. (37); 1, 2 of Eq. (54)) the bundle
puts the best-conditioned ones first: the same condition set, without the
degeneracy of nearly collinear reference points.

:meth:`Bundle.adjust` fills missing approximations along the paper's path
(:func:`initial_values`), runs the engine (photolib.adjustment) with the
datum fixed by inner constraints (default) or by minimal constraints
(photolib.datum), and returns a :class:`BundleResult`: estimates by id,
covariances (:meth:`BundleResult.covariance`, ``joint_covariance``,
``distance``, ``shape_radius``), statistics (photolib.statistics), the
datum analysis, the iteration history and a readable ``summary()``.
"""
from dataclasses import dataclass, field
import math

import numpy as np

from . import adjustment as adj
from . import conditions
from . import datum as datum_module
from . import statistics as stats_module
from .control import ControlError, ControlItem

__all__ = ["BundleError", "Bundle", "BundleResult", "fit_sphere", "fit_circle"]

CONSTRAINT_KINDS = ("vertical_plane", "horizontal_plane", "plane", "vertical_line", "horizontal_line", "line")
PHOTO_COORDINATES = "photo coordinates"


class BundleError(adj.InputError):
    """Bad bundle input; the message names the photo, point or item."""


# ----------------------------------------------------------------------------
# algebraic fits for the initial values of shape parameters


def fit_sphere(points, label="sphere"):
    """(a, b, c, d) of Eq. (50) by linear least squares: X^2+Y^2+Z^2 = 2aX + 2bY + 2cZ + d."""
    P = np.asarray(points, dtype=float)
    A = np.column_stack([2 * P, np.ones(len(P))])
    s = np.linalg.svd(P - P.mean(axis=0), compute_uv=False) if len(P) >= 3 else np.zeros(3)
    if len(P) < 4 or s[2] < 1e-9 * s[0]:
        raise ControlError(f"{label}: the points lie on a plane (or are too few): they define no sphere")
    x, *_ = np.linalg.lstsq(A, np.sum(P ** 2, axis=1), rcond=None)
    return x


def fit_circle(points, label="circle"):
    """(X0, Y0, Z0, R) of Eq. (53): plane by SVD, then the algebraic circle fit in that plane."""
    P = np.asarray(points, dtype=float)
    centre = P.mean(axis=0)
    _, s, vt = np.linalg.svd(P - centre)
    if len(P) < 3 or s[1] < 1e-9 * s[0]:
        raise ControlError(f"{label}: the points lie on a line (or are too few): they define no circle")
    uv = (P - centre) @ vt[:2].T
    A = np.column_stack([2 * uv, np.ones(len(P))])
    (u0, v0, e), *_ = np.linalg.lstsq(A, np.sum(uv ** 2, axis=1), rcond=None)
    return np.r_[centre + u0 * vt[0] + v0 * vt[1], math.sqrt(max(e + u0 ** 2 + v0 ** 2, 0.0))]


# ----------------------------------------------------------------------------
# the bundle


@dataclass
class _Record:
    """One condition instance before batching: generated function, unknown refs, observation."""
    name: str
    refs: tuple                   # ("photo"|"station"|"point"|"shape", index) per unknown block
    value: object = None          # observed value(s) or None
    sigma: object = None          # None: exact (a constraint)
    rows: tuple = None
    label: str = ""
    kind: str = ""


class Bundle:
    """A bundle of photos, object points, photo coordinates and control (see the module docstring).

    Example::

        b = Bundle()
        b.add_photo("P1", focal_length=0.035, principal_point=(0, 0))   # exterior: optional
        ...
        b.add_photo_coordinates("P1", "p7", (0.001, -0.002), sigma=5e-6)
        b.add_control(ControlItem("distance", ("p7", "p8"), value=1.2, sigma=0.001))
        b.add_control(ControlItem("horizontal_plane", ("p1", "p2", "p3", "p4")))
        result = b.adjust()                       # initial values if missing; inner constraints
        print(result.summary())
        result.points["p7"], result.covariance("p7"), result.statistics.flagged()
    """

    def __init__(self):
        self.photos = {}                # id -> {"interior": (3,), "exterior": (6,) or None, "sigma": ...}
        self.points = {}                # id -> {"approximate": (3,) or None, "sigma": ...}
        self._obs = []                  # chunks (photo ids, point ids, xy (n, 2), sigma (n, 2))
        self.control = []

    # -- input ----------------------------------------------------------------

    def add_photo(self, photo_id, focal_length, principal_point=(0.0, 0.0), exterior=None, exterior_sigma=None):
        """A photo with known interior orientation; ``exterior`` an approximation (weighted if a sigma is given)."""
        if photo_id in self.photos:
            raise BundleError(f"photo {photo_id!r} added twice")
        interior = np.array([focal_length, *principal_point], dtype=float)
        if interior.shape != (3,) or not np.isfinite(interior).all() or interior[0] <= 0:
            raise BundleError(f"photo {photo_id!r}: focal length must be positive and the principal point "
                              f"two finite numbers, got {focal_length}, {principal_point}")
        self.photos[photo_id] = {"interior": interior, "exterior": _vector(exterior, 6, f"photo {photo_id!r}"),
                                 "sigma": _sigma(exterior_sigma, 6, f"photo {photo_id!r}")}

    def add_point(self, point_id, approximate=None, sigma=None):
        """An object point; ``approximate`` coordinates (weighted approximate values if ``sigma``)."""
        if point_id in self.points and self.points[point_id]["approximate"] is not None:
            raise BundleError(f"point {point_id!r} added twice")
        if sigma is not None and approximate is None:
            raise BundleError(f"point {point_id!r}: a standard deviation needs approximate coordinates")
        self.points[point_id] = {"approximate": _vector(approximate, 3, f"point {point_id!r}"),
                                 "sigma": _sigma(sigma, 3, f"point {point_id!r}")}

    def set_exterior(self, photo_id, exterior, sigma=None):
        """Give (or replace) a photo's approximate exterior orientation, weighted if ``sigma``."""
        if photo_id not in self.photos:
            raise BundleError(f"unknown photo {photo_id!r}: add_photo first")
        self.photos[photo_id]["exterior"] = _vector(exterior, 6, f"photo {photo_id!r}")
        self.photos[photo_id]["sigma"] = _sigma(sigma, 6, f"photo {photo_id!r}")

    def set_point(self, point_id, approximate, sigma=None):
        """Give (or replace) a point's approximate coordinates, weighted if ``sigma``."""
        if point_id not in self.points:
            raise BundleError(f"unknown point {point_id!r}")
        self.points[point_id] = {"approximate": _vector(approximate, 3, f"point {point_id!r}"),
                                 "sigma": _sigma(sigma, 3, f"point {point_id!r}")}

    def add_photo_coordinates(self, photo_id, point_id, xy, sigma):
        """One observed image point (x, y) with its standard deviation (scalar or (sx, sy))."""
        self.add_observations([photo_id], [point_id], np.reshape(xy, (1, 2)), sigma)

    def add_observations(self, photo_ids, point_ids, xy, sigma):
        """Many observed image points at once: ids (N,), xy (N, 2), sigma scalar, (2,) or (N, 2)."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        photo_ids, point_ids = list(photo_ids), list(point_ids)
        if not len(photo_ids) == len(point_ids) == len(xy):
            raise BundleError(f"photo coordinates: {len(photo_ids)} photo ids, {len(point_ids)} point ids, "
                              f"{len(xy)} coordinate pairs")
        sig = np.broadcast_to(np.asarray(sigma, dtype=float), xy.shape).copy()
        unknown = set(photo_ids) - set(self.photos)
        if unknown:
            raise BundleError(f"photo coordinates on unknown photo(s) {sorted(map(str, unknown))[:5]}: add_photo first")
        for n in np.flatnonzero(~np.isfinite(xy).all(axis=1))[:1]:
            raise BundleError(f"photo coordinates of point {point_ids[n]!r} on photo {photo_ids[n]!r} are not finite")
        for n in np.flatnonzero(~(np.isfinite(sig) & (sig > 0)).all(axis=1))[:1]:
            raise BundleError(f"photo coordinates of point {point_ids[n]!r} on photo {photo_ids[n]!r}: standard "
                              f"deviation {sig[n]} must be positive and finite")
        for p in dict.fromkeys(point_ids):
            if p not in self.points:
                self.points[p] = {"approximate": None, "sigma": None}
        self._obs.append((photo_ids, point_ids, xy, sig))

    def add_control(self, item):
        """A ControlItem (photolib.control): relative control, or a control point."""
        if not isinstance(item, ControlItem):
            raise BundleError(f"add_control needs a ControlItem, got {type(item).__name__}")
        if item.kind in CONSTRAINT_KINDS and item.sigma is not None:
            raise ControlError(f"{item.label}: a {item.kind.replace('_', ' ')} is a constraint without "
                               "observational error in the simultaneous system; give no sigma")
        if any(c.name == item.name for c in self.control):
            raise ControlError(f"{item.label}: a control item of this name was already added")
        self.control.append(item)

    # -- the observations as arrays ---------------------------------------------

    def observation_arrays(self):
        """(photo_ids (N,), point_ids (N,), xy (N, 2), sigma (N, 2)) of all photo coordinates."""
        if not self._obs:
            return [], [], np.zeros((0, 2)), np.zeros((0, 2))
        photo_ids = [p for chunk in self._obs for p in chunk[0]]
        point_ids = [p for chunk in self._obs for p in chunk[1]]
        return (photo_ids, point_ids, np.vstack([c[2] for c in self._obs]), np.vstack([c[3] for c in self._obs]))

    # -- initial values -------------------------------------------------------

    def initial_values(self, pair=None):
        """Approximations along the paper's path (see :func:`initial_values`)."""
        return initial_values(self, pair=pair)

    def _needs_initial_values(self):
        return (any(p["exterior"] is None for p in self.photos.values())
                or any(p["approximate"] is None for p in self.points.values()))

    # -- the model --------------------------------------------------------------

    def _resolver(self):
        photo_index = {p: k for k, p in enumerate(self.photos)}
        point_index = {p: j for j, p in enumerate(self.points)}
        both = set(photo_index) & set(point_index)
        if both:
            raise BundleError(f"id(s) {sorted(map(str, both))[:5]} name both a photo and an object point")

        def resolve(item, pid):
            if pid in photo_index:
                return ("station", photo_index[pid])
            if pid in point_index:
                return ("point", point_index[pid])
            raise ControlError(f"{item.label}: id {pid!r} is neither a photo nor an observed object point")
        return photo_index, point_index, resolve

    def build(self, holds=()):
        """(Parameters, terms, info) of the adjustment; validates the input."""
        if self._needs_initial_values():
            missing = [p for p, v in self.photos.items() if v["exterior"] is None] + \
                      [p for p, v in self.points.items() if v["approximate"] is None]
            raise BundleError(f"no approximations for {missing[:5]}{' ...' if len(missing) > 5 else ''}: "
                              "call initial_values() or give them")
        photo_index, point_index, resolve = self._resolver()
        obs_photo, obs_point, xy, sig = self.observation_arrays()
        if not len(xy):
            raise BundleError("the bundle has no photo coordinates")
        k = np.array([photo_index[p] for p in obs_photo], dtype=int)
        j = np.array([point_index[p] for p in obs_point], dtype=int)
        self._check_coverage(k, j, photo_index, point_index)
        shape_ids, shape_kinds, shapes = [], [], []
        records = []
        for item in self.control:
            records += self._control_records(item, resolve, shape_ids, shape_kinds, shapes)
        for pid, p in self.points.items():
            if p["sigma"] is not None:
                records.append(_Record("point_coordinates", (("point", point_index[pid]),), p["approximate"],
                                       p["sigma"], None, f"approximate {pid}", "approximate point"))
        for pid, p in self.photos.items():
            if p["sigma"] is not None:
                records.append(_Record("observed_exterior", (("photo", photo_index[pid]),), p["exterior"],
                                       p["sigma"], None, f"approximate {pid}", "approximate photo"))
        records += self._hold_records(holds, resolve, photo_index)
        self._check_constrained_points(records, j)
        params = adj.Parameters(
            np.array([p["exterior"] for p in self.photos.values()]),
            np.array([p["approximate"] for p in self.points.values()]),
            np.array(shapes).reshape(-1, 4), list(self.photos), list(self.points), shape_ids, shape_kinds)
        interiors = np.array([p["interior"] for p in self.photos.values()])
        labels = [f"{a} on {b}" for a, b in zip(obs_point, obs_photo)]
        collinearity = adj.Term("collinearity", [adj.Unknown("photo", k), adj.Unknown("point", j),
                                                 adj.Observed(xy, sig), adj.Fixed(interiors[k])],
                                labels, PHOTO_COORDINATES)
        terms = [collinearity] + _batch(records)
        return params, terms, {"photo_index": k, "point_index": j}

    def _check_coverage(self, k, j, photo_index, point_index):
        pairs = np.unique(np.column_stack([j, k]), axis=0)
        rays = np.bincount(pairs[:, 0], minlength=len(point_index))
        held = {c.points[0] for c in self.control if c.kind == "control_point"
                and all(v is not None for v in c.value)}
        names = list(point_index)
        for n in np.flatnonzero(rays < 2):
            if names[n] not in held:
                if rays[n] == 0:
                    raise BundleError(f"point {names[n]!r} is used but observed on no photo")
                raise BundleError(f"point {names[n]!r} is observed on only one photo: it needs two rays "
                                  "(or full control coordinates)")
        seen = np.bincount(pairs[:, 1], minlength=len(photo_index))
        for n in np.flatnonzero(seen < 3):
            raise BundleError(f"photo {list(photo_index)[n]!r} observes {seen[n]} point(s): its six exterior-"
                              "orientation parameters need at least three")

    def _check_constrained_points(self, records, observed_points):
        used = {r[1] for rec in records for r in rec.refs if r[0] == "point"}
        seen = set(np.unique(observed_points).tolist())
        names = list(self.points)
        for n in sorted(used - seen):
            item = next(rec.label for rec in records if ("point", n) in rec.refs)
            raise BundleError(f"point {names[n]!r} of {item!r} is never observed on a photo")

    def _control_records(self, item, resolve, shape_ids, shape_kinds, shapes):
        ids = [resolve(item, p) for p in item.points]
        label, kind = item.name, item.kind
        out = []

        def add(name, refs, value=None, sigma=None, rows=None):
            out.append(_Record(name, tuple(refs), value, sigma, rows, label, kind))

        def pattern(name, extra=(), centre=None):
            order = self._reference_order(name, ids, centre)
            for row in conditions.instances(name, len(ids)):
                add(name, [order[i] for i in row] + list(extra))

        if kind == "distance":
            a, b = ids
            if a[0] == "station" and b[0] == "station":
                name = "camera_camera_distance"
            elif a[0] == "point" and b[0] == "point":
                name = "point_point_distance"
            else:
                name, (a, b) = "camera_point_distance", ((a, b) if a[0] == "station" else (b, a))
            add(name, [a, b], item.value, item.sigma)
        elif kind in ("angle", "horizontal_angle", "vertical_angle"):
            if item.value is not None:
                add("angle", ids, item.value, item.sigma)
            if kind == "horizontal_angle":
                pattern("horizontal_plane")
            elif kind == "vertical_angle":
                pattern("vertical_plane")
        elif kind in ("vertical_plane", "horizontal_plane", "vertical_line", "line"):
            pattern({"line": "general_line"}.get(kind, kind))
        elif kind == "plane":
            pattern("general_plane")
        elif kind == "horizontal_line":
            pattern("horizontal_line_level")
            if len(ids) >= 3:
                pattern("horizontal_line_plan")
        elif kind in ("sphere", "circle"):
            s = len(shapes)
            approx = np.array([self._position(r) for r in ids])
            shapes.append(fit_sphere(approx, item.label) if kind == "sphere" else fit_circle(approx, item.label))
            shape_ids.append(item.name)
            shape_kinds.append(kind)
            shape = ("shape", s)
            if kind == "sphere":
                pattern("sphere", [shape])
                if item.value is not None:
                    add("sphere_radius", [shape], item.value, item.sigma)
            else:
                pattern("circle_point", [shape])
                pattern("circle_plane", [shape], centre=shapes[-1][:3])
                if item.value is not None:
                    add("circle_radius", [shape], item.value, item.sigma)
        elif kind == "control_point":
            out += _control_point_records(item, ids[0])
        else:
            raise ControlError(f"{item.label}: kind {kind!r} is not used by the simultaneous system")
        return out

    def _reference_order(self, name, ids, centre=None):
        """The item's ids with well-conditioned reference points first (the condition set is the same).

        Eq. (33), (42): points 1, 2 far apart in plan; Eq. (37): 1, 2, 3 the
        largest triangle; Eq. (44): 1, 2 far apart; Eq. (54): 1, 2 seen from
        the centre at nearly a right angle.  Chosen on the approximations.
        """
        if name not in ("vertical_plane", "horizontal_line_plan", "general_plane", "general_line", "circle_plane"):
            return ids
        X = np.array([self._position(r) for r in ids], dtype=float)
        if name in ("vertical_plane", "horizontal_line_plan", "general_line"):
            Y = X[:, :2] if name != "general_line" else X
            D = np.linalg.norm(Y[:, None] - Y[None], axis=2)
            first = [int(v) for v in np.unravel_index(np.argmax(D), D.shape)]
        elif name == "general_plane":
            a, b = (int(v) for v in np.unravel_index(np.argmax(np.linalg.norm(X[:, None] - X[None], axis=2)),
                                                     (len(X), len(X))))
            area = np.linalg.norm(np.cross(X[b] - X[a], X - X[a]), axis=1)
            first = [a, b, int(np.argmax(area))]
        else:
            u = (X - centre) / np.linalg.norm(X - centre, axis=1, keepdims=True)
            sine = np.linalg.norm(np.cross(u[:, None], u[None]), axis=2)
            first = [int(v) for v in np.unravel_index(np.argmax(sine), sine.shape)]
        return [ids[i] for i in first] + [r for i, r in enumerate(ids) if i not in first]

    def _position(self, ref):
        kind, n = ref
        if kind == "station":
            return list(self.photos.values())[n]["exterior"][3:]
        return list(self.points.values())[n]["approximate"]

    def _hold_records(self, holds, resolve, photo_index):
        out = []
        kind = datum_module.MinimalConstraints.KIND
        for hold in holds:
            if hold.what == "point":
                ref = resolve(_Label(hold.label), hold.ids[0])
                rows = tuple("XYZ".index(c) for c in hold.parts)
                if ref[0] == "station":
                    ref = ("photo", ref[1])
                    out.append(_Record("observed_exterior", (ref,), self._exterior_value(ref[1]), None,
                                       tuple(3 + r for r in rows), hold.label, kind))
                else:
                    out.append(_Record("point_coordinates", (ref,), self._position(ref), None, rows, hold.label, kind))
            elif hold.what == "photo":
                if hold.ids[0] not in photo_index:
                    raise datum_module.DatumError(f"{hold.label}: {hold.ids[0]!r} is not a photo")
                n = photo_index[hold.ids[0]]
                rows = tuple(datum_module.PHOTO_PARTS.index(p) for p in hold.parts)
                out.append(_Record("observed_exterior", (("photo", n),), self._exterior_value(n), None, rows,
                                   hold.label, kind))
            elif hold.what == "distance":
                refs = [resolve(_Label(hold.label), p) for p in hold.ids]
                length = float(np.linalg.norm(np.subtract(self._position(refs[0]), self._position(refs[1]))))
                if refs[0][0] == "station" and refs[1][0] == "station":
                    name = "camera_camera_distance"
                elif refs[0][0] == "point" and refs[1][0] == "point":
                    name = "point_point_distance"
                else:
                    name = "camera_point_distance"
                    refs.sort(key=lambda r: r[0] != "station")
                out.append(_Record(name, tuple(refs), length, None, None, hold.label, kind))
            else:
                raise datum_module.DatumError(f"unknown minimal constraint {hold!r}")
        return out

    def _exterior_value(self, n):
        return list(self.photos.values())[n]["exterior"]

    # -- adjustment -----------------------------------------------------------

    def datum_strategy(self, datum):
        """The photolib.datum object for ``datum`` and the holds it brings."""
        if datum is None or datum == "none":
            return datum_module.MinimalConstraints([]), []
        if isinstance(datum, str):
            if datum != "inner":
                raise datum_module.DatumError(f"datum must be 'inner', None, InnerConstraints or a list of holds, "
                                              f"got {datum!r}")
            return datum_module.InnerConstraints(), []
        if isinstance(datum, datum_module.InnerConstraints):
            if datum.points is None:
                return datum_module.InnerConstraints(), []
            names = list(self.points)
            unknown = [p for p in datum.points if p not in self.points]
            if unknown:
                raise datum_module.DatumError(f"inner constraints on unknown points {unknown[:5]}")
            return datum_module.InnerConstraints([names.index(p) for p in datum.points]), []
        if isinstance(datum, datum_module.Hold):
            datum = [datum]
        holds = list(datum)
        if not all(isinstance(h, datum_module.Hold) for h in holds):
            raise datum_module.DatumError("minimal constraints must be Hold items (hold_point, hold_photo, "
                                          "hold_distance)")
        return datum_module.MinimalConstraints(holds), holds

    def analyse_datum(self):
        """Datum analysis (photolib.datum.DatumAnalysis) at the current approximations."""
        params, terms, _ = self.build()
        layout = adj.Layout(params, terms)
        residuals = [None if t.exact else np.zeros((t.n, _n_observed(t))) for t in layout.terms]
        return datum_module.analyse(adj.linearize(params, layout, residuals))

    def adjust(self, datum="inner", max_iterations=30, tolerance=1e-10, dense=False, statistics=True,
               alpha=0.05, alpha0=0.001, beta0=0.80):
        """Adjust the bundle; returns a :class:`BundleResult`.

        ``datum``: "inner" (inner constraints on all points, default),
        ``InnerConstraints(points=[ids])``, a list of holds
        (:func:`photolib.datum.hold_point`, ``hold_photo``, ``hold_distance``)
        for minimal constraints, or None (the control must fix everything).
        ``dense``: solve the whole bordered system at once (reference).
        ``statistics``: compute the redundancy numbers and data snooping
        (set False for very large networks; computed later on request).
        """
        if self._needs_initial_values():
            self.initial_values()
        strategy, holds = self.datum_strategy(datum)
        params, terms, info = self.build(holds)
        iteration = adj.iterate(params, terms, strategy, max_iterations=max_iterations, tolerance=tolerance,
                                dense=dense, describe_singular=datum_module.describe_singular)
        if getattr(strategy, "provisional", False):
            raise datum_module.DatumError("the adjustment converged while the minimal constraints still needed "
                                          "provisional inner constraints: the datum is not fixed by them")
        result = BundleResult(self, iteration, strategy, info, alpha, alpha0, beta0)
        if statistics:
            result.statistics
        return result

    @classmethod
    def from_mission(cls, mission, control=True, approximations=None, sigma=None):
        """A bundle of a simulated mission (photolib.mission).

        ``approximations``: None (no approximations: initial_values() is
        used), "truth", or a dict {"photos": {id: (6,)}, "points": {id: (3,)}}.
        """
        b = cls()
        sigma = mission.sigma_photo if sigma is None else sigma
        truth = approximations == "truth"
        given = approximations if isinstance(approximations, dict) else {}
        for pid in mission.photo_ids:
            photo = mission.photos[pid]
            exterior = photo.exterior if truth else given.get("photos", {}).get(pid)
            b.add_photo(pid, photo.interior[0], photo.interior[1:], exterior=exterior)
        for qid in mission.point_ids:
            approx = mission.object_points[qid] if truth else given.get("points", {}).get(qid)
            b.add_point(qid, approx)
        b.add_observations([mission.photo_ids[k] for k in mission.photo_index],
                           [mission.point_ids[j] for j in mission.point_index], mission.xy,
                           sigma if sigma > 0 else 1e-6)
        if control:
            for item in (mission.control if control is True else control):
                b.add_control(item)
        return b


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
    if ratios and abs(np.median(ratios) - 1.0) > 1e-6:
        parameters[0] *= float(np.median(ratios))
        parameters[4:7] *= float(np.median(ratios))
        report["scale_from_distances"] = float(np.median(ratios))
    report["parameters"] = parameters
    return lambda x: parameters[0] * np.asarray(x, float) @ R.T + parameters[4:7]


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
        result, used = trial, used + [item]
    report["absolute_orientation"] = result
    report["absolute_orientation_items"] = [i.name for i in used]
    report["absolute_orientation_skipped"] = errors
    if result is None:
        return identity, np.eye(3)
    parameters = np.array([result.parameters[p] for p in PARAMETERS], dtype=float)
    if not np.isfinite(parameters).all():
        return identity, np.eye(3)
    if not parameters[0] > 1e-9:          # a degenerate scale (the control fixes none): keep the model's
        parameters[0] = 1.0
    return parameters, result.rotation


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


class _Label:
    def __init__(self, label):
        self.label = label


def _n_observed(term):
    return sum(a.values.reshape(term.n, -1).shape[1] for a in term.observed if a.sigma is not None)


def _vector(value, size, label):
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


def _control_point_records(item, ref):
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
        out.append(_Record(name, (ref,), full, full_sigma, tuple(shift + c for c in observed), item.name, item.kind))
    if exact:
        out.append(_Record(name, (ref,), full, None, tuple(shift + c for c in exact), item.name, item.kind))
    return out


def _batch(records):
    """Terms from records: one per (condition, kinds of unknowns, exact or observed, rows)."""
    buckets = {}
    for rec in records:
        key = (rec.name, tuple(r[0] for r in rec.refs), rec.sigma is None, rec.rows)
        buckets.setdefault(key, []).append(rec)
    terms = []
    for (name, kinds, exact, rows), recs in buckets.items():
        spec = conditions.spec(name)
        args, u = [], 0
        for block, role, size in spec["blocks"]:
            if role == "observation":
                values = np.array([np.asarray(r.value, dtype=float) for r in recs]).reshape(len(recs), -1)
                values = values[:, 0] if size == 1 else values
                sigma = None if exact else np.array([np.broadcast_to(np.asarray(r.sigma, dtype=float), (size,))
                                                     for r in recs]).reshape(values.shape)
                args.append(adj.Observed(values, sigma))
            elif role == "constant":
                raise ValueError(f"{name}: constant blocks are not used by control conditions")
            else:
                kind = kinds[u]
                index = np.array([r.refs[u][1] for r in recs], dtype=int)
                if kind == "station":
                    args.append(adj.Unknown("photo", index, (3, 6)))
                else:
                    args.append(adj.Unknown(kind, index))
                u += 1
        terms.append(adj.Term(name, args, [r.label for r in recs], recs[0].kind, rows))
    return terms


# ----------------------------------------------------------------------------
# the result


class BundleResult:
    """Estimates, cofactors, statistics and datum report of a bundle adjustment.

    Attributes: ``photos`` {id: (6,)} exterior orientation (omega, phi,
    kappa, Xc, Yc, Zc); ``points`` {id: (3,)}; ``shapes`` {item name: (4,)};
    ``history`` [{iteration, max_correction, sigma0, datum_rows}];
    ``datum`` the DatumAnalysis at the solution (``datum_initial`` at the
    approximations); ``datum_method``; ``redundancy``; ``sigma0``;
    ``statistics`` (lazy, photolib.statistics.Statistics);
    ``misclosures`` {item name: largest |F| / |grad F| after the adjustment
    (a length)}.
    """

    def __init__(self, bundle, iteration, strategy, info, alpha=0.05, alpha0=0.001, beta0=0.80):
        self.iteration = iteration
        P = iteration.parameters
        self.parameters = P
        self.photos = {pid: P.photos[k].copy() for k, pid in enumerate(P.photo_ids)}
        self.points = {qid: P.points[j].copy() for j, qid in enumerate(P.point_ids)}
        self.shapes = {sid: P.shapes[s].copy() for s, sid in enumerate(P.shape_ids)}
        self.shape_kinds = dict(zip(P.shape_ids, P.shape_kinds))
        self.history = iteration.history
        self.iterations = len(iteration.history)
        self.converged = iteration.converged
        self.datum_method = strategy.method
        self.datum = strategy.analyses[-1] if strategy.analyses else None
        self.datum_initial = strategy.analyses[0] if strategy.analyses else None
        self.datum_rows = int(sum(g.n_rows for g in iteration.global_rows))
        self.surplus_constraints = getattr(strategy, "surplus", 0)
        lin = iteration.linearization
        self.n_observations = sum(lt.F.size for lt in lin.terms if lt.W is not None)
        self.n_constraints = sum(lt.F.size for lt in lin.terms if lt.W is None) + self.datum_rows
        self.n_unknowns = P.n_unknowns
        self.redundancy = self.n_observations - self.n_unknowns + self.n_constraints
        vtpv = adj.weighted_square_sum(lin, iteration.residuals)
        self.vtpv = vtpv
        self.sigma0 = math.sqrt(vtpv / self.redundancy) if self.redundancy > 0 else float("nan")
        self._alphas = (alpha, alpha0, beta0)
        self._statistics = None
        self.misclosures = self._misclosures()
        self.photo_residuals = iteration.residuals[0]     # the collinearity term is first
        self.observation_index = info

    def _misclosures(self):
        lin = self.iteration.linearization
        out = {}
        final = adj.linearize(self.parameters, lin.layout, self.iteration.residuals)
        for lt in final.terms:
            if lt.W is not None:
                continue
            grad = np.sqrt(sum(np.sum(J ** 2, axis=2) for J in lt.J))
            size = np.max(np.abs(lt.F) / np.where(grad > 0, grad, 1.0), axis=1)
            for label, s in zip(lt.term.labels, size):
                out[label] = max(out.get(label, 0.0), float(s))
        return out

    @property
    def max_misclosure(self):
        return max(self.misclosures.values()) if self.misclosures else 0.0

    @property
    def statistics(self):
        """photolib.statistics.Statistics (computed on first use)."""
        if self._statistics is None:
            alpha, alpha0, beta0 = self._alphas
            self._statistics = stats_module.compute(self.iteration, alpha, alpha0, beta0)
        return self._statistics

    # -- cofactors and covariances -------------------------------------------------

    def _ref(self, kind, key):
        P = self.parameters
        ids = {"photo": P.photo_ids, "point": P.point_ids, "shape": P.shape_ids}[kind]
        if key not in ids:
            raise KeyError(f"no {kind} {key!r} in the result")
        return adj.Unknown(kind, [ids.index(key)])

    def _kind_of(self, key):
        P = self.parameters
        for kind, ids in (("point", P.point_ids), ("photo", P.photo_ids), ("shape", P.shape_ids)):
            if key in ids:
                return kind
        raise KeyError(f"{key!r} is neither a photo, a point nor a shape of the result")

    def covariance(self, key, a_posteriori=False):
        """Covariance matrix of a photo (6 x 6), point (3 x 3) or shape (4 x 4) by id.

        A priori (sigma0 = 1: the standard deviations given are absolute),
        or scaled by the a posteriori variance factor.
        """
        return self.joint_covariance([key], a_posteriori)

    def joint_covariance(self, keys, a_posteriori=False):
        """Covariance matrix of several photos / points / shapes together (ids in order)."""
        L, sol = self.iteration.linearization.layout, self.iteration.solution
        refs = [L.ref(self._ref(self._kind_of(k), k)) for k in keys]
        blocks = [[sol.cofactor(a, b)[0] for b in refs] for a in refs]
        Q = np.block(blocks)
        return Q * (self.sigma0 ** 2 if a_posteriori else 1.0)

    def standard_deviations(self, key, a_posteriori=False):
        return np.sqrt(np.diag(self.covariance(key, a_posteriori)))

    def point_covariances(self):
        """(M, 3, 3) a priori covariances of all points (vectorized)."""
        L, sol = self.iteration.linearization.layout, self.iteration.solution
        ref = L.ref(adj.Unknown("point", np.arange(len(self.points))))
        return sol.cofactor(ref, ref)

    def photo_covariances(self):
        """(P, 6, 6) a priori covariances of all photos."""
        L, sol = self.iteration.linearization.layout, self.iteration.solution
        ref = L.ref(adj.Unknown("photo", np.arange(len(self.photos))))
        return sol.cofactor(ref, ref)

    def distance(self, first, second):
        """Adjusted distance between two points (or camera stations) and its a priori standard deviation."""
        from .generated.distances import point_point_distance
        a, b = (self.points[k] if k in self.points else self.photos[k][3:] for k in (first, second))
        F, J = point_point_distance(a, b, 0.0)
        value = math.sqrt(-F[0])
        keys = [first, second]
        Q = self.joint_covariance(keys)
        grads = []
        for key, block in zip(keys, ("point_j", "point_s")):
            g = -J[block].reshape(1, 3) / (2 * value)               # d|a - b| = -dF / (2 |a - b|)
            grads.append(g if key in self.points else np.hstack([np.zeros((1, 3)), g]))
        g = np.hstack(grads)
        return value, float(math.sqrt((g @ Q @ g.T)[0, 0]))

    def shape_radius(self, name):
        """Radius of a sphere or circle item and its a priori standard deviation.

        Sphere: r^2 = a^2 + b^2 + c^2 + d (Eq. (50)); the gradient comes from
        the generated ``sphere_radius`` (dr = -dF / (dF/dr)).  Circle: R.
        """
        from .generated.shapes import circle_radius, sphere_radius
        params = self.shapes[name]
        kind = self.shape_kinds[name]
        Q = self.covariance(name)
        if kind == "sphere":
            r = math.sqrt(params[:3] @ params[:3] + params[3])
            _, J = sphere_radius(params, r)
            g = -J["sphere"].reshape(4) / J["radius"].reshape(1)
        else:
            r = float(params[3])
            _, J = circle_radius(params, r)
            g = J["circle"].reshape(4)
        return r, float(math.sqrt(g @ Q @ g))

    def control_residuals(self):
        """{item name: residuals (k,)} of the observed relative control and control points."""
        out = {}
        for o in self.statistics.observations:
            if o.kind == PHOTO_COORDINATES:
                continue
            for label, v in zip(o.labels, o.residuals):
                out[label] = np.concatenate([out[label], v]) if label in out else v.copy()
        return out

    # -- report -----------------------------------------------------------------

    def summary(self):
        """A readable summary of the adjustment."""
        lines = [f"bundle: {len(self.photos)} photos, {len(self.points)} points, {len(self.shapes)} shapes; "
                 f"{self.n_observations} observations, {self.n_unknowns} unknowns, "
                 f"{self.n_constraints} constraints (datum: {self.datum_rows})",
                 f"redundancy r = n - u + c = {self.n_observations} - {self.n_unknowns} + {self.n_constraints} "
                 f"= {self.redundancy}",
                 f"iterations: {self.iterations} ({'converged' if self.converged else 'NOT converged'}); "
                 "largest corrections " + ", ".join(f"{h['max_correction']:.1e}" for h in self.history)]
        if self.datum is not None:
            lines.append(f"datum: {self.datum_method}" + (f" ({self.surplus_constraints} more rows than the "
                         "defect: they act as control)" if self.surplus_constraints > 0 else ""))
            lines.append(self.datum.summary())
        if self.misclosures:
            worst = max(self.misclosures, key=self.misclosures.get)
            lines.append(f"largest constraint misclosure after adjustment: {self.max_misclosure:.2e} ({worst})")
        if self._statistics is not None or self.redundancy > 0:
            st = self.statistics
            lines.append(str(st.variance))
            lines.append(f"sum of redundancy numbers: {st.redundancy_number_sum:.3f}")
            flagged = st.flagged()
            largest = st.largest()
            if largest:
                lines.append(f"largest |w|: {abs(largest[3]):.2f} ({largest[0]} {largest[1]} {largest[2]}); "
                             f"critical value {st.critical_w:.2f} (alpha0 = {st.alpha0})")
            lines.append(f"flagged by data snooping: {len(flagged)}"
                         + ("".join(f"\n  w = {w:+.2f}  {k} {l} {c}" for k, l, c, w in flagged[:10])))
        return "\n".join(lines)
