"""The result of a bundle adjustment: estimates by id, covariances, statistics, datum, summary."""
import math

import numpy as np

from ..leastsquares import statistics as stats_module, terms as adj
from ..generated.distances import point_point_distance
from .attitude import GIMBAL_LOCK, near_gimbal_lock, opk_jacobian
from .bundle_terms import PHOTO_COORDINATES
from .calibration import calibration_report
from .shapes import radius, radius_gradient

__all__ = ["BundleResult"]


class BundleResult:
    """Estimates, cofactors, statistics and datum report of a bundle adjustment.

    Attributes: ``photos`` {id: (6,)} exterior orientation (omega, phi,
    kappa, Xc, Yc, Zc); ``rotations`` {id: (3, 3)} R of each photo (the
    attitude the adjustment carries; omega, phi, kappa follow from it, see
    :meth:`gimbal_lock`); ``points`` {id: (3,)}; ``shapes`` {item name: its parameters (k,)};
    ``history`` [{iteration, max_correction, sigma0, datum_rows}];
    ``datum`` the DatumAnalysis at the solution (``datum_initial`` at the
    approximations); ``datum_method``; ``redundancy``; ``sigma0``;
    ``statistics`` (lazy, photolib.leastsquares.statistics.Statistics);
    ``misclosures`` {item name: largest |F| / |grad F| after the adjustment
    (a length)}; ``approach`` the report of the approach run before the
    adjustment from a rough start (photolib.simultaneous.approach.approach_start:
    ``ran``, ``iterations``, ``history``, ``shapes`` fitted anew, ``error``).
    """

    def __init__(self, bundle, iteration, strategy, info, alpha=0.05, alpha0=0.001, beta0=0.80):
        self.iteration = iteration
        P = iteration.parameters
        self.parameters = P
        self.photos = {pid: P.photos[k].copy() for k, pid in enumerate(P.photo_ids)}
        self.rotations = {pid: P.rotations[k].copy() for k, pid in enumerate(P.photo_ids)}
        self.points = {qid: P.points[j].copy() for j, qid in enumerate(P.point_ids)}
        self.shapes = {sid: P.shapes[s, :n].copy() for s, (sid, n) in enumerate(zip(P.shape_ids, P.shape_sizes))}
        self.shape_kinds = dict(zip(P.shape_ids, P.shape_kinds))
        self.history = iteration.history
        self.iterations = len(iteration.history)
        self.converged = iteration.converged
        self.datum_method = strategy.method
        self.datum = strategy.analyses[-1] if strategy.analyses else None
        self.datum_initial = strategy.analyses[0] if strategy.analyses else None
        self.datum_rows = int(sum(g.n_rows for g in iteration.global_rows))
        self.surplus_constraints = getattr(strategy, "surplus", 0)
        self.n_observations, self.n_unknowns, self.n_constraints = stats_module.condition_counts(
            iteration.linearization, iteration.global_rows)
        last = iteration.history[-1]              # v^T P v, r and s0 of the last iteration (photolib.leastsquares.iterate)
        self.redundancy, self.vtpv, self.sigma0 = last["redundancy"], last["vtpv"], last["sigma0"]
        self._alphas = (alpha, alpha0, beta0)
        self._statistics = None
        self.misclosures = self._misclosures()
        # the photo coordinates: the collinearity term, then brown_collinearity (cameras), in info's order
        self.photo_residuals = np.vstack([v for t, v in zip(iteration.linearization.layout.terms, iteration.residuals)
                                          if t.kind == PHOTO_COORDINATES and t.name.endswith("collinearity")])
        self.cameras = dict(getattr(bundle, "cameras", {}))
        self.camera_values = {cid: P.cameras[c].copy() for c, cid in enumerate(P.camera_ids)}
        self._calibration = None
        self.observation_index = info
        self.approach = {"ran": False}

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
    def calibration(self):
        """The self-calibration report (photolib.simultaneous.calibration.calibration_report), None without cameras."""
        if self._calibration is None and self.cameras:
            self._calibration = calibration_report(self)
        return self._calibration

    @property
    def max_misclosure(self):
        return max(self.misclosures.values()) if self.misclosures else 0.0

    @property
    def statistics(self):
        """photolib.leastsquares.statistics.Statistics (computed on first use)."""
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
        return P.block(kind, [ids.index(key)])

    def _kind_of(self, key):
        P = self.parameters
        for kind, ids in (("point", P.point_ids), ("photo", P.photo_ids), ("shape", P.shape_ids)):
            if key in ids:
                return kind
        raise KeyError(f"{key!r} is neither a photo, a point nor a shape of the result")

    def covariance(self, key, a_posteriori=False):
        """Covariance matrix of a photo (6 x 6), point (3 x 3) or shape (k x k, its parameters) by id.

        A priori (sigma0 = 1: the standard deviations given are absolute),
        or scaled by the a posteriori variance factor.  A photo's is that of
        (omega, phi, kappa, Xc, Yc, Zc), propagated from the attitude
        increment (not finite for omega and kappa at gimbal lock: use
        ``attitude=True`` for (d_omega, d_phi, d_kappa, Xc, Yc, Zc)).
        """
        return self.joint_covariance([key], a_posteriori)

    def joint_covariance(self, keys, a_posteriori=False, attitude=False):
        """Covariance matrix of several photos / points / shapes together (ids in order).

        ``attitude``: photos in the adjustment's unknowns (the increment
        dtheta of R <- R(dtheta) R, regular at every attitude) instead of
        omega, phi, kappa.
        """
        L, sol = self.iteration.linearization.layout, self.iteration.solution
        refs = [L.ref(self._ref(self._kind_of(k), k)) for k in keys]
        blocks = [[sol.cofactor(a, b)[0] for b in refs] for a in refs]
        Q = np.block(blocks)
        if not attitude:
            T = _block_diagonal([opk_jacobian(self.rotations[k])[0] if self._kind_of(k) == "photo"
                                 else np.eye(self._ref(self._kind_of(k), k).size) for k in keys])
            with np.errstate(invalid="ignore"):
                Q = T @ Q @ T.T
        return Q * (self.sigma0 ** 2 if a_posteriori else 1.0)

    def attitude_covariance(self, key, a_posteriori=False):
        """Covariance (6 x 6) of a photo's attitude increment and station (d_omega, d_phi, d_kappa, Xc, Yc, Zc)."""
        return self.joint_covariance([key], a_posteriori, attitude=True)

    def gimbal_lock(self):
        """Ids of the photos with phi within GIMBAL_LOCK of +-pi/2 (omega and kappa nearly undefined)."""
        return [pid for pid, e in self.photos.items() if near_gimbal_lock(e[1])]

    def standard_deviations(self, key, a_posteriori=False):
        return np.sqrt(np.diag(self.covariance(key, a_posteriori)))

    def point_covariances(self):
        """(M, 3, 3) a priori covariances of all points (vectorized)."""
        L, sol = self.iteration.linearization.layout, self.iteration.solution
        ref = L.ref(adj.Unknown("point", np.arange(len(self.points))))
        return sol.cofactor(ref, ref)

    def photo_covariances(self, attitude=False):
        """(P, 6, 6) a priori covariances of all photos (of the attitude increments with ``attitude``)."""
        L, sol = self.iteration.linearization.layout, self.iteration.solution
        ref = L.ref(adj.Unknown("photo", np.arange(len(self.photos))))
        Q = sol.cofactor(ref, ref)
        if attitude:
            return Q
        T = opk_jacobian(self.parameters.rotations)
        with np.errstate(invalid="ignore"):
            return T @ Q @ np.swapaxes(T, 1, 2)

    def distance(self, first, second):
        """Adjusted distance between two points (or camera stations) and its a priori standard deviation."""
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
        return value, sigma_from_variance(float((g @ Q @ g.T)[0, 0]), g, Q, f"distance {first}-{second}")

    def shape_radius(self, name):
        """Radius of a shape item (sphere, circle, ...) and its a priori standard deviation.

        The radius by the kind's rule (photolib.simultaneous.shapes.radius: the
        sphere's r^2 = a^2 + b^2 + c^2 + d of Eq. (50), the circle's R), its
        gradient from the known-radius condition, dr = -dF/dp / (dF/dr).
        """
        params, kind = self.shapes[name], self.shape_kinds[name]
        Q = self.covariance(name)
        r = radius(kind, params)
        g = radius_gradient(kind, params, r)
        return r, sigma_from_variance(float(g @ Q @ g), g, Q, f"radius of {name!r}")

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

    def gimbal_lock_words(self):
        """Lines on the photos near gimbal lock, each with its rotation matrix R (empty when none)."""
        lines = []
        for pid in self.gimbal_lock():
            R = self.rotations[pid]
            lines.append(f"photo {pid!r}: phi = {np.degrees(self.photos[pid][1]):.4f} deg, near gimbal lock "
                         f"(within {np.degrees(GIMBAL_LOCK):g} deg of +-90 deg omega and kappa are not "
                         "separately defined, only omega -+ kappa); R = "
                         + "[" + "; ".join(" ".join(f"{v:+.9f}" for v in row) for row in R) + "]")
        return lines

    def summary(self):
        """A readable summary of the adjustment."""
        lines = [f"bundle: {len(self.photos)} photos, {len(self.points)} points, {len(self.shapes)} shapes; "
                 f"{self.n_observations} observations, {self.n_unknowns} unknowns, "
                 f"{self.n_constraints} constraints (datum: {self.datum_rows})",
                 f"redundancy r = n - u + c = {self.n_observations} - {self.n_unknowns} + {self.n_constraints} "
                 f"= {self.redundancy}",
                 f"iterations: {self.iterations} ({'converged' if self.converged else 'NOT converged'}); "
                 "largest corrections " + ", ".join(f"{h['max_correction']:.1e}" for h in self.history)]
        if self.approach.get("ran"):
            a = self.approach
            lines.append(f"approach from a rough start: {a['iterations']} iterations without shapes and holds"
                         + (f"; shapes fitted anew: {', '.join(map(str, a['shapes']))}" if a["shapes"] else "")
                         + (f" ({a['error']})" if a.get("error") else ""))
        if self.datum is not None:
            lines.append(f"datum: {self.datum_method}" + (f" ({self.surplus_constraints} more rows than the "
                         "defect: they act as control)" if self.surplus_constraints > 0 else ""))
            lines.append(self.datum.summary())
        lines += self.gimbal_lock_words()
        if self.calibration is not None:
            for cid, entry in self.calibration["cameras"].items():
                lines.append(f"camera {cid!r}: " + ", ".join(
                    f"{n} = {e['value']:.6g}" + (f" +- {e['sigma']:.2g}" if "sigma" in e else " (known)")
                    for n, e in entry.items()))
            lines += [f"  warning: {w}" for w in self.calibration["warnings"][:10]]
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


def sigma_from_variance(variance, g, Q, what):
    """sqrt(g Q g^t) of a propagated variance; 0 for a held quantity, whose variance is 0 +- round-off.

    A value below zero by more than round-off (1e-9 of the sum of |g| |Q| |g|, or of |g|^2 times
    the largest element of Q: the round-off of a held parameter is that of the block it is in)
    means Q is not a covariance matrix and is refused with a message naming ``what``.
    """
    g, Q = np.abs(np.asarray(g, dtype=float)).reshape(-1), np.abs(np.asarray(Q, dtype=float))
    scale = max(float(g @ Q @ g), float(g @ g) * float(Q.max(initial=0.0)))
    if not variance >= -1e-9 * scale:
        raise ValueError(f"{what}: propagated variance {variance:.3g} is negative beyond round-off "
                         f"(scale {scale:.3g}): the covariance matrix is not positive semidefinite")
    return math.sqrt(max(variance, 0.0))


def _block_diagonal(blocks):
    n = sum(b.shape[0] for b in blocks)
    out = np.zeros((n, n))
    k = 0
    for b in blocks:
        out[k:k + b.shape[0], k:k + b.shape[0]] = b
        k += b.shape[0]
    return out
