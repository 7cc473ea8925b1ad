"""Terms of the adjustment: the unknowns, batches of condition instances and their linearization.

A :class:`Term` holds the instances of one generated condition of the
catalogue, F(x, l) = 0, with one argument per block: an :class:`Unknown`
(rows of the photos, points or shapes in :class:`Parameters`), an
:class:`Observed` block (observations with standard deviations, or exact
values) or a :class:`Fixed` constant.  :func:`linearize` evaluates every
term at the current approximations and adjusted observations: F, the
Jacobians B of the unknowns and, for observed terms, A = dF/dl, the
cofactors Q and the weights W = (A Q A^T)^-1 of the combined
(Gauss-Helmert) model of photolib.leastsquares.iterate.
"""
from dataclasses import dataclass, field

import numpy as np

from .. import conditions
from ..model.rotation import apply_rotation_increment, opk_from_matrix, rotation_opk
from .errors import (AdjustmentError, ConstraintConflictError, ConvergenceError, DivergenceError, InputError,
                     SingularSystemError)

__all__ = ["SIZES", "GLOBAL_KINDS", "SHAPE_UNITS", "Unknown", "Observed", "Fixed", "Term", "Parameters", "GlobalRows", "Linearization",
    "matvec", "evaluate_term", "linearize", "residual_update", "weighted_square_sum", "zero_residuals"]

SIZES = {"photo": 6, "point": 3, "shape": 4,     # shape: the least width of Parameters.shapes
         "camera": 8}                             # f, x0, y0, k1, k2, k3, p1, p2 (Brown, photo units)
#: the kinds of unknowns kept in the reduced normal equations (photolib.leastsquares.reduction)
GLOBAL_KINDS = ("photo", "camera")
#: units of shape parameters (photolib.leastsquares.iterate scales their corrections by them)
SHAPE_UNITS = ("length", "length^2", "1")


# ----------------------------------------------------------------------------
# terms: batches of condition instances


@dataclass
class Unknown:
    """A parameter block of a term: rows ``index`` of the photos, points, shapes or cameras.

    ``columns`` (start, stop) selects part of a photo's exterior orientation:
    (0, 6) all of (omega, phi, kappa, Xc, Yc, Zc), (3, 6) the camera station;
    of shapes, their parameters (0, size) (:meth:`Parameters.block`).
    """
    kind: str
    index: np.ndarray
    columns: tuple = None

    def __post_init__(self):
        if self.kind not in SIZES:
            raise ValueError(f"Unknown: kind must be one of {tuple(SIZES)}, got {self.kind!r}")
        self.index = np.asarray(self.index, dtype=int).reshape(-1)
        if self.columns is None:
            self.columns = (0, SIZES[self.kind])

    @property
    def size(self):
        return self.columns[1] - self.columns[0]


@dataclass
class Observed:
    """Observed values of a block, (N,) or (N, k), with standard deviations.

    ``sigma`` None: the value is exact and the condition is a constraint.
    ``components`` (indices into the k values of an instance) names the
    components that are observations when only some are (the known
    coordinates of a partial control point); the others are constants
    that the rows the term keeps do not use.  None: all k.
    """
    values: np.ndarray
    sigma: object = None
    components: tuple = None

    def __post_init__(self):
        self.values = np.asarray(self.values, dtype=float)
        if self.sigma is not None:
            self.sigma = np.broadcast_to(np.asarray(self.sigma, dtype=float), self.values.shape).copy()
        if self.components is not None:
            self.components = tuple(int(c) for c in self.components)

    def columns(self, n):
        """Indices of the observed components among the k values of each of the n instances."""
        if self.components is not None:
            return np.asarray(self.components, dtype=int)
        return np.arange(self.values.size // n if n else 0)

    def observed_sigma(self, n):
        """Standard deviations (n, number of observed components)."""
        return self.sigma.reshape(n, -1)[:, self.columns(n)]

    def observed_values(self, n):
        """Observed values (n, number of observed components)."""
        return self.values.reshape(n, -1)[:, self.columns(n)]


@dataclass
class Fixed:
    """A constant block (for example the interior orientation of Eq. (26))."""
    values: np.ndarray

    def __post_init__(self):
        self.values = np.asarray(self.values, dtype=float)


@dataclass
class Term:
    """Instances of one generated condition, evaluated together.

    ``arguments`` holds one :class:`Unknown`, :class:`Observed` or
    :class:`Fixed` per block of the condition, in the order of its spec;
    ``labels`` one label per instance (the control item's name, or
    ``"photo P1, point 7"``); ``rows`` keeps only these rows of F (partial
    control points); ``kind`` says what it is in words.
    """
    name: str
    arguments: list
    labels: list
    kind: str = ""
    rows: tuple = None

    def __post_init__(self):
        spec = conditions.spec(self.name)
        if len(self.arguments) != len(spec["blocks"]):
            raise ValueError(f"term {self.name}: {len(self.arguments)} arguments for {len(spec['blocks'])} blocks")
        self.labels = list(self.labels)
        for arg, (block, role, size) in zip(self.arguments, spec["blocks"]):
            expected = {"observation": Observed, "constant": Fixed}.get(role, Unknown)
            if not isinstance(arg, expected):
                raise ValueError(f"term {self.name}: block {block} ({role}) needs {expected.__name__}")
            if isinstance(arg, Unknown) and arg.size != size:
                raise ValueError(f"term {self.name}: block {block} has size {size}, unknown gives {arg.size}")
            if isinstance(arg, Observed):
                self._check_observed(block, arg)
            if isinstance(arg, Fixed):
                arg.values = np.broadcast_to(arg.values, (self.n,) + ((size,) if size > 1 else ())).copy()
        if self.rows is not None:
            self.rows = tuple(int(r) for r in self.rows)

    def _check_observed(self, block, arg):
        bad = ~np.isfinite(arg.values)
        if bad.any():
            raise InputError(f"{self.kind or self.name} {self._label_of(bad)}: observed {block} is not finite")
        if arg.sigma is not None and self.n:
            bad = ~(np.isfinite(arg.observed_sigma(self.n)) & (arg.observed_sigma(self.n) > 0))
            if bad.any():
                raise InputError(f"{self.kind or self.name} {self._label_of(bad)}: standard deviation of "
                                 f"{block} must be positive and finite")

    def _label_of(self, bad):
        rows = np.flatnonzero(bad.reshape(len(bad), -1).any(axis=1)) if bad.ndim else [0]
        return repr(self.labels[int(rows[0])]) if len(self.labels) else ""

    @property
    def n(self):
        return len(self.labels)

    @property
    def unknowns(self):
        return [a for a in self.arguments if isinstance(a, Unknown)]

    @property
    def observed(self):
        return [a for a in self.arguments if isinstance(a, Observed)]

    @property
    def observed_size(self):
        """Observed components per instance (the width of the term's residuals)."""
        return sum(len(a.columns(self.n)) for a in self.observed if a.sigma is not None)

    @property
    def exact(self):
        """True when no observation carries a standard deviation: a constraint."""
        return all(a.sigma is None for a in self.observed)

    def subset(self, mask):
        """The term restricted to the instances where ``mask`` is true."""
        mask = np.asarray(mask, dtype=bool)

        def cut(a):
            if isinstance(a, Unknown):
                return Unknown(a.kind, a.index[mask], a.columns)
            if isinstance(a, Observed):
                return Observed(a.values[mask], None if a.sigma is None else a.sigma[mask], a.components)
            return Fixed(a.values[mask])
        return Term(self.name, [cut(a) for a in self.arguments],
                    [l for l, m in zip(self.labels, mask) if m], self.kind, self.rows)


@dataclass
class Parameters:
    """Current values of the unknowns with their ids (used in messages and results).

    A photo's attitude is carried as its rotation matrix ``rotations[k]``
    (R = R_kappa R_phi R_omega of ``photos[k, :3]`` when not given); the
    adjustment corrects it by the local increment R <- R(dtheta) R0
    (:meth:`apply_corrections`), so the photo unknowns are (d_omega, d_phi,
    d_kappa, Xc, Yc, Zc) at every attitude, and ``photos[:, :3]`` follow as
    omega, phi, kappa of R (the output form).

    Shape s has ``len(shape_units[s])`` parameters, in the first columns of
    ``shapes[s]`` (zeros after: the array is as wide as the largest shape,
    at least 4, :meth:`stack_shapes`); ``shape_units[s]`` gives the unit of
    each (SHAPE_UNITS), which scales its corrections.  ``shape_kinds`` names
    what each shape is for the caller; the kernel does not read it.

    ``cameras`` (C, 8): the Brown parameters (f, x0, y0, k1, k2, k3, p1, p2)
    of the cameras under self-calibration, shared by their photos; their
    known parameters are held by exact ``observed_camera`` terms.
    """
    photos: np.ndarray            # (P, 6) omega, phi, kappa, Xc, Yc, Zc
    points: np.ndarray            # (M, 3)
    shapes: np.ndarray            # (S, W) the parameters of each shape, zeros after its last
    photo_ids: list = field(default_factory=list)
    point_ids: list = field(default_factory=list)
    shape_ids: list = field(default_factory=list)
    shape_kinds: list = field(default_factory=list)   # the control kind of each shape (photolib.model.kinds)
    rotations: np.ndarray = None  # (P, 3, 3) attitudes R; None: from the angles of ``photos``
    shape_units: list = None      # per shape, the unit of each parameter; None: W lengths
    cameras: np.ndarray = None    # (C, 8) Brown parameters of the calibrated cameras; None: none
    camera_ids: list = field(default_factory=list)

    def __post_init__(self):
        self.photos = np.asarray(self.photos, dtype=float).reshape(-1, 6)
        if self.rotations is None:
            self.rotations = np.array([rotation_opk(*e[:3]) for e in self.photos]).reshape(-1, 3, 3)
        self.rotations = np.asarray(self.rotations, dtype=float).reshape(-1, 3, 3).copy()
        if len(self.rotations) != len(self.photos):
            raise ValueError(f"Parameters: {len(self.rotations)} attitudes for {len(self.photos)} photos")
        self.points = np.asarray(self.points, dtype=float).reshape(-1, 3)
        self.cameras = np.asarray(np.zeros((0, 8)) if self.cameras is None else self.cameras,
                                  dtype=float).reshape(-1, 8).copy()
        shapes = np.asarray(self.shapes, dtype=float)
        self.shapes = shapes.reshape(-1, shapes.shape[1] if shapes.ndim == 2 else SIZES["shape"])
        self._check_shape_units()
        for kind in SIZES:
            ids = getattr(self, f"{kind}_ids")
            if len(ids) != len(self.array(kind)):
                setattr(self, f"{kind}_ids", list(range(len(self.array(kind)))))
            bad = ~np.isfinite(self.array(kind)).all(axis=1)
            if bad.any():
                raise InputError(f"approximate value of {kind} {getattr(self, f'{kind}_ids')[np.flatnonzero(bad)[0]]!r}"
                                 " is not finite")

    def _check_shape_units(self):
        width = self.shapes.shape[1]
        if self.shape_units is None:
            self.shape_units = [("length",) * width] * len(self.shapes)
        self.shape_units = [tuple(u) for u in self.shape_units]
        if len(self.shape_units) != len(self.shapes):
            raise ValueError(f"Parameters: {len(self.shape_units)} shape units for {len(self.shapes)} shapes")
        for units in self.shape_units:
            if len(units) > width or not set(units) <= set(SHAPE_UNITS):
                raise ValueError(f"Parameters: shape units {units} (at most {width} of {SHAPE_UNITS})")

    @staticmethod
    def stack_shapes(vectors):
        """The (S, W) array of shape parameter vectors of any lengths, zeros after each (W >= 4)."""
        vectors = [np.asarray(v, dtype=float).reshape(-1) for v in vectors]
        out = np.zeros((len(vectors), max([SIZES["shape"]] + [len(v) for v in vectors])))
        for s, v in enumerate(vectors):
            out[s, :len(v)] = v
        return out

    @property
    def shape_sizes(self):
        """The number of parameters of each shape (S,)."""
        return np.array([len(u) for u in self.shape_units], dtype=int)

    def block(self, kind, index):
        """The Unknown of all parameters of the photos, points or shapes ``index`` (shapes of one size)."""
        index = np.asarray(index, dtype=int).reshape(-1)
        if kind != "shape":
            return Unknown(kind, index)
        sizes = set(self.shape_sizes[index].tolist())
        if len(sizes) > 1:
            raise ValueError(f"Parameters.block: shapes of different sizes {sorted(sizes)}")
        return Unknown("shape", index, (0, sizes.pop() if sizes else SIZES["shape"]))

    def array(self, kind):
        return {"photo": self.photos, "point": self.points, "shape": self.shapes, "camera": self.cameras}[kind]

    def values(self, unknown):
        c0, c1 = unknown.columns
        return self.array(unknown.kind)[unknown.index, c0:c1]

    def copy(self):
        return Parameters(self.photos.copy(), self.points.copy(), self.shapes.copy(),
                          list(self.photo_ids), list(self.point_ids), list(self.shape_ids),
                          list(self.shape_kinds), self.rotations.copy(), list(self.shape_units),
                          self.cameras.copy(), list(self.camera_ids))

    def apply_corrections(self, photos, points, shapes, cameras=None):
        """Add the corrections; a photo's attitude by R <- R(dtheta) R0, dtheta = photos[:, :3]."""
        photos = np.asarray(photos, dtype=float).reshape(self.photos.shape)
        self.rotations = apply_rotation_increment(self.rotations, photos[:, :3])
        self.photos[:, 3:] += photos[:, 3:]
        self.photos[:, :3] = [opk_from_matrix(R) for R in self.rotations] if len(self.photos) else 0.0
        self.points += points
        self.shapes += shapes
        if cameras is not None:
            self.cameras += cameras

    def name(self, kind, index):
        return getattr(self, f"{kind}_ids")[int(index)]

    @property
    def n_unknowns(self):
        return self.photos.size + self.points.size + int(self.shape_sizes.sum()) + self.cameras.size


# ----------------------------------------------------------------------------
# linearization


@dataclass
class GlobalRows:
    """Extra global constraint rows C dx = rhs given on unknown blocks (datum constraints).

    ``blocks`` is a list of (Unknown, coefficients (N, n_rows, size)): instance
    i of the Unknown contributes coefficients[i] to all ``n_rows`` rows.
    """
    n_rows: int
    blocks: list
    rhs: np.ndarray = None
    label: str = "datum"


@dataclass
class _Linear:
    """One term linearized: F (N, r), J {block: (N, r, size)}, and for observed terms A, Q, W, w."""
    term: object
    F: np.ndarray
    J: list                       # per Unknown, in term.unknowns order
    A: np.ndarray = None          # (N, r, n_l)
    Q: np.ndarray = None          # (N, n_l) variances
    W: np.ndarray = None          # (N, r, r)
    w: np.ndarray = None          # (N, r)


@dataclass
class Linearization:
    parameters: Parameters
    layout: object                # photolib.leastsquares.layout.Layout
    terms: list                   # _Linear per layout term
    residuals: list               # per layout term: (N, n_l) or None


def matvec(M, v):
    """Batched matrix-vector products M (N, a, b) v (N, b) -> (N, a)."""
    return (M @ v[..., None])[..., 0]


def evaluate_term(term, parameters, residual=None):
    """(F (N, r), [J of each Unknown (N, r, size)], [J of each observed block]) at l_obs + v.

    ``residual`` (N, observed components) or None; the Jacobians of the
    observed blocks have one column per observed component.
    """
    spec = conditions.spec(term.name)
    name, attitude = _attitude_form(term)
    args, observed, unknown_names = [], [], []
    offset = 0
    for arg, (block, role, size) in zip(term.arguments, spec["blocks"]):
        if isinstance(arg, Unknown):
            values = parameters.values(arg)
            if arg is attitude:                      # the increment dtheta is zero at the current attitude
                values = np.column_stack([np.zeros((len(values), 3)), values[:, 3:]])
            args.append(values if size > 1 else values[:, 0])
            unknown_names.append(block)
        elif isinstance(arg, Observed):
            values = arg.values.reshape(term.n, -1)
            if arg.sigma is not None:
                columns = arg.columns(term.n)
                if residual is not None:
                    values = values.copy()
                    values[:, columns] += residual[:, offset:offset + len(columns)]
                offset += len(columns)
                observed.append((block, columns))
            args.append(values if size > 1 else values[:, 0])
        elif not (attitude is not None and block == "attitude"):   # the attitude R0 is the current one
            args.append(arg.values)
    if attitude is not None:
        args.append(parameters.rotations[attitude.index].reshape(-1, 9))
    F, J = conditions.evaluate(name, *args)
    F = F.reshape(term.n, -1)
    if term.rows is not None:
        F = F[:, list(term.rows)]
        J = {k: v[:, list(term.rows)] for k, v in J.items()}
    Ju = [J[b].reshape(term.n, F.shape[1], -1) for b in unknown_names]
    return F, Ju, [J[b].reshape(term.n, F.shape[1], -1)[:, :, columns] for b, columns in observed]


def _attitude_form(term):
    """(name of the generated function, the photo Unknown whose attitude it takes or None).

    A condition on a photo's full exterior orientation is evaluated in its
    increment form (conditions.INCREMENT_FORMS) at the photo's current
    attitude, so that its Jacobian is taken with respect to dtheta; an
    exact hold of all three angles in the form of the attitude as a whole
    (conditions.ATTITUDE_HOLD_FORMS: regular also at gimbal lock).
    """
    photo = [u for u in term.unknowns if u.kind == "photo" and u.columns[0] < 3]
    if photo and ("attitude", "constant", 9) in conditions.spec(term.name)["blocks"]:
        return term.name, photo[0]                       # an increment form itself (brown_collinearity)
    if not photo or term.name not in conditions.INCREMENT_FORMS:
        if photo:
            raise ValueError(f"term {term.name}: no increment form for a photo's attitude")
        return term.name, None
    whole = term.rows is None or {0, 1, 2} <= set(term.rows)
    if term.exact and whole and term.name in conditions.ATTITUDE_HOLD_FORMS:
        return conditions.ATTITUDE_HOLD_FORMS[term.name], photo[0]
    return conditions.INCREMENT_FORMS[term.name], photo[0]


def zero_residuals(terms):
    """Residuals v = 0 of every term (None for the exact ones): the start of the iterations."""
    return [None if t.exact else np.zeros((t.n, t.observed_size)) for t in terms]


def linearize(parameters, layout, residuals):
    """Linearize every term of the layout at ``parameters`` (and the current residuals)."""
    out = []
    for term, v in zip(layout.terms, residuals):
        with np.errstate(all="ignore"):                   # non-finite values are reported below
            F, Ju, Jl = evaluate_term(term, parameters, v)
        if not np.all(np.isfinite(F)) or not all(np.all(np.isfinite(j)) for j in Ju):
            bad = np.flatnonzero(~np.isfinite(F).all(axis=1))
            which = term.labels[bad[0]] if len(bad) else term.labels[0]
            raise DivergenceError(f"{term.kind or term.name} {which!r}: the condition is not finite at the "
                                  "current approximations (diverged, or a degenerate geometry)")
        lin = _Linear(term, F, Ju)
        if not term.exact:
            A = np.concatenate(Jl, axis=2)
            Q = np.concatenate([a.observed_sigma(term.n) for a in term.observed if a.sigma is not None],
                               axis=1) ** 2
            AQA = (A * Q[:, None, :]) @ np.swapaxes(A, 1, 2)
            singular = _insensitive(AQA)
            if singular.any():
                raise SingularSystemError(f"{term.kind or term.name} {term.labels[np.flatnonzero(singular)[0]]!r}: "
                                          "the condition does not depend on its observation here "
                                          "(dF/dl = 0, e.g. an angle of 0 or pi)")
            lin.A, lin.Q, lin.W = A, Q, _inverse(AQA)
            lin.w = F - matvec(A, v) if v is not None else F
        out.append(lin)
    return Linearization(parameters, layout, out, residuals)


def _inverse(M):
    """Inverses of a stack of r x r matrices; 1 x 1 and 2 x 2 (photo coordinates) in closed form."""
    r = M.shape[-1]
    if r == 1:
        return 1.0 / M
    if r == 2:
        out = np.empty_like(M)
        out[:, 0, 0], out[:, 1, 1] = M[:, 1, 1], M[:, 0, 0]
        out[:, 0, 1], out[:, 1, 0] = -M[:, 0, 1], -M[:, 1, 0]
        return out / _determinant(M)[:, None, None]
    return np.linalg.inv(M)


def _determinant(M):
    """Determinants of a stack of r x r matrices; 1 x 1 and 2 x 2 in closed form."""
    r = M.shape[-1]
    if r == 1:
        return M[:, 0, 0]
    if r == 2:
        return M[:, 0, 0] * M[:, 1, 1] - M[:, 0, 1] * M[:, 1, 0]
    return np.linalg.det(M)


def _insensitive(AQA):
    """Instances whose A Q A^T is singular, judged unit-free: a zero diagonal (dF/dl = 0), or rows
    dependent in the correlation form D A Q A^T D, D = diag(A Q A^T)^(-1/2)."""
    d = np.diagonal(AQA, axis1=1, axis2=2)
    positive = np.all(d > 0, axis=1)
    scale = 1.0 / np.sqrt(np.where(d > 0, d, 1.0))
    correlation = AQA * scale[:, :, None] * scale[:, None, :]
    return ~positive | (np.abs(_determinant(correlation)) <= 1e-12)


def residual_update(lin, solution):
    """New residuals v = -Q A^T W (B dx + w) of every observed term."""
    out = []
    for lt in lin.terms:
        if lt.W is None:
            out.append(None)
            continue
        Bdx = lt.w.copy()
        step = getattr(solution, "step", 1.0)
        for u, J in zip(lt.term.unknowns, lt.J):
            Bdx += step * matvec(J, solution.correction(u))
        k = matvec(lt.W, Bdx)
        out.append(-lt.Q * matvec(np.swapaxes(lt.A, 1, 2), k))
    return out


def weighted_square_sum(lin, residuals):
    return float(sum(np.sum(v ** 2 / lt.Q) for lt, v in zip(lin.terms, residuals) if v is not None))
