"""Self-calibration: cameras whose interior orientation and distortion are unknowns of the bundle.

A camera (:class:`Camera`) has the Brown parameters of photolib.symbolic.cameras,
(f, x0, y0, k1, k2, k3, p1, p2) in photo units, shared by all its photos.  Each
parameter is known (held by an exact ``observed_camera`` condition), free, or
observed with an a priori sigma (an observed ``observed_camera`` condition).
The photo coordinates of its photos enter by ``brown_collinearity`` (Eq. (26)
with distortion), whose Jacobian with respect to the camera block comes from
sympy through the generator.  The cameras are global blocks of the reduced
normal equations next to the photos (photolib.leastsquares.layout), so the cost stays
linear in the points.

:func:`calibration_report` gives each calibration parameter with its sigma, the
correlation matrix of the calibration parameters, their large correlations
with the exterior orientations, and warnings: |rho| > RHO_WARNING, and a
parameter that is not determinable -- its determinability 1 / (Q_ii N_ii),
the share of its information left once the other unknowns are estimated
(1 - R^2, R its multiple correlation with all of them), below DETERMINABLE.
"""
from dataclasses import dataclass, field

import numpy as np

from ..leastsquares import terms as adj
from .bundle_terms import PHOTO_COORDINATES, BundleError, Record

__all__ = ["PARAMETERS", "Camera", "make_camera", "check_cameras", "collinearity_term", "camera_records",
           "calibration_report", "describe_camera_defect", "RHO_WARNING", "DETERMINABLE"]

PARAMETERS = ("f", "x0", "y0", "k1", "k2", "k3", "p1", "p2")
RHO_WARNING = 0.95            # |rho| above this: a warning
RHO_LARGE = 0.8               # correlations with the exterior orientation listed from this |rho|
DETERMINABLE = 1e-5           # determinability 1 / (Q_ii N_ii) below this (R > 0.999995): not determinable
CAMERA_SHARE = 0.01           # a singular direction with this share in the camera parameters names them
CAMERA_KIND = "camera parameter"


@dataclass
class Camera:
    """A camera of the bundle: Brown parameters ``values`` (8,), which are ``free``, which have a ``sigma``."""
    id: object
    values: np.ndarray
    free: tuple = ()
    sigma: dict = field(default_factory=dict)

    @property
    def unknown(self):
        """Indices of the parameters estimated (free or with an a priori sigma)."""
        return [i for i, p in enumerate(PARAMETERS) if p in self.free or p in self.sigma]

    @property
    def held(self):
        return [i for i in range(len(PARAMETERS)) if i not in self.unknown]


def make_camera(camera_id, principal_distance, principal_point=(0.0, 0.0), distortion=None, free=(), sigma=None):
    """A validated :class:`Camera`; BundleError naming the camera for every bad parameter."""
    where = f"camera {camera_id!r}"
    distortion = dict(distortion or {})
    unknown = sorted(set(distortion) - set(PARAMETERS[3:]))
    if unknown:
        raise BundleError(f"{where}: unknown distortion parameter(s) {unknown}; known: {', '.join(PARAMETERS[3:])}")
    values = np.array([principal_distance, *principal_point] + [distortion.get(p, 0.0) for p in PARAMETERS[3:]],
                      dtype=float)
    if values.shape != (8,) or not np.isfinite(values).all() or values[0] <= 0:
        raise BundleError(f"{where}: the principal distance must be positive and every parameter finite, got "
                          f"f = {principal_distance}, principal point {principal_point}, distortion {distortion}")
    free, sigma = tuple(free), dict(sigma or {})
    for name in list(free) + list(sigma):
        if name not in PARAMETERS:
            raise BundleError(f"{where}: unknown camera parameter {name!r}; known: {', '.join(PARAMETERS)}")
    both = sorted(set(free) & set(sigma))
    if both:
        raise BundleError(f"{where}: parameter(s) {both} are given both free and with an a priori sigma")
    for name, s in sigma.items():
        if not (isinstance(s, (int, float)) and np.isfinite(s) and s > 0):
            raise BundleError(f"{where}: the a priori sigma of {name!r} must be positive and finite, got {s!r}")
    return Camera(camera_id, values, free, sigma)


def check_cameras(cameras, photo_camera, obs_photo, obs_point):
    """BundleError for a camera with unknown parameters that no photo uses, or seen by too few points.

    ``photo_camera`` {photo id: camera id}.  A camera whose parameters are
    estimated needs object points spread over its images: at least three
    (a resection) plus one per estimated parameter, counted as distinct points
    seen through it.
    """
    for cid, camera in cameras.items():
        names = [PARAMETERS[i] for i in camera.unknown]
        photos = [p for p, c in photo_camera.items() if c == cid]
        if names and not photos:
            raise BundleError(f"camera {cid!r}: parameter(s) {', '.join(names)} are to be estimated, but no photo "
                              "uses this camera")
        seen = {q for p, q in zip(obs_photo, obs_point) if photo_camera.get(p) == cid}
        need = 3 + len(names)
        if names and len(seen) < need:
            raise BundleError(f"camera {cid!r}: {len(seen)} object point(s) are seen through it, too few to estimate "
                              f"{', '.join(names)}: it needs at least {need} (three plus one per estimated "
                              "parameter), spread over the image")


def collinearity_term(k, j, xy, sigma, camera_index, labels):
    """The brown_collinearity Term of photo coordinates through calibrated cameras (attitude: the current one)."""
    return adj.Term("brown_collinearity", [adj.Unknown("photo", k), adj.Unknown("point", j), adj.Observed(xy, sigma),
                                           adj.Unknown("camera", camera_index), adj.Fixed(np.zeros(9))],
                    labels, PHOTO_COORDINATES)


def camera_records(cameras):
    """Records of ``observed_camera``: the held parameters exact, those with a sigma observed."""
    out = []
    for c, camera in enumerate(cameras.values()):
        ref, label = (("camera", c),), f"camera {camera.id}"
        if camera.held:
            out.append(Record("observed_camera", ref, camera.values, None, tuple(camera.held), label, CAMERA_KIND))
        observed = tuple(PARAMETERS.index(p) for p in camera.sigma)
        if observed:
            sigma = np.ones(8)
            sigma[list(observed)] = [camera.sigma[PARAMETERS[i]] for i in observed]
            out.append(Record("observed_camera", ref, camera.values, sigma, tuple(sorted(observed)), label,
                              CAMERA_KIND, components=tuple(sorted(observed))))
    return out


def _information(lin, n_cameras):
    """Diagonals N_ii (C, 8) of the normal equations of the camera parameters (before any elimination)."""
    N = np.zeros((n_cameras, 8))
    for lt in lin.terms:
        for u, J in zip(lt.term.unknowns, lt.J):
            if u.kind != "camera" or lt.W is None:
                continue
            diag = np.einsum("nri,nrs,nsi->ni", J, lt.W, J)
            np.add.at(N, u.index, diag)
    return N


def calibration_report(result):
    """{"cameras": {id: {parameter: {value, sigma, determinability}}}, "parameters": [(camera, name)],
    "correlation": matrix, "exterior_correlations": [...], "warnings": [...]} of a BundleResult."""
    P, it = result.parameters, result.iteration
    cameras = result.cameras
    if not cameras:
        return None
    L, sol = it.linearization.layout, it.solution
    refs, names = [], []
    for c, camera in enumerate(cameras.values()):
        for i in camera.unknown:
            refs.append(L.ref(adj.Unknown("camera", [c], (i, i + 1))))
            names.append((camera.id, PARAMETERS[i]))
    Q = np.block([[sol.cofactor(a, b)[0] for b in refs] for a in refs]) if refs else np.zeros((0, 0))
    sigma = np.sqrt(np.maximum(np.diag(Q), 0.0))
    safe = np.where(sigma > 0, sigma, 1.0)
    rho = Q / safe[:, None] / safe[None, :]
    N = _information(it.linearization, len(cameras))
    out = {"cameras": {}, "parameters": [list(n) for n in names], "correlation": rho.tolist(),
           "exterior_correlations": [], "warnings": []}
    for c, camera in enumerate(cameras.values()):
        entry = {}
        for i, name in enumerate(PARAMETERS):
            value = float(P.cameras[c, i])
            if i not in camera.unknown:
                entry[name] = {"value": value, "state": "known"}
                continue
            n = names.index((camera.id, name))
            determinability = 1.0 / (Q[n, n] * N[c, i]) if Q[n, n] * N[c, i] > 0 else 0.0
            entry[name] = {"value": value, "sigma": float(sigma[n]), "determinability": float(determinability),
                           "state": "free" if name in camera.free else "observed"}
            if determinability < DETERMINABLE:
                out["warnings"].append(f"camera {camera.id!r}: {name} is not determinable (determinability "
                                       f"{determinability:.1e} < {DETERMINABLE:g}: the other unknowns take almost all "
                                       "its information; the geometry cannot separate it)")
        out["cameras"][camera.id] = entry
    for a in range(len(names)):
        for b in range(a + 1, len(names)):
            if abs(rho[a, b]) > RHO_WARNING:
                out["warnings"].append(f"rho({_name(names[a])}, {_name(names[b])}) = {rho[a, b]:+.4f}: "
                                       f"|rho| > {RHO_WARNING}")
    out["exterior_correlations"] = _exterior_correlations(result, refs, names, sigma, out["warnings"])
    return out


def describe_camera_defect(solution, unit_free):
    """Words for a singular direction of the unit-free reduced system that moves camera parameters, or None.

    Names the camera parameters in it and the exterior-orientation parameters of the photos that move with
    them (f with the camera heights Zc over parallel views, the principal point with the tilts).
    """
    L, P = solution.L, solution.lin.parameters
    if not L.n_cameras:
        return None
    n_y = 6 * L.n_photos
    cams = unit_free[n_y:n_y + 6 * L.n_cameras * 2].reshape(L.n_cameras, -1)[:, :8]
    if np.sum(cams ** 2) < CAMERA_SHARE * np.sum(unit_free[:6 * L.n_slots] ** 2):
        return None
    big = np.abs(cams) >= 0.3 * np.abs(cams).max()
    named = [f"{PARAMETERS[i]} of camera {P.camera_ids[c]!r}" for c, i in zip(*np.nonzero(big))]
    photos = unit_free[:n_y].reshape(-1, 6)
    parts = ("omega", "phi", "kappa", "Xc", "Yc", "Zc")
    share = np.sum(photos ** 2, axis=0)
    moved = [parts[c] for c in np.flatnonzero(share >= 0.3 * share.max())] if share.max() > 0 else []
    return (f"not determinable: {', '.join(named)}: the reduced normal equations are singular along a change of "
            + (f"it together with {', '.join(moved)} of the photos" if moved else "it alone")
            + " (parallel views from one height do not separate f from the camera heights, nor the principal "
            "point from the tilts: give convergent views with rolls, control, or hold the parameter)")


def _name(pair):
    return f"{pair[1]} of camera {pair[0]!r}"


def _exterior_correlations(result, refs, names, sigma, warnings):
    """Correlations of the calibration parameters with the photos' (d_omega, d_phi, d_kappa, Xc, Yc, Zc)."""
    L, sol = result.iteration.linearization.layout, result.iteration.solution
    n_photos = len(result.parameters.photos)
    if not refs or not n_photos:
        return []
    photos = L.ref(adj.Unknown("photo", np.arange(n_photos)))
    Qpp = sol.cofactor(photos, photos)
    sp = np.sqrt(np.maximum(np.diagonal(Qpp, axis1=1, axis2=2), 0.0))
    out = []
    parts = ("omega", "phi", "kappa", "Xc", "Yc", "Zc")
    for n, ref in enumerate(refs):
        cross = sol.cofactor(ref, photos)[:, 0, :]          # (P, 6): the camera's one row against each photo
        rho = cross / (sigma[n] * np.where(sp > 0, sp, 1.0)) if sigma[n] > 0 else 0 * cross
        for k, c in zip(*np.nonzero(np.abs(rho) >= RHO_LARGE)):
            pid = result.parameters.photo_ids[k]
            out.append({"camera": names[n][0], "parameter": names[n][1], "photo": pid, "exterior": parts[c],
                        "rho": float(rho[k, c])})
            if abs(rho[k, c]) > RHO_WARNING:
                warnings.append(f"rho({_name(names[n])}, {parts[c]} of photo {pid!r}) = {rho[k, c]:+.4f}: "
                                f"|rho| > {RHO_WARNING}")
    return out
