"""The datum of the simultaneous system: which similarity transformations are free.

Collinearity, Eq. (26), is unchanged when object space -- points, camera
stations, photo attitudes and shapes together -- undergoes the similarity
of Eq. (1), X' = s R (X - X_r) + X_r + C: without absolute control the
bundle has a datum defect of up to seven (scale, three rotations, three
translations).  Relative control removes part of it.

The analysis: the *datum matrix* G (unknowns x 7) holds the infinitesimal
similarity applied to every unknown -- its blocks are the Jacobians, at
the identity, of the generated ``point_similarity``,
``exterior_orientation_similarity_increment`` (a photo's attitude
increment, at any attitude) and the similarity condition of every shape
kind (photolib.model.kinds, ``sphere_similarity``, ``circle_similarity``, ...) -- and J G, J the Jacobian of all observations and
constraints, says what each condition feels of each transformation.  The
rows of J G (each scaled by the size of its row of J) are stacked and
their singular values computed: a transformation t with J G t = 0 is
*free* (the control does not fix it), otherwise it is *fixed*.  An
observed condition is analysed at observations that satisfy it; a
constraint that is only satisfied approximately (at rough approximations)
lets a free transformation look slightly fixed, so the tolerance follows
the constraint misclosures, the analysis is repeated at every iteration
(the one reported is the analysis at the solution), and an analysis whose
free and fixed transformations are not clearly apart is not *decisive*.

The free transformations are then fixed knowingly:

* :class:`InnerConstraints` (free-network adjustment, the default):
  (G_sel B_free)^T dx = 0 on all or selected object points, B_free the
  basis of the free transformations;
* :class:`MinimalConstraints`: values the user holds (a point, some
  coordinates, a photo's exterior orientation, a base length: see
  :func:`hold_point`, :func:`hold_photo`, :func:`hold_distance`), checked
  before the first solve to fix every free transformation, and not only
  weakly (:data:`WEAK_HOLD`).

A defect that remains raises :class:`DatumError` naming the free
transformations.
"""
from dataclasses import dataclass, field

import numpy as np

from .. import conditions
from ..leastsquares.errors import AdjustmentError
from ..leastsquares.terms import GlobalRows, Unknown, evaluate_term
from ..generated import datum as _similarity
from ..model.kinds import KIND_TABLE
from ..model.transformations import TRANSFORMATIONS, in_words
from .calibration import describe_camera_defect

__all__ = ["DatumError", "DatumAnalysis", "datum_matrix", "analyse",
    "InnerConstraints", "MinimalConstraints", "Hold", "hold_point", "hold_photo", "hold_distance",
    "describe_singular", "hold_rows", "unfixed", "WEAK_HOLD"]

IDENTITY = np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
STRICT = 1e-6                    # singular value (scaled rows) below which a transformation is free
DECISIVE_GAP = 10.0              # fixed singular values this far above a loose tolerance: decisive


class DatumError(AdjustmentError):
    """A datum defect that cannot be fixed as asked; the message names the free transformations."""


# ----------------------------------------------------------------------------
# the datum matrix G


def centre_and_size(parameters):
    """Centroid X_r and size L (rms distance from it) of the points and camera stations."""
    pts = np.vstack([parameters.points, parameters.photos[:, 3:]])
    centre = pts.mean(axis=0) if len(pts) else np.zeros(3)
    size = float(np.sqrt(np.mean(np.sum((pts - centre) ** 2, axis=1)))) if len(pts) > 1 else 1.0
    return centre, max(size, 1e-12)


def datum_matrix(parameters, centre=None, size=None):
    """Blocks of G: {"photo": (P, 6, 7), "point": (M, 3, 7), "shape": (S, W, 7)}.

    Column order (s, omega, phi, kappa, Cx, Cy, Cz) of Eq. (1) about the
    centroid; the scale and rotation columns are divided by the size L of
    the network so that every column moves the network by about one unit.
    """
    if centre is None or size is None:
        centre, size = centre_and_size(parameters)
    columns = np.array([1 / size] * 4 + [1.0] * 3)
    G = {}
    _, J = _similarity.point_similarity(IDENTITY, parameters.points, np.zeros(3), centre)
    G["point"] = J["orientation"].reshape(-1, 3, 7) * columns
    # photos in the adjustment's unknowns (d_omega, d_phi, d_kappa, Xc, Yc, Zc) about their attitude R0
    increments = np.column_stack([np.zeros((len(parameters.photos), 3)), parameters.photos[:, 3:]])
    _, J = _similarity.exterior_orientation_similarity_increment(
        IDENTITY, increments, np.zeros(6), centre, parameters.rotations.reshape(-1, 9))
    G["photo"] = J["orientation"].reshape(-1, 6, 7) * columns
    shapes = np.zeros(parameters.shapes.shape + (7,))
    for kind in dict.fromkeys(parameters.shape_kinds):      # each kind's similarity condition, from its row
        rows = [i for i, k in enumerate(parameters.shape_kinds) if k == kind]
        shape = KIND_TABLE[kind].shape
        _, J = conditions.evaluate(shape.similarity, IDENTITY, parameters.shapes[rows, :shape.size],
                                   np.zeros(shape.size), centre)
        shapes[rows, :shape.size] = J["orientation"].reshape(-1, shape.size, 7)
    G["shape"] = shapes * columns
    G["camera"] = np.zeros(parameters.cameras.shape + (7,))   # a similarity leaves the interior orientation
    return G


def _single_rays(lin, G):
    """G with the points seen on one photo only, and in no relative control, slid along their rays.

    Such a point is tied to the network by its ray alone: control on it fixes
    what moves it across its ray, not along it (it follows the ray).  Its rows
    of G lose their component along the ray from its camera station, which
    collinearity, Eq. (26), does not feel.
    """
    P = lin.parameters
    photos = np.zeros(len(P.points), dtype=int)
    station = np.zeros(len(P.points), dtype=int)
    tied = np.zeros(len(P.points), dtype=bool)
    for lt in lin.terms:
        points = [u.index for u in lt.term.unknowns if u.kind == "point"]
        if lt.term.name in ("collinearity", "brown_collinearity"):
            np.add.at(photos, points[0], 1)
            station[points[0]] = next(u.index for u in lt.term.unknowns if u.kind == "photo")
        elif lt.term.name != "point_coordinates":
            for index in points:
                tied[index] = True
    lone = np.flatnonzero((photos == 1) & ~tied)
    if not len(lone):
        return G
    ray = P.points[lone] - P.photos[station[lone], 3:]
    ray /= np.maximum(np.linalg.norm(ray, axis=1, keepdims=True), 1e-300)
    point = G["point"].copy()
    point[lone] -= ray[:, :, None] * np.einsum("ni,nic->nc", ray, point[lone])[:, None, :]
    return {**G, "point": point}


def _block_G(G, unknown):
    c0, c1 = unknown.columns
    return G[unknown.kind][unknown.index, c0:c1]


def _term_JG(lt, G, size, jacobians=None):
    """(J G (N, r, 7), row norms of J (N, r)) of one linearized term; attitudes count as lengths / L.

    ``jacobians`` replaces the term's own J (one per Unknown) when given.
    """
    JG = 0.0
    norm2 = 0.0
    for u, J in zip(lt.term.unknowns, lt.J if jacobians is None else jacobians):
        JG = JG + J @ _block_G(G, u)
        if u.kind == "photo":
            angles = np.arange(u.columns[0], u.columns[1]) < 3
            Js = J * np.where(angles, 1.0 / size, 1.0)
        else:
            Js = J
        norm2 = norm2 + np.sum(Js ** 2, axis=2)
    return JG, np.sqrt(norm2)


# ----------------------------------------------------------------------------
# the analysis


@dataclass
class DatumAnalysis:
    """What the observations and constraints fix of the seven similarity transformations.

    ``singular_values`` (7,) of the scaled J G (ascending); ``free_basis``
    (7, d) an orthonormal basis of the free transformations (columns, in
    the order of :data:`TRANSFORMATIONS`); ``status`` per elementary
    transformation: "fixed", "free" or "partly free" (its share in the free
    space); ``free`` the free transformations described in words;
    ``tolerance`` the threshold used.
    """
    singular_values: np.ndarray
    vectors: np.ndarray
    tolerance: float
    misclosure: float
    centre: np.ndarray = None
    size: float = 1.0
    free_basis: np.ndarray = None
    status: dict = field(default_factory=dict)
    free: list = field(default_factory=list)

    def __post_init__(self):
        free = self.singular_values < self.tolerance
        self.free_basis = self.vectors[:, free]
        share = np.sum(self.free_basis ** 2, axis=1)
        self.status = {name: ("free" if s > 1 - 1e-6 else "fixed" if s < 1e-6 else f"partly free ({s:.2f})")
                       for name, s in zip(TRANSFORMATIONS, share)}
        self.free = in_words(self.free_basis, self.centre, self.size)[0]

    @property
    def defect(self):
        """Number of free transformations (the datum defect left by the control)."""
        return self.free_basis.shape[1]

    @property
    def fixed(self):
        return [n for n, s in self.status.items() if s == "fixed"]

    @property
    def decisive(self):
        """True when free and fixed are clearly apart: a strict tolerance, or a gap of DECISIVE_GAP.

        At a rough start (constraints far from satisfied) the tolerance is
        loose and a weakly fixed transformation may look free: not decisive.
        """
        fixed = self.singular_values[self.singular_values >= self.tolerance]
        if self.tolerance <= STRICT * (1 + 1e-9):
            return True
        return len(fixed) > 0 and fixed.min() >= DECISIVE_GAP * self.tolerance

    def summary(self):
        lines = [f"datum defect left by the control: {self.defect} of 7"]
        lines += [f"  {name:<20} {status}" for name, status in self.status.items()]
        if self.free:
            lines.append("  free: " + "; ".join(self.free))
        lines.append("  singular values: " + " ".join(f"{s:.2e}" for s in self.singular_values)
                     + f" (free below {self.tolerance:.1e})")
        return "\n".join(lines)


def analyse(lin, exclude=(), strict=STRICT):
    """Datum analysis (:class:`DatumAnalysis`) of a linearization.

    Terms whose ``kind`` is in ``exclude`` (the minimal constraints
    themselves) are left out, and so are terms whose J G vanishes to
    round-off (collinearity: its value is invariant).  An observed
    condition is evaluated at the observations that satisfy it at the
    current unknowns (the observations alone adjusted, :func:`_consistent`):
    an observed angle then feels no change of scale, as at the solution.
    The tolerance is ``strict`` or, where the constraints are not yet
    satisfied, ten times the root sum of squares of their scaled
    misclosures |F| / (|grad F| L), whichever is larger: a constraint whose
    *zero set* is invariant (a plane) but whose value is not feels a free
    transformation in proportion to its misclosure.  At the solution every
    F is zero and the tolerance is ``strict``.
    """
    P = lin.parameters
    centre, size = centre_and_size(P)
    G = _single_rays(lin, datum_matrix(P, centre, size))
    RtR = np.zeros((7, 7))
    misclosure2 = 0.0
    for t, lt in enumerate(lin.terms):
        if lt.term.kind in exclude or not lt.term.unknowns:
            continue
        JG, norm = _term_JG(lt, G, size)
        if np.abs(JG / np.where(norm > 0, norm, 1.0)[..., None]).max(initial=0.0) <= 1e-10:
            continue
        if lt.W is not None:
            JG, norm = _term_JG(lt, G, size, _consistent(lt, P, lin.residuals[t]))
        safe = np.where(norm > 0, norm, 1.0)
        flat = (JG / safe[..., None]).reshape(-1, 7)
        RtR += flat.T @ flat
        if lt.W is None:
            misclosure2 += float(np.sum((lt.F / safe / size) ** 2))
    eigenvalues, vectors = np.linalg.eigh(RtR)
    singular = np.sqrt(np.maximum(eigenvalues, 0.0))
    tolerance = max(strict, 10.0 * np.sqrt(misclosure2))
    return DatumAnalysis(singular, vectors, tolerance, float(np.sqrt(misclosure2)), centre, size)


def _consistent(lt, parameters, residual, iterations=4):
    """Jacobians of an observed term's unknowns at observations l that satisfy F(x, l) = 0.

    The observations alone are adjusted (x held): v = -Q A^T (A Q A^T)^-1 (F - A v),
    repeated; where that fails (a degenerate condition) the term's own Jacobians are kept.
    """
    v = np.zeros_like(lt.Q) if residual is None else np.array(residual, dtype=float)
    with np.errstate(all="ignore"):
        for _ in range(iterations):
            F, Ju, Jl = evaluate_term(lt.term, parameters, v)
            A = np.concatenate(Jl, axis=2)
            AQA = (A * lt.Q[:, None, :]) @ np.swapaxes(A, 1, 2)
            w = F - (A @ v[..., None])[..., 0]
            try:
                k = np.linalg.solve(AQA, w[..., None])[..., 0]
            except np.linalg.LinAlgError:
                return lt.J
            v = -lt.Q * (np.swapaxes(A, 1, 2) @ k[..., None])[..., 0]
        F, Ju, _ = evaluate_term(lt.term, parameters, v)
    if not (np.all(np.isfinite(F)) and all(np.all(np.isfinite(J)) for J in Ju)):
        return lt.J
    return Ju


# ----------------------------------------------------------------------------
# fixing the datum


class InnerConstraints:
    """Free-network datum: (G_sel B_free)^T dx = 0 on all or selected object points.

    ``points`` None: every object point; otherwise the points to use (ids for
    :meth:`photolib.simultaneous.bundle.Bundle.adjust`, indices for the engine).
    After the adjustment ``analyses`` holds the analysis of every iteration.

    The rows are relative, G_sel^T dx = 0 with G at the current
    approximations, and they stay consistent across iterations: the number
    of free transformations is taken from the last *decisive* analysis
    (:attr:`DatumAnalysis.decisive`).  An analysis that is not decisive (a
    damped step leaves the constraints far from satisfied, the tolerance
    loose) would let a weakly fixed transformation -- the scale given by an
    observed radius -- look free, and holding it then, and releasing it at
    the next iteration, makes the adjustment alternate without converging;
    such an iteration constrains the same number of directions, the weakest
    of its own analysis.
    """
    method = "inner constraints"

    def __init__(self, points=None):
        self.points = None if points is None else list(points)
        self.analyses = []
        self.defect = None                # of the last decisive analysis

    def rows(self, lin, iteration):
        analysis = analyse(lin)
        self.analyses.append(analysis)
        if analysis.decisive or self.defect is None:
            self.defect = analysis.defect
        if self.defect == 0:
            return []
        basis = analysis.vectors[:, :self.defect]           # the weakest directions (ascending)
        points = None if self.points is None else np.asarray(self.points, dtype=int)
        return _inner_rows(lin, basis, "inner constraints", points)


@dataclass
class Hold:
    """A minimal datum constraint: hold an unknown at its approximate value.

    what: "point" (coordinates a subset of "XYZ"), "photo" (parameters: a
    subset of ("omega", "phi", "kappa", "Xc", "Yc", "Zc")) or "distance"
    between two ids (points or photos) at its approximate length.
    """
    what: str
    ids: tuple
    parts: tuple = ()

    @property
    def label(self):
        parts = f" {''.join(self.parts) if self.what == 'point' else ','.join(self.parts)}" if self.parts else ""
        return f"hold {self.what} {', '.join(map(str, self.ids))}{parts}"


def hold_point(point_id, coordinates="XYZ"):
    """Hold an object point's coordinates (all, or e.g. "Z") at their approximate values."""
    coordinates = tuple(coordinates)
    if not coordinates or any(c not in "XYZ" for c in coordinates):
        raise ValueError(f"hold_point {point_id!r}: coordinates must be letters of 'XYZ', got {coordinates}")
    return Hold("point", (point_id,), coordinates)


PHOTO_PARTS = ("omega", "phi", "kappa", "Xc", "Yc", "Zc")


def hold_photo(photo_id, parameters=PHOTO_PARTS):
    """Hold a photo's exterior orientation (or some of its parameters) at the approximations."""
    parameters = tuple(parameters)
    if not parameters or any(p not in PHOTO_PARTS for p in parameters):
        raise ValueError(f"hold_photo {photo_id!r}: parameters must be among {PHOTO_PARTS}")
    return Hold("photo", (photo_id,), parameters)


def hold_distance(first_id, second_id):
    """Hold the distance between two points or camera stations (e.g. the base) at its approximation."""
    return Hold("distance", (first_id, second_id))


class MinimalConstraints:
    """Datum fixed by the user's holds (exact terms of kind "minimal constraint").

    At every iteration the relative control is analysed without the holds
    (:func:`analyse`), and the holds must fix every free transformation:
    each direction t of the free space must move the held values, |H t| of
    at least :data:`WEAK_HOLD` (H the holds' rows of J G, scaled like the
    analysis; t moves the network by one rms unit).  A direction the holds
    do not fix, or fix more weakly (P6 X held with P1 -> P6 along X: the
    rotation about Z through P1 moves P6 across X, not along it), raises
    :class:`DatumError` naming it -- before the system is solved, as soon
    as the analysis is decisive (:attr:`DatumAnalysis.decisive`).  While it
    is not (constraints far from satisfied at a rough start, where Bundle
    .adjust first runs an approach), such directions get provisional inner
    constraints and the check is repeated (``provisional``).  Holds beyond
    the defect act as absolute control (reported as ``surplus``).
    """
    method = "minimal constraints"
    KIND = "minimal constraint"

    def __init__(self, holds):
        self.holds = list(holds)
        self.analyses = []
        self.surplus = 0
        self.provisional = False
        self.left = ""

    def rows(self, lin, iteration):
        analysis = analyse(lin, exclude=(self.KIND,))
        self.analyses.append(analysis)
        H = hold_rows(lin, self.KIND)
        self.surplus = len(H) - analysis.defect
        self.provisional = False
        if not analysis.defect:
            return []
        left, response = unfixed(H, analysis.free_basis)
        if not left.shape[1]:
            return []
        if not analysis.decisive:
            self.provisional = True
            self.left = self.message(left, response, analysis)
            return _inner_rows(lin, left, "provisional inner constraints")
        raise DatumError(self.message(left, response, analysis))

    @staticmethod
    def message(left, response, analysis):
        """Words for the free transformations the holds leave (and how weakly they fix them)."""
        words = "; ".join(in_words(left, analysis.centre, analysis.size)[0])
        weak = response[response > 1e-9]
        how = (f" (the holds fix it only weakly: they move by {weak.min():.1e} of the network's displacement, "
               f"less than {WEAK_HOLD}; hold a value that this transformation moves across, not along)"
               if len(weak) else "")
        return (f"the minimal constraints leave the datum free: {words}{how} (the control leaves "
                f"{analysis.defect} free: {'; '.join(analysis.free)})")


WEAK_HOLD = 0.02    # smallest displacement of the held values by a free transformation of one network unit


def hold_rows(lin, kind=MinimalConstraints.KIND):
    """Rows of J G (n, 7) of the holds, each scaled by the size of its row of J (as in :func:`analyse`)."""
    centre, size = centre_and_size(lin.parameters)
    G = _single_rays(lin, datum_matrix(lin.parameters, centre, size))
    rows = []
    for lt in lin.terms:
        if lt.term.kind == kind:
            JG, norm = _term_JG(lt, G, size)
            rows.append((JG / np.where(norm > 0, norm, 1.0)[..., None]).reshape(-1, 7))
    return np.vstack(rows) if rows else np.zeros((0, 7))


def unfixed(H, basis):
    """(directions (7, m) of span(basis) that H moves by less than WEAK_HOLD, their responses (m,)).

    Singular value decomposition of H B: right singular vectors with a
    singular value below the threshold, and those beyond the rank of H.
    """
    d = basis.shape[1]
    if not len(H):
        return basis, np.zeros(d)
    _, s, vt = np.linalg.svd(H @ basis)
    response = np.zeros(d)
    response[:len(s)] = s
    weak = response < WEAK_HOLD
    return basis @ vt[weak].T, response[weak]


def _inner_rows(lin, basis, label, points=None):
    """GlobalRows (G_sel basis)^T dx = 0 on the selected points (all by default)."""
    P = lin.parameters
    sel = np.arange(len(P.points)) if points is None else points
    centre, size = centre_and_size(P)
    GB = datum_matrix(P, centre, size)["point"][sel] @ basis
    check = np.einsum("nid,nie->de", GB, GB)
    s = np.linalg.svd(check, compute_uv=False)
    if s[-1] < 1e-10 * max(s[0], 1e-300):
        free = "; ".join(in_words(basis, centre, size)[0])
        raise DatumError(f"the {len(sel)} points selected for the inner constraints cannot fix the free "
                         f"transformations ({free}): select at least three points that are not on one line")
    norm = np.sqrt(np.trace(check) / basis.shape[1])
    return [GlobalRows(basis.shape[1], [(Unknown("point", sel), np.swapaxes(GB, 1, 2) / norm)], label=label)]


def describe_singular(solution):
    """Words for the null space of a singular reduced system (used in its error message).

    Judged on the unit-free reduced matrix D S D of photolib.leastsquares.reduction (D =
    ``solution.scale``): its weakest direction lies in the multipliers when
    constraint rows on the photos depend on each other (a
    ConstraintConflictError naming them is returned), in one photo when that
    photo is not determined, in a similarity when the datum is not fixed.
    """
    L, P = solution.L, solution.lin.parameters
    scale = solution.scale
    w, V = np.linalg.eigh(solution.S * scale[:, None] * scale[None, :])
    unit_free = V[:, np.argmin(np.abs(w))]
    n_y = 6 * L.n_photos
    if np.sum(unit_free[6 * L.n_slots:] ** 2) > 0.5:          # the multipliers, after photos and cameras
        return solution.global_conflict(unit_free)
    camera = describe_camera_defect(solution, unit_free)
    if camera is not None:
        return camera
    weakest = unit_free * scale
    photo_part = weakest[:n_y].reshape(-1, 6)
    share = np.sum(unit_free[:n_y].reshape(-1, 6) ** 2, axis=1)
    if share.sum() > 0 and share.max() > 0.9 * share.sum():
        photo = int(np.argmax(share))
        return (f"photo {P.name('photo', photo)!r} is not determined: it observes too few points, or "
                "points on one line, for its six exterior-orientation parameters")
    centre, size = centre_and_size(P)
    Gp = datum_matrix(P, centre, size)["photo"].reshape(-1, 7)
    if len(Gp) and np.linalg.norm(photo_part) > 0:
        coef, *_ = np.linalg.lstsq(Gp, photo_part.reshape(-1), rcond=None)
        fit = np.linalg.norm(Gp @ coef - photo_part.reshape(-1)) / np.linalg.norm(photo_part)
        if fit < 1e-3:
            return ("the datum is not fixed: the reduced normal equations are singular along "
                    + "; ".join(in_words(coef[:, None] / np.linalg.norm(coef), centre, size)[0]))
    involved = [P.name("photo", k) for k in np.flatnonzero(share > 0.05 * share.max())] if share.max() > 0 else []
    return ("the reduced normal equations are singular (condition "
            f"{solution.condition:.1e}); the weak direction involves photos {', '.join(map(repr, involved))}")
