"""The simultaneous system: a bundle of photos with relative control.

A :class:`Bundle` holds photos with known interior orientation (focal
length, principal point) and unknown exterior orientation (omega, phi,
kappa, Xc, Yc, Zc; R = R_kappa R_phi R_omega), object points, photo
coordinates, and any number of control items (photolib.model.control), each
turned into the paper's conditions.  omega, phi, kappa are the input and
output form; the adjustment carries each photo's R and corrects it by the
local increment R <- R(dtheta) R0 (photolib.simultaneous.attitude), so any attitude
works, also a camera looking along +-X (phi = +-90 deg, gimbal lock):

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
(:func:`initial_values`, photolib.simultaneous.initial_values), from a rough start first
runs the approach (:func:`approach_start`: the network without its shapes,
then the shapes fitted anew), runs the engine (photolib.leastsquares.iterate) with
the datum fixed by inner constraints (default) or by minimal constraints
(photolib.simultaneous.datum), and returns a :class:`BundleResult`
(photolib.simultaneous.bundle_result): estimates by id, covariances
(:meth:`BundleResult.covariance`, ``joint_covariance``, ``distance``,
``shape_radius``), statistics (photolib.leastsquares.statistics), the datum analysis,
the iteration history and a readable ``summary()``.  The control items
become condition terms in photolib.simultaneous.bundle_terms.
"""
import numpy as np

from .. import conditions
from ..leastsquares import iterate, layout as adjust_layout, terms as adjust_terms
from ..model.control import ControlError, ControlItem
from ..model.kinds import KIND_TABLE, valued_condition
from . import calibration, datum as datum_module
from .approach import angle_band, approach_start, needs_approach
from .bundle_result import BundleResult
from .bundle_terms import (PHOTO_COORDINATES, BundleError, Label, Record, batch,
                           control_point_records, _sigma, vector)
from .initial_values import initial_values
from .shapes import start_values

__all__ = ["Bundle"]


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
        self.cameras = {}               # id -> photolib.simultaneous.calibration.Camera (self-calibration)

    # -- input ----------------------------------------------------------------

    def add_camera(self, camera_id, principal_distance, principal_point=(0.0, 0.0), distortion=None, free=(),
                   sigma=None):
        """A camera shared by photos (``add_photo(..., camera=id)``): Brown parameters in photo units, each known,
        ``free`` (names of photolib.simultaneous.calibration.PARAMETERS) or observed with an a priori ``sigma``
        {name: sigma}; the estimated ones are unknowns of the bundle (self-calibration)."""
        if camera_id in self.cameras:
            raise BundleError(f"camera {camera_id!r} added twice")
        self.cameras[camera_id] = calibration.make_camera(camera_id, principal_distance, principal_point,
                                                          distortion, free, sigma)

    def add_photo(self, photo_id, focal_length=None, principal_point=(0.0, 0.0), exterior=None, exterior_sigma=None,
                  camera=None):
        """A photo with known interior orientation, or taken with ``camera`` (:meth:`add_camera`);
        ``exterior`` an approximation (weighted if a sigma is given)."""
        if photo_id in self.photos:
            raise BundleError(f"photo {photo_id!r} added twice")
        if camera is not None:
            if camera not in self.cameras:
                raise BundleError(f"photo {photo_id!r}: unknown camera {camera!r} (known: "
                                  f"{', '.join(map(repr, self.cameras)) or 'none: add_camera first'})")
            if focal_length is not None:
                raise BundleError(f"photo {photo_id!r}: give either a camera or a focal length, not both")
            focal_length, principal_point = self.cameras[camera].values[0], self.cameras[camera].values[1:3]
        elif focal_length is None:
            raise BundleError(f"photo {photo_id!r}: needs a focal length or a camera")
        interior = np.array([focal_length, *principal_point], dtype=float)
        if interior.shape != (3,) or not np.isfinite(interior).all() or interior[0] <= 0:
            raise BundleError(f"photo {photo_id!r}: focal length must be positive and the principal point "
                              f"two finite numbers, got {focal_length}, {principal_point}")
        self.photos[photo_id] = {"interior": interior, "exterior": vector(exterior, 6, f"photo {photo_id!r}"),
                                 "sigma": _sigma(exterior_sigma, 6, f"photo {photo_id!r}"), "camera": camera}

    def add_point(self, point_id, approximate=None, sigma=None):
        """An object point; ``approximate`` coordinates (weighted approximate values if ``sigma``)."""
        if point_id in self.points and self.points[point_id]["approximate"] is not None:
            raise BundleError(f"point {point_id!r} added twice")
        if sigma is not None and approximate is None:
            raise BundleError(f"point {point_id!r}: a standard deviation needs approximate coordinates")
        self.points[point_id] = {"approximate": vector(approximate, 3, f"point {point_id!r}"),
                                 "sigma": _sigma(sigma, 3, f"point {point_id!r}")}

    def set_exterior(self, photo_id, exterior, sigma=None):
        """Give (or replace) a photo's approximate exterior orientation, weighted if ``sigma``."""
        if photo_id not in self.photos:
            raise BundleError(f"unknown photo {photo_id!r}: add_photo first")
        self.photos[photo_id]["exterior"] = vector(exterior, 6, f"photo {photo_id!r}")
        self.photos[photo_id]["sigma"] = _sigma(sigma, 6, f"photo {photo_id!r}")

    def set_point(self, point_id, approximate, sigma=None):
        """Give (or replace) a point's approximate coordinates, weighted if ``sigma``."""
        if point_id not in self.points:
            raise BundleError(f"unknown point {point_id!r}")
        self.points[point_id] = {"approximate": vector(approximate, 3, f"point {point_id!r}"),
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
        """A ControlItem (photolib.model.control): relative control, or a control point."""
        if not isinstance(item, ControlItem):
            raise BundleError(f"add_control needs a ControlItem, got {type(item).__name__}")
        if KIND_TABLE[item.kind].constraint and item.sigma is not None:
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
        shape_ids, shape_kinds, shapes, shape_refs = [], [], [], []
        records = []
        for item in self.control:
            records += self._control_records(item, resolve, shape_ids, shape_kinds, shapes, shape_refs)
        for pid, p in self.points.items():
            if p["sigma"] is not None:
                records.append(Record("point_coordinates", (("point", point_index[pid]),), p["approximate"],
                                       p["sigma"], None, f"approximate {pid}", "approximate point"))
        for pid, p in self.photos.items():
            if p["sigma"] is not None:
                records.append(Record("observed_exterior", (("photo", photo_index[pid]),), p["exterior"],
                                       p["sigma"], None, f"approximate {pid}", "approximate photo"))
        records += self._hold_records(holds, resolve, photo_index)
        self._check_constrained_points(records, j)
        photo_camera = {pid: p.get("camera") for pid, p in self.photos.items() if p.get("camera") is not None}
        calibration.check_cameras(self.cameras, photo_camera, obs_photo, obs_point)
        camera_ids = list(self.cameras)
        params = adjust_terms.Parameters(
            np.array([p["exterior"] for p in self.photos.values()]),
            np.array([p["approximate"] for p in self.points.values()]),
            adjust_terms.Parameters.stack_shapes(shapes), list(self.photos), list(self.points), shape_ids,
            shape_kinds, shape_units=[KIND_TABLE[k].shape.units for k in shape_kinds],
            cameras=np.array([c.values for c in self.cameras.values()]).reshape(-1, 8), camera_ids=camera_ids)
        interiors = np.array([p["interior"] for p in self.photos.values()])
        labels = np.array([f"{a} on {b}" for a, b in zip(obs_point, obs_photo)], dtype=object)
        camera_of = np.array([camera_ids.index(p["camera"]) if p.get("camera") is not None else -1
                              for p in self.photos.values()], dtype=int)[k]
        plain = np.flatnonzero(camera_of < 0)
        through = np.flatnonzero(camera_of >= 0)          # photo coordinates through a camera of add_camera
        terms = []
        if len(plain):
            terms.append(adjust_terms.Term("collinearity", [adjust_terms.Unknown("photo", k[plain]),
                                                            adjust_terms.Unknown("point", j[plain]),
                                                            adjust_terms.Observed(xy[plain], sig[plain]),
                                                            adjust_terms.Fixed(interiors[k[plain]])],
                                           list(labels[plain]), PHOTO_COORDINATES))
        if len(through):
            terms.append(calibration.collinearity_term(k[through], j[through], xy[through], sig[through],
                                                       camera_of[through], list(labels[through])))
        order = np.r_[plain, through]                     # the observations in the order of the terms
        terms += batch(records + calibration.camera_records(self.cameras))
        return params, terms, {"photo_index": k[order], "point_index": j[order], "shape_refs": shape_refs,
                               "order": order}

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

    def _control_records(self, item, resolve, shape_ids, shape_kinds, shapes, shape_refs):
        ids = [resolve(item, p) for p in item.points]
        label, kind = item.name, item.kind
        out = []

        def add(name, refs, value=None, sigma=None, rows=None):
            out.append(Record(name, tuple(refs), value, sigma, rows, label, kind))

        def pattern(name, extra=(), centre=None):
            order = self._reference_order(name, ids, centre)
            for row in conditions.instances(name, len(ids)):
                add(name, [order[i] for i in row] + list(extra))

        def patterns():
            for name, need in KIND_TABLE[kind].patterns:     # the kind's row in photolib.model.kinds
                if len(ids) >= need:
                    pattern(name)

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
                self._check_angle(item, ids)
                add("angle", ids, item.value, item.sigma)
            patterns()                        # the plane of a horizontal or vertical angle
        elif KIND_TABLE[kind].constraint:
            patterns()
        elif KIND_TABLE[kind].shape is None and KIND_TABLE[kind].patterns:    # a shape of distinct points
            self._check_corners(item, ids)
            patterns()                        # the rectangle's, the square's conditions on its corners
            if item.value is not None:        # its known sides: the kind's one condition beyond its patterns
                name = valued_condition(kind)
                add(name, ids[:len(conditions.point_blocks(name))], item.value, item.sigma)
        elif KIND_TABLE[kind].shape is not None:        # its conditions, internal conditions and known radius
            row = KIND_TABLE[kind].shape
            shape = ("shape", len(shapes))
            shapes.append(start_values(kind, np.array([self._position(r) for r in ids]), item.label))
            shape_ids.append(item.name)
            shape_kinds.append(kind)
            shape_refs.append(tuple(ids))
            for name in row.conditions:
                pattern(name, [shape], centre=shapes[-1][:3])
            for name in row.internal:
                add(name, [shape])
            if item.value is not None:
                add(row.radius, [shape], item.value, item.sigma)
        elif kind == "control_point":
            out += control_point_records(item, ids[0])
        else:
            raise ControlError(f"{item.label}: kind {kind!r} is not used by the simultaneous system")
        return out

    def _check_corners(self, item, ids):
        """Refuse corners of a rectangle or a square whose approximations lie on one line (no right angle)."""
        X = np.array([self._position(r) for r in ids], dtype=float)
        if not np.isfinite(X).all():
            return
        size = np.linalg.svd(X - X.mean(axis=0), compute_uv=False)
        if size[1] <= 1e-6 * size[0]:
            raise BundleError(f"{item.label}: its corners {', '.join(map(str, item.points))} lie on one line: "
                              f"they make no {item.kind}")

    def _check_angle(self, item, ids):
        """Refuse an angle too near 0 or pi, observed or in the approximations (see :func:`angle_band`)."""
        band = angle_band(item.sigma)
        hint = ("; a known angle this near 0 or pi says that the three points are on one line: give a line "
                "condition, Eq. (44)-(46) (ControlItem('line', ...)), instead")
        theta = float(item.value)
        if min(theta, np.pi - theta) < band:
            raise BundleError(f"{item.label}: the angle {theta:.6g} rad is within {band:.3g} rad of "
                              f"{'0' if theta < np.pi / 2 else 'pi'}: the cosine-law condition Eq. (47) has lost "
                              f"its sensitivity to it{hint}")
        X = np.array([self._position(r) for r in ids], dtype=float)
        if not np.isfinite(X).all():
            return
        u, v = X[1] - X[0], X[2] - X[0]
        nu, nv = np.linalg.norm(u), np.linalg.norm(v)
        if nu == 0 or nv == 0:
            raise BundleError(f"{item.label}: two of its points coincide in the approximations{hint}")
        current = float(np.arctan2(np.linalg.norm(np.cross(u, v)), u @ v))
        if min(current, np.pi - current) < band:
            raise BundleError(f"{item.label}: in the approximations its points make an angle of {current:.6g} rad, "
                              f"within {band:.3g} rad of {'0' if current < np.pi / 2 else 'pi'} (the item says "
                              f"{theta:.6g} rad): Eq. (47) cannot move it from there{hint}")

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
                ref = resolve(Label(hold.label), hold.ids[0])
                rows = tuple("XYZ".index(c) for c in hold.parts)
                if ref[0] == "station":
                    ref = ("photo", ref[1])
                    out.append(Record("observed_exterior", (ref,), self._exterior_value(ref[1]), None,
                                       tuple(3 + r for r in rows), hold.label, kind))
                else:
                    out.append(Record("point_coordinates", (ref,), self._position(ref), None, rows, hold.label, kind))
            elif hold.what == "photo":
                if hold.ids[0] not in photo_index:
                    raise datum_module.DatumError(f"{hold.label}: {hold.ids[0]!r} is not a photo")
                n = photo_index[hold.ids[0]]
                rows = tuple(datum_module.PHOTO_PARTS.index(p) for p in hold.parts)
                self._check_angle_hold(hold, rows, n)
                out.append(Record("observed_exterior", (("photo", n),), self._exterior_value(n), None, rows,
                                   hold.label, kind))
            elif hold.what == "distance":
                refs = [resolve(Label(hold.label), p) for p in hold.ids]
                length = float(np.linalg.norm(np.subtract(self._position(refs[0]), self._position(refs[1]))))
                if refs[0][0] == "station" and refs[1][0] == "station":
                    name = "camera_camera_distance"
                elif refs[0][0] == "point" and refs[1][0] == "point":
                    name = "point_point_distance"
                else:
                    name = "camera_point_distance"
                    refs.sort(key=lambda r: r[0] != "station")
                out.append(Record(name, tuple(refs), length, None, None, hold.label, kind))
            else:
                raise datum_module.DatumError(f"unknown minimal constraint {hold!r}")
        return out

    def _check_angle_hold(self, hold, rows, n):
        """DatumError for a hold of omega or kappa without the other angles at gimbal lock (phi = +-90 deg)."""
        angles = {r for r in rows if r < 3}
        phi = self._exterior_value(n)[1]
        if angles and angles != {0, 1, 2} and angles != {1} and abs(abs(phi) - np.pi / 2) < GIMBAL_LOCK_HOLD:
            raise datum_module.DatumError(
                f"{hold.label}: photo {hold.ids[0]!r} looks along +-X (phi = {np.degrees(phi):.6f} deg, gimbal "
                "lock): omega and kappa are not separately defined there; hold omega, phi and kappa together "
                "(the attitude) or other parameters")

    def _exterior_value(self, n):
        return list(self.photos.values())[n]["exterior"]

    # -- adjustment -----------------------------------------------------------

    def datum_strategy(self, datum):
        """The photolib.simultaneous.datum object for ``datum`` and the holds it brings."""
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
        """Datum analysis (photolib.simultaneous.datum.DatumAnalysis) at the current approximations."""
        params, terms, _ = self.build()
        layout = adjust_layout.Layout(params, terms)
        return datum_module.analyse(adjust_terms.linearize(params, layout, adjust_terms.zero_residuals(layout.terms)))

    def adjust(self, datum="inner", max_iterations=30, tolerance=1e-10, dense=False, statistics=True,
               alpha=0.05, alpha0=0.001, beta0=0.80, progress=None, approach="auto"):
        """Adjust the bundle; returns a :class:`BundleResult`.

        ``datum``: "inner" (inner constraints on all points, default),
        ``InnerConstraints(points=[ids])``, a list of holds
        (:func:`photolib.simultaneous.datum.hold_point`, ``hold_photo``, ``hold_distance``)
        for minimal constraints, or None (the control must fix everything).
        ``dense``: solve the whole bordered system at once (reference).
        ``statistics``: compute the redundancy numbers and data snooping
        (set False for very large networks; computed later on request).
        ``progress``: called with each iteration's history entry (a dict
        with iteration, max_correction, sigma0, redundancy, datum_rows, ...).
        ``approach``: "auto" runs :func:`approach` first when the start is
        rough (the datum analysis at the approximations is not decisive) and
        the bundle has shapes or the datum is fixed by minimal constraints;
        True always, False never.  ``result.approach`` reports it.
        """
        if self._needs_initial_values():
            self.initial_values()
        strategy, holds = self.datum_strategy(datum)
        params, terms, info = self.build(holds)
        report = {"ran": False, "reason": "approach=False" if approach is False else "the start is not rough, "
                  "or nothing depends on it (no shapes, no minimal constraints)"}
        if approach is True or (approach == "auto" and needs_approach(params, terms, strategy)):
            params, report = approach_start(params, terms, info, dense=dense)
        iteration = iterate.iterate(params, terms, strategy, max_iterations=max_iterations, tolerance=tolerance,
                                dense=dense, describe_singular=datum_module.describe_singular, progress=progress)
        if getattr(strategy, "provisional", False):
            raise datum_module.DatumError("the adjustment converged while the minimal constraints still needed "
                                          f"provisional inner constraints: {strategy.left}")
        result = BundleResult(self, iteration, strategy, info, alpha, alpha0, beta0)
        result.approach = report
        if statistics:
            result.statistics
        return result

    @classmethod
    def from_mission(cls, mission, control=True, approximations=None, sigma=None):
        """A bundle of a simulated mission (photolib.simulation.mission).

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


GIMBAL_LOCK_HOLD = 1e-6     # radians from phi = +-90 deg within which omega or kappa alone cannot be held
