"""The least-squares engine of the simultaneous system (bundle adjustment).

Model
-----
Every condition of the catalogue enters as a batch of instances, a
:class:`Term`, of F(x, l) = 0 in the unknowns x (exterior orientations of
the photos, object points, shape parameters) and, for observed conditions,
observations l with standard deviations.  Linearized at the approximations
x0 and the current adjusted observations l0 = l_obs + v0 (the combined or
Gauss-Helmert case)::

    A v + B dx + w = 0,        w = F(x0, l0) - A v0.

Photo coordinates, Eq. (26), have A = I, so w = F(x0, l_obs) and the
familiar v + B dx = -F0; observed distances, Eq. (27)-(32), and angles,
Eq. (47)-(49), sit inside nonlinear conditions and have A = dF/dl.  The
same code handles all of them.  Constraints without observational error,
Eq. (33)-(54) (planes, lines, spheres, circles), are C dx + F = 0,
enforced exactly with Lagrange multipliers k: the bordered normal
equations of the paper's appendix (its Reference 4)::

    [ N  C^T ] [dx]   [ -B^T W w ]
    [ C   0  ] [ k ] = [ -F       ],     N = B^T W B,   W = (A Q A^T)^-1.

Structure for scale
-------------------
Unknowns are ordered in *groups* of object points -- a single point, or
the points tied together by relative control, with their shape parameters
and the multipliers of their constraints -- then the photo parameters y
and the *global* multipliers (constraints on camera stations, datum
constraints).  Each group block M_g is eliminated (the classical
photogrammetric reduction), leaving the reduced normal equations for the
photos::

    S = [N_yy  C_y^T; C_y  0] - sum_g K_g^T M_g^-1 K_g,

K_g the coupling of group g with the photos that observe it and with the
global constraints.  Groups of equal size that couple to the same number of
photos are eliminated together with batched numpy linear algebra, so an
iteration costs O(number of points) plus one dense solve of order
6 x photos.  :func:`solve_dense` solves the whole bordered system at once,
as a reference for tiny problems and tests.
"""
from dataclasses import dataclass, field

import numpy as np

from . import conditions

__all__ = [
    "AdjustmentError", "InputError", "SingularSystemError", "ConstraintConflictError",
    "ConvergenceError", "DivergenceError",
    "Unknown", "Observed", "Fixed", "Term", "Parameters", "Layout", "Linearization",
    "GlobalRows", "ReducedSolution", "DenseSolution", "linearize", "solve_reduced",
    "solve_dense", "iterate", "IterationResult",
]

SIZES = {"photo": 6, "point": 3, "shape": 4}
CONDITION_LIMIT = 1e12          # equilibrated condition number treated as singular


class AdjustmentError(ValueError):
    """The adjustment cannot go on; the message names the item and what is wrong."""


class InputError(AdjustmentError):
    """Bad input: NaN, a non-positive standard deviation, an unobserved point, ..."""


class SingularSystemError(AdjustmentError):
    """A group of points or the reduced normal equations are singular."""


class ConstraintConflictError(SingularSystemError):
    """Constraints that are redundant or contradict each other (rank-deficient C)."""


class ConvergenceError(AdjustmentError):
    """No convergence within the iteration limit; ``history`` holds the iterations."""

    def __init__(self, message, history=()):
        super().__init__(message)
        self.history = list(history)


class DivergenceError(ConvergenceError):
    """The corrections grew beyond any sensible size, or became NaN."""


# ----------------------------------------------------------------------------
# terms: batches of condition instances


@dataclass
class Unknown:
    """A parameter block of a term: rows ``index`` of the photos, points or shapes.

    ``columns`` (start, stop) selects part of a photo's exterior orientation:
    (0, 6) all of (omega, phi, kappa, Xc, Yc, Zc), (3, 6) the camera station.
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
    """
    values: np.ndarray
    sigma: object = None

    def __post_init__(self):
        self.values = np.asarray(self.values, dtype=float)
        if self.sigma is not None:
            self.sigma = np.broadcast_to(np.asarray(self.sigma, dtype=float), self.values.shape).copy()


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
        if arg.sigma is not None:
            bad = ~(np.isfinite(arg.sigma) & (arg.sigma > 0))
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
                return Observed(a.values[mask], None if a.sigma is None else a.sigma[mask])
            return Fixed(a.values[mask])
        return Term(self.name, [cut(a) for a in self.arguments],
                    [l for l, m in zip(self.labels, mask) if m], self.kind, self.rows)


@dataclass
class Parameters:
    """Current values of the unknowns with their ids (used in messages and results)."""
    photos: np.ndarray            # (P, 6) omega, phi, kappa, Xc, Yc, Zc
    points: np.ndarray            # (M, 3)
    shapes: np.ndarray            # (S, 4) sphere (a, b, c, d) or circle (X0, Y0, Z0, R)
    photo_ids: list = field(default_factory=list)
    point_ids: list = field(default_factory=list)
    shape_ids: list = field(default_factory=list)
    shape_kinds: list = field(default_factory=list)   # "sphere" (a, b, c, d) or "circle" (X0, Y0, Z0, R)

    def __post_init__(self):
        self.photos = np.asarray(self.photos, dtype=float).reshape(-1, 6)
        self.points = np.asarray(self.points, dtype=float).reshape(-1, 3)
        self.shapes = np.asarray(self.shapes, dtype=float).reshape(-1, 4)
        for kind in SIZES:
            ids = getattr(self, f"{kind}_ids")
            if len(ids) != len(self.array(kind)):
                setattr(self, f"{kind}_ids", list(range(len(self.array(kind)))))
            bad = ~np.isfinite(self.array(kind)).all(axis=1)
            if bad.any():
                raise InputError(f"approximate value of {kind} {getattr(self, f'{kind}_ids')[np.flatnonzero(bad)[0]]!r}"
                                 " is not finite")

    def array(self, kind):
        return {"photo": self.photos, "point": self.points, "shape": self.shapes}[kind]

    def values(self, unknown):
        c0, c1 = unknown.columns
        return self.array(unknown.kind)[unknown.index, c0:c1]

    def copy(self):
        return Parameters(self.photos.copy(), self.points.copy(), self.shapes.copy(),
                          list(self.photo_ids), list(self.point_ids), list(self.shape_ids),
                          list(self.shape_kinds))

    def name(self, kind, index):
        return getattr(self, f"{kind}_ids")[int(index)]

    @property
    def n_unknowns(self):
        return self.photos.size + self.points.size + self.shapes.size


# ----------------------------------------------------------------------------
# layout: groups of points, local and global constraint rows, photo slots


class _UnionFind:
    """Disjoint sets of points and shapes (nodes) tied together by relative control."""

    def __init__(self, n):
        self.parent = np.arange(n)

    def find(self, i):
        root = i
        while self.parent[root] != root:
            root = self.parent[root]
        while self.parent[i] != root:
            self.parent[i], i = root, self.parent[i]
        return root

    def union_rows(self, nodes):
        """Unite the nodes of each row of ``nodes`` (instances x nodes); few rows: relative control."""
        for row in nodes:
            roots = {self.find(int(n)) for n in row}
            first = roots.pop()
            for r in roots:
                self.parent[r] = first

    def roots(self):
        """The root of every node (vectorized pointer jumping)."""
        parent = self.parent.copy()
        while True:
            grand = parent[parent]
            if np.array_equal(grand, parent):
                return parent
            parent = grand


@dataclass
class _Ref:
    """Where a block of rows/columns lives: reduced address ('y'), group ('g') or global row ('k')."""
    kind: str
    base: np.ndarray              # y: address; g: local offset; k: global row
    size: int
    group: np.ndarray = None      # g only
    photo: np.ndarray = None      # y only: photo index (for slots)
    column: int = 0               # y only: first column within the photo (0 or 3)


class Layout:
    """The ordering of the unknowns and multipliers (see the module docstring).

    Built once per adjustment from the terms: union-find of the points and
    shapes coupled by any term instance into groups; each group holds its
    points (3 each), shapes (4 each) and the rows of its local constraints.
    Exact terms whose instances touch a photo become global rows.
    """

    def __init__(self, parameters, terms):
        self.n_photos = len(parameters.photos)
        n_points, n_shapes = len(parameters.points), len(parameters.shapes)
        self.n_points, self.n_shapes = n_points, n_shapes
        self.terms = self._split_exact(terms)
        self._group_points(n_points, n_shapes)
        self._assign_rows()
        self._assign_slots()
        self._order_classes()

    # -- construction -------------------------------------------------------

    @staticmethod
    def _split_exact(terms):
        out = []
        for term in terms:
            if term.n == 0:
                continue
            if not term.exact:
                out.append(term)
                continue
            touches_photo = np.zeros(term.n, dtype=bool)
            for u in term.unknowns:
                touches_photo |= u.kind == "photo"
            for mask in (~touches_photo, touches_photo):
                if mask.all():
                    out.append(term)
                elif mask.any():
                    out.append(term.subset(mask))
        return out

    def _node(self, unknown):
        return unknown.index if unknown.kind == "point" else self.n_points + unknown.index

    def _group_points(self, n_points, n_shapes):
        uf = _UnionFind(n_points + n_shapes)
        for term in self.terms:
            nodes = [self._node(u) for u in term.unknowns if u.kind != "photo"]
            if len(nodes) > 1:
                uf.union_rows(np.column_stack(nodes))
        _, group = np.unique(uf.roots(), return_inverse=True)
        self.node_group = group.reshape(-1)
        self.n_groups = int(group.max()) + 1 if len(group) else 0
        # local offsets: points first (3 each), then shapes (4 each), in index order
        size = np.where(np.arange(n_points + n_shapes) < n_points, 3, 4)
        order = np.lexsort((np.arange(len(size)), np.arange(len(size)) >= n_points, self.node_group))
        before = np.cumsum(size[order]) - size[order]                  # unknowns before, in storage order
        first = np.searchsorted(self.node_group[order], np.arange(self.n_groups))
        self.node_local = np.empty(len(size), dtype=int)
        self.node_local[order] = before - before[first][self.node_group[order]]
        self.group_unknowns = np.bincount(self.node_group, weights=size, minlength=self.n_groups).astype(int)

    def _assign_rows(self):
        """Local rows of exact terms without photos; global rows for those with photos."""
        self.group_rows = np.zeros(self.n_groups, dtype=int)
        self.term_rows = []                      # per term: (row base (N,), 'g'|'k', groups (N,))
        self.n_global = 0
        for term in self.terms:
            if not term.exact:
                self.term_rows.append(None)
                continue
            rows = self.rows_of(term)
            if any(u.kind == "photo" for u in term.unknowns):
                base = self.n_global + rows * np.arange(term.n)
                self.n_global += rows * term.n
                self.term_rows.append(("k", base, None))
            else:
                g = self.node_group[self._node(term.unknowns[0])]
                # row offsets after the group's unknowns, in instance order
                order = np.argsort(g, kind="stable")
                counts = np.bincount(g, minlength=self.n_groups)
                start = np.concatenate([[0], np.cumsum(counts)[:-1]])
                rank = np.empty(term.n, dtype=int)
                rank[order] = np.arange(term.n) - start[g[order]]
                base = self.group_rows[g] + rank * rows
                self.group_rows += counts * rows
                self.term_rows.append(("g", base, g))

    @staticmethod
    def rows_of(term):
        if term.rows is not None:
            return len(term.rows)
        s = conditions.spec(term.name)
        return 2 if term.name == "general_line" else s["rows"]

    def _assign_slots(self):
        """Photos coupled to each group by an observed term: the group's photo slots."""
        keys = []
        P1 = self.n_photos + 1
        for term in self.terms:
            photos = [u for u in term.unknowns if u.kind == "photo"]
            others = [u for u in term.unknowns if u.kind != "photo"]
            if term.exact or not photos or not others:
                continue
            g = self.node_group[self._node(others[0])]
            for u in photos:
                keys.append(g * P1 + u.index)
        keys = np.unique(np.concatenate(keys)) if keys else np.zeros(0, dtype=int)
        self.slot_keys = keys
        group_of_key = keys // P1
        counts = np.bincount(group_of_key, minlength=self.n_groups)
        self.group_slots = counts
        self.slot_start = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(int)

    def slot(self, group, photo):
        """Slot of ``photo`` among the photos of ``group`` (arrays)."""
        key = group * (self.n_photos + 1) + photo
        pos = np.searchsorted(self.slot_keys, key)
        return pos - self.slot_start[group]          # the slots were made from the same terms

    def _order_classes(self):
        """Groups of equal (size, slots) are stored contiguously and eliminated together."""
        self.group_dim = self.group_unknowns + self.group_rows
        width = np.maximum(self.group_slots, 1)
        order = np.lexsort((width, self.group_dim))
        self.order = order
        self.rank = np.empty(self.n_groups, dtype=int)
        self.rank[order] = np.arange(self.n_groups)
        d, w = self.group_dim[order], width[order]
        self.width = width
        # flat buffer offsets in storage order
        self.m_off = np.zeros(self.n_groups, dtype=int)
        self.k_off = np.zeros(self.n_groups, dtype=int)
        self.b_off = np.zeros(self.n_groups, dtype=int)
        self.m_off[order] = np.concatenate([[0], np.cumsum(d * d)[:-1]])
        self.k_off[order] = np.concatenate([[0], np.cumsum(d * 6 * w)[:-1]])
        self.b_off[order] = np.concatenate([[0], np.cumsum(d)[:-1]])
        self.m_size, self.k_size, self.b_size = int(np.sum(d * d)), int(np.sum(d * 6 * w)), int(np.sum(d))
        # photos of the slots, padded with the dummy photo n_photos
        self.slot_photo = np.full((self.n_groups, int(width.max()) if self.n_groups else 1), self.n_photos)
        g_of_key = self.slot_keys // (self.n_photos + 1)
        self.slot_photo[g_of_key, np.arange(len(self.slot_keys)) - self.slot_start[g_of_key]] = \
            self.slot_keys % (self.n_photos + 1)
        self.classes = []                         # (d, w, groups in storage order)
        if self.n_groups:
            change = np.flatnonzero((np.diff(d) != 0) | (np.diff(w) != 0)) + 1
            for part in np.split(np.arange(self.n_groups), change):
                self.classes.append((int(d[part[0]]), int(w[part[0]]), order[part]))

    # -- references ---------------------------------------------------------

    @property
    def n_reduced_photos(self):
        return 6 * (self.n_photos + 1)           # with the dummy photo used for padding

    def ref(self, unknown):
        """The _Ref of an Unknown block."""
        if unknown.kind == "photo":
            return _Ref("y", 6 * unknown.index + unknown.columns[0], unknown.size,
                        photo=unknown.index, column=unknown.columns[0])
        node = self._node(unknown)
        return _Ref("g", self.node_local[node] + unknown.columns[0], unknown.size, group=self.node_group[node])

    def row_ref(self, term_index, n_rows):
        kind, base, groups = self.term_rows[term_index]
        if kind == "k":
            return _Ref("k", base, n_rows)
        return _Ref("g", self.group_unknowns[groups] + base, n_rows, group=groups)

    def members(self, group):
        """Point and shape indices of one group (for messages)."""
        nodes = np.flatnonzero(self.node_group == group)
        return nodes[nodes < self.n_points], nodes[nodes >= self.n_points] - self.n_points

    def full_address(self, ref):
        """Addresses in the dense ordering: groups (storage order), photos, global rows."""
        group_base = np.zeros(self.n_groups, dtype=int)
        group_base[self.order] = np.concatenate([[0], np.cumsum(self.group_dim[self.order])[:-1]]) \
            if self.n_groups else np.zeros(0, dtype=int)
        total_groups = int(self.group_dim.sum())
        if ref.kind == "g":
            return group_base[ref.group] + ref.base
        if ref.kind == "y":
            return total_groups + ref.base
        return total_groups + 6 * self.n_photos + ref.base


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
    layout: Layout
    terms: list                   # _Linear per layout term
    residuals: list               # per layout term: (N, n_l) or None


def _mv(M, v):
    """Batched matrix-vector products M (N, a, b) v (N, b) -> (N, a)."""
    return (M @ v[..., None])[..., 0]


def _evaluate(term, parameters, residual=None):
    """(F (N, r), [J of each Unknown (N, r, size)], [J of each observed block]) at l_obs + v."""
    spec = conditions.spec(term.name)
    args, obs_names, unknown_names = [], [], []
    offset = 0
    for arg, (block, role, size) in zip(term.arguments, spec["blocks"]):
        if isinstance(arg, Unknown):
            values = parameters.values(arg)
            args.append(values if size > 1 else values[:, 0])
            unknown_names.append(block)
        elif isinstance(arg, Observed):
            values = arg.values.reshape(term.n, -1)
            k = values.shape[1]
            if residual is not None and arg.sigma is not None:
                values = values + residual[:, offset:offset + k]
            offset += k
            args.append(values if size > 1 else values[:, 0])
            if arg.sigma is not None:
                obs_names.append(block)
        else:
            args.append(arg.values)
    F, J = conditions.evaluate(term.name, *args)
    F = F.reshape(term.n, -1)
    if term.rows is not None:
        F = F[:, list(term.rows)]
        J = {k: v[:, list(term.rows)] for k, v in J.items()}
    Ju = [J[b].reshape(term.n, F.shape[1], -1) for b in unknown_names]
    return F, Ju, [J[b].reshape(term.n, F.shape[1], -1) for b in obs_names]


def linearize(parameters, layout, residuals):
    """Linearize every term of the layout at ``parameters`` (and the current residuals)."""
    out = []
    for term, v in zip(layout.terms, residuals):
        with np.errstate(all="ignore"):                   # non-finite values are reported below
            F, Ju, Jl = _evaluate(term, parameters, v)
        if not np.all(np.isfinite(F)) or not all(np.all(np.isfinite(j)) for j in Ju):
            bad = np.flatnonzero(~np.isfinite(F).all(axis=1))
            which = term.labels[bad[0]] if len(bad) else term.labels[0]
            raise DivergenceError(f"{term.kind or term.name} {which!r}: the condition is not finite at the "
                                  "current approximations (diverged, or a degenerate geometry)")
        lin = _Linear(term, F, Ju)
        if not term.exact:
            A = np.concatenate(Jl, axis=2)
            Q = np.concatenate([a.sigma.reshape(term.n, -1) for a in term.observed if a.sigma is not None],
                               axis=1) ** 2
            AQA = (A * Q[:, None, :]) @ np.swapaxes(A, 1, 2)
            singular = np.abs(np.linalg.det(AQA)) <= 1e-300
            if singular.any():
                raise SingularSystemError(f"{term.kind or term.name} {term.labels[np.flatnonzero(singular)[0]]!r}: "
                                          "the condition does not depend on its observation here "
                                          "(dF/dl = 0, e.g. an angle of 0 or pi)")
            lin.A, lin.Q, lin.W = A, Q, np.linalg.inv(AQA)
            lin.w = F - _mv(A, v) if v is not None else F
        out.append(lin)
    return Linearization(parameters, layout, out, residuals)


# ----------------------------------------------------------------------------
# assembly into the reduced buffers (or a dense matrix)


class _ReducedSink:
    """Accumulates the bordered system in reduced form: S (photos and global rows), M_g, K_g, Kk_g."""

    def __init__(self, layout, n_global):
        self.L, self.nk = layout, n_global
        self.ny = layout.n_reduced_photos
        self.parts = {name: ([], []) for name in ("S", "M", "K", "Kk", "by", "bk", "bg")}

    def _put(self, name, index, values):
        idx, val = self.parts[name]
        idx.append(np.asarray(index).reshape(-1))
        val.append(np.asarray(values, dtype=float).reshape(-1))

    @staticmethod
    def wants(r, c):
        """(y, g) and (k, g) blocks are the transposes of (g, y), (g, k): not stored."""
        return not (r.kind != "g" and c.kind == "g")

    def add(self, r, c, V):
        """Add blocks V (N, r.size, c.size) at rows r, columns c."""
        L = self.L
        i = np.arange(r.size)[None, :, None]
        j = np.arange(c.size)[None, None, :]
        if r.kind == "g" and c.kind == "g":
            d = L.group_dim[r.group][:, None, None]
            self._put("M", L.m_off[r.group][:, None, None] + (r.base[:, None, None] + i) * d
                      + c.base[:, None, None] + j, V)
        elif r.kind == "g" and c.kind == "y":
            slot = L.slot(r.group, c.photo)
            width = 6 * L.width[r.group][:, None, None]
            self._put("K", L.k_off[r.group][:, None, None] + (r.base[:, None, None] + i) * width
                      + (6 * slot + c.column)[:, None, None] + j, V)
        elif r.kind == "g" and c.kind == "k":
            self._put("Kk", (L.b_off[r.group][:, None, None] + r.base[:, None, None] + i) * self.nk
                      + c.base[:, None, None] + j, V)
        elif c.kind != "g":
            n = self.ny + self.nk
            ra = r.base[:, None, None] + i + (self.ny if r.kind == "k" else 0)
            ca = c.base[:, None, None] + j + (self.ny if c.kind == "k" else 0)
            self._put("S", ra * n + ca, V)

    def add_rhs(self, r, values):
        L = self.L
        i = np.arange(r.size)[None, :]
        if r.kind == "g":
            self._put("bg", L.b_off[r.group][:, None] + r.base[:, None] + i, values)
        elif r.kind == "y":
            self._put("by", r.base[:, None] + i, values)
        else:
            self._put("bk", r.base[:, None] + i, values)

    def finish(self):
        L, n = self.L, self.ny + self.nk
        sizes = {"S": n * n, "M": L.m_size, "K": L.k_size, "Kk": L.b_size * self.nk,
                 "by": self.ny, "bk": self.nk, "bg": L.b_size}
        out = {}
        for name, (idx, val) in self.parts.items():
            if idx:
                out[name] = np.bincount(np.concatenate(idx), np.concatenate(val), minlength=sizes[name])
            else:
                out[name] = np.zeros(sizes[name])
        return out


class _DenseSink:
    """The same system as one dense bordered matrix (reference solver)."""

    def __init__(self, layout, n_global):
        self.L, self.nk = layout, n_global
        self.n = int(layout.group_dim.sum()) + 6 * layout.n_photos + n_global
        self.matrix = np.zeros((self.n, self.n))
        self.rhs = np.zeros(self.n)

    @staticmethod
    def wants(r, c):
        return True

    def add(self, r, c, V):
        ra = self.L.full_address(r)[:, None] + np.arange(r.size)[None, :]
        ca = self.L.full_address(c)[:, None] + np.arange(c.size)[None, :]
        ra, ca = np.broadcast_arrays(ra[:, :, None], ca[:, None, :])
        np.add.at(self.matrix, (ra.reshape(-1), ca.reshape(-1)), np.asarray(V).reshape(-1))

    def add_rhs(self, r, values):
        ra = self.L.full_address(r)[:, None] + np.arange(r.size)[None, :]
        np.add.at(self.rhs, ra.reshape(-1), np.asarray(values).reshape(-1))


def _assemble(lin, sink, global_rows):
    """Feed the normal equations and constraints of every linearized term to ``sink``.

    Observed: N += B_a^T W B_b, rhs -= B_a^T W w.  Exact: rows C, rhs -F.
    Every block of the symmetric matrix is offered; the reduced sink keeps
    only the triangle it needs (see ``wants``).
    """
    L = lin.layout
    for t, lt in enumerate(lin.terms):
        refs = [L.ref(u) for u in lt.term.unknowns]
        if lt.W is not None:
            Ww = _mv(lt.W, lt.w)
            WB = [lt.W @ J for J in lt.J]
            for ra, Ja in zip(refs, lt.J):
                sink.add_rhs(ra, -_mv(np.swapaxes(Ja, 1, 2), Ww))
                for rb, WJb in zip(refs, WB):
                    if sink.wants(ra, rb):
                        sink.add(ra, rb, np.swapaxes(Ja, 1, 2) @ WJb)
        else:
            rows = L.row_ref(t, lt.F.shape[1])
            sink.add_rhs(rows, -lt.F)
            for ra, Ja in zip(refs, lt.J):
                _add_constraint(sink, rows, ra, Ja)
    if global_rows is not None:
        n_static = L.n_global
        offset = n_static
        for gr in global_rows:
            for unknown, coeff in gr.blocks:
                rows = _Ref("k", np.full(len(unknown.index), offset), gr.n_rows)
                _add_constraint(sink, rows, L.ref(unknown), coeff)
            if gr.rhs is not None:
                sink.add_rhs(_Ref("k", np.array([offset]), gr.n_rows), np.asarray(gr.rhs)[None, :])
            offset += gr.n_rows


def _add_constraint(sink, rows, col, C):
    """Constraint rows C (N, r, size) on block ``col``: C and C^T in the bordered matrix."""
    if sink.wants(rows, col):
        sink.add(rows, col, C)
    if sink.wants(col, rows):
        sink.add(col, rows, np.swapaxes(C, 1, 2))


# ----------------------------------------------------------------------------
# solving


def _equilibrated_condition(M):
    """Condition numbers of a stack of symmetric (bordered) matrices after symmetric scaling.

    Returns (condition, scale): the ratio of the largest to the smallest
    |eigenvalue| of D M D, D = diag(scale) with scale_i = 1/sqrt(max_j |M_ij|).
    """
    scale = np.sqrt(np.max(np.abs(M), axis=-1))
    scale = np.where(scale > 0, 1.0 / np.where(scale > 0, scale, 1.0), 0.0)
    Me = M * scale[..., :, None] * scale[..., None, :]
    lam = np.abs(np.linalg.eigvalsh(0.5 * (Me + np.swapaxes(Me, -1, -2))))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(lam.min(axis=-1) > 0, lam.max(axis=-1) / lam.min(axis=-1), np.inf), scale


def _scaled_inverse(M, scale):
    """Inverse of a stack of matrices through the equilibrated matrix D M D (D = diag(scale))."""
    Me = M * scale[..., :, None] * scale[..., None, :]
    return np.linalg.inv(Me) * scale[..., :, None] * scale[..., None, :]


def _chunks(groups, d, w, budget=3_000_000):
    per = max(1, budget // max(1, (6 * w) ** 2 + d * d + d * 6 * w))
    for start in range(0, len(groups), per):
        yield groups[start:start + per]


@dataclass
class _Elimination:
    groups: np.ndarray            # group indices in this chunk
    d: int
    w: int
    Minv: np.ndarray              # (n, d, d)
    X: np.ndarray                 # (n, d, 6w)  Minv K
    V: np.ndarray                 # (n, d, nk)  Minv Kk
    t: np.ndarray                 # (n, d)      Minv b_g
    addr: np.ndarray              # (n, 6w) reduced addresses of the slots (dummy photo for padding)


class ReducedSolution:
    """Solution of the bordered normal equations by the reduction to the photos.

    Holds the eliminated group blocks, the reduced matrix S and its solution;
    :meth:`cofactor` returns blocks of the inverse (the cofactor matrix Q_xx)
    for statistics.
    """

    def __init__(self, lin, global_rows, describe_singular=None):
        self.lin, self.L = lin, lin.layout
        L = self.L
        self.nk = L.n_global + sum(g.n_rows for g in (global_rows or []))
        sink = _ReducedSink(L, self.nk)
        _assemble(lin, sink, global_rows)
        B = sink.finish()
        self.ny = L.n_reduced_photos
        n = self.ny + self.nk
        S = B["S"].reshape(n, n)
        by, bk = B["by"].copy(), B["bk"].copy()
        S_yy = S[:self.ny, :self.ny].copy()
        S_ky = S[self.ny:, :self.ny].copy()
        S_yk = S_ky.T.copy()
        S_kk = np.zeros((self.nk, self.nk))
        self.eliminations = []
        for d, w, groups in L.classes:
            for part in _chunks(groups, d, w):
                e, K = self._eliminate(part, d, w, B)
                idx = e.addr
                Kt = np.swapaxes(K, 1, 2)
                KtX = Kt @ e.X
                flat = (idx[:, :, None] * self.ny + idx[:, None, :]).reshape(-1)
                S_yy -= np.bincount(flat, KtX.reshape(-1), minlength=self.ny ** 2).reshape(self.ny, self.ny)
                by -= np.bincount(idx.reshape(-1), _mv(Kt, e.t).reshape(-1),
                                  minlength=self.ny)
                if self.nk:
                    Kk = self._Kk(part, d, B)
                    KtV = Kt @ e.V
                    for k in range(self.nk):
                        S_yk[:, k] -= np.bincount(idx.reshape(-1), KtV[:, :, k].reshape(-1), minlength=self.ny)
                    S_kk -= np.einsum("ndk,ndl->kl", Kk, e.V, optimize=True)
                    bk -= np.einsum("ndk,nd->k", Kk, e.t)
                self.eliminations.append(e)
        keep = np.r_[0:6 * L.n_photos, self.ny:n]          # drop the dummy photo
        full = np.block([[S_yy, S_yk], [S_yk.T, S_kk]])
        self.keep = keep
        self.S = full[np.ix_(keep, keep)]
        self.b = np.concatenate([by, bk])[keep]
        self.condition, scale = _equilibrated_condition(self.S)
        self._scale = scale
        if not np.isfinite(self.condition) or self.condition > CONDITION_LIMIT:
            message = describe_singular(self) if describe_singular else ""
            raise SingularSystemError(message or f"the reduced normal equations are singular "
                                                 f"(condition {self.condition:.1e})")
        Se = self.S * scale[:, None] * scale[None, :]
        r = scale * np.linalg.solve(Se, scale * self.b)
        self.r = np.zeros(n)
        self.r[keep] = r
        self.dy = self.r[:6 * L.n_photos].reshape(-1, 6)
        self.k_global = self.r[self.ny:]
        self._back_substitute()
        self._Sinv = None
        self._Qzz = self._Qzy = None

    # -- elimination of the groups -----------------------------------------

    def _K(self, part, d, w, B):
        L = self.L
        idx = L.k_off[part][:, None] + np.arange(d * 6 * w)[None, :]
        return B["K"][idx].reshape(len(part), d, 6 * w)

    def _Kk(self, part, d, B):
        L = self.L
        idx = (L.b_off[part][:, None] * self.nk + np.arange(d * self.nk)[None, :])
        return B["Kk"][idx].reshape(len(part), d, self.nk)

    def _eliminate(self, part, d, w, B):
        L = self.L
        M = B["M"][L.m_off[part][:, None] + np.arange(d * d)[None, :]].reshape(len(part), d, d)
        cond, scale = _equilibrated_condition(M)
        bad = ~np.isfinite(cond) | (cond > CONDITION_LIMIT)
        if bad.any():
            raise _singular_group(self.lin, int(part[np.flatnonzero(bad)[0]]), M[np.flatnonzero(bad)[0]])
        Minv = _scaled_inverse(M, scale)
        K = self._K(part, d, w, B)
        bg = B["bg"][L.b_off[part][:, None] + np.arange(d)[None, :]]
        X = Minv @ K
        V = Minv @ self._Kk(part, d, B) if self.nk else np.zeros((len(part), d, 0))
        t = _mv(Minv, bg)
        addr = (6 * L.slot_photo[part, :w][:, :, None] + np.arange(6)[None, None, :]).reshape(len(part), 6 * w)
        return _Elimination(part, d, w, Minv, X, V, t, addr), K

    def _back_substitute(self):
        L = self.L
        z = np.zeros(L.b_size)
        for e in self.eliminations:
            ry = self.r[e.addr]                   # (n, 6w); dummy photo -> 0
            zg = e.t - _mv(e.X, ry)
            if self.nk:
                zg -= e.V @ self.k_global
            z[L.b_off[e.groups][:, None] + np.arange(e.d)[None, :]] = zg
        self.z = z

    # -- results -------------------------------------------------------------

    def correction(self, unknown):
        """The correction dx (N, size) of an Unknown block."""
        ref = self.L.ref(unknown)
        if ref.kind == "y":
            return self.r[ref.base[:, None] + np.arange(ref.size)]
        return self.z[self.L.b_off[ref.group][:, None] + ref.base[:, None] + np.arange(ref.size)]

    def corrections(self):
        """(d photos (P, 6), d points (M, 3), d shapes (S, 4))."""
        L = self.L
        out = [self.dy]
        for kind, n in (("point", L.n_points), ("shape", L.n_shapes)):
            out.append(self.correction(Unknown(kind, np.arange(n))) if n else np.zeros((0, SIZES[kind])))
        return tuple(out)

    @property
    def Sinv(self):
        """Inverse of the reduced matrix, with zero rows for the dummy photo (full reduced addresses)."""
        if self._Sinv is None:
            n = self.ny + self.nk
            inv = np.zeros((n, n))
            inv[np.ix_(self.keep, self.keep)] = _scaled_inverse(self.S, self._scale)
            self._Sinv = inv
        return self._Sinv

    def _group_cofactors(self):
        """Q_zz (layout of M) and Q_zy (layout of K) of every group: Minv + U Sinv U^T, -U Sinv."""
        L, Sinv = self.L, self.Sinv
        Qzz, Qzy = np.zeros(L.m_size), np.zeros(L.k_size)
        kaddr = self.ny + np.arange(self.nk)
        for e in self.eliminations:
            n = len(e.groups)
            addr = np.concatenate([e.addr, np.broadcast_to(kaddr, (n, self.nk))], axis=1)
            U = np.concatenate([e.X, e.V], axis=2)
            Sig = Sinv[addr[:, :, None], addr[:, None, :]]
            US = U @ Sig
            qzz = e.Minv + US @ np.swapaxes(U, 1, 2)
            Qzz[L.m_off[e.groups][:, None] + np.arange(e.d * e.d)[None, :]] = qzz.reshape(n, -1)
            Qzy[L.k_off[e.groups][:, None] + np.arange(e.d * 6 * e.w)[None, :]] = \
                -US[:, :, :6 * e.w].reshape(n, -1)
        self._Qzz, self._Qzy = Qzz, Qzy

    def cofactor(self, r, c):
        """Blocks (N, r.size, c.size) of the cofactor matrix Q_xx between refs r and c.

        Within one group or between a group and a photo that observes it the
        blocks come from the per-group cofactors; any other pair is computed
        from the rows of U = M^-1 K (slower, for a few instances).
        """
        L = self.L
        i = np.arange(r.size)[None, :, None]
        j = np.arange(c.size)[None, None, :]
        if r.kind == "y" and c.kind == "y":
            return self.Sinv[r.base[:, None, None] + i, c.base[:, None, None] + j]
        if self._Qzz is None:
            self._group_cofactors()
        if r.kind == "y":
            return np.swapaxes(self.cofactor(c, r), 1, 2)
        if c.kind == "g" and np.all(r.group == c.group):
            d = L.group_dim[r.group][:, None, None]
            return self._Qzz[L.m_off[r.group][:, None, None] + (r.base[:, None, None] + i) * d
                             + c.base[:, None, None] + j]
        if c.kind == "y":
            key = r.group * (L.n_photos + 1) + c.photo
            pos = np.searchsorted(L.slot_keys, key)
            coupled = (pos < len(L.slot_keys)) & (L.slot_keys[np.minimum(pos, len(L.slot_keys) - 1)] == key)
            if coupled.all():
                slot = pos - L.slot_start[r.group]
                width = 6 * L.width[r.group][:, None, None]
                return self._Qzy[L.k_off[r.group][:, None, None] + (r.base[:, None, None] + i) * width
                                 + (6 * slot + c.column)[:, None, None] + j]
        return np.array([self._cofactor_general(r, c, n) for n in range(len(r.base))])

    def _u_rows(self, group, rows):
        """Rows of U = M_g^-1 [K_g Kk_g] as dense reduced vectors, and the group's Minv rows."""
        for e in self.eliminations:
            hit = np.flatnonzero(e.groups == group)
            if len(hit):
                h = hit[0]
                U = np.zeros((len(rows), self.ny + self.nk))
                np.add.at(U, (slice(None), e.addr[h]), e.X[h][rows])
                U[:, self.ny:] = e.V[h][rows]
                return U, e.Minv[h]
        raise KeyError(group)

    def _cofactor_general(self, r, c, n):
        rr = r.base[n] + np.arange(r.size)
        Ur, Mr = self._u_rows(r.group[n], rr)
        if c.kind == "y":
            return -Ur @ self.Sinv[:, c.base[n] + np.arange(c.size)]
        cc = c.base[n] + np.arange(c.size)
        Uc, _ = self._u_rows(c.group[n], cc)
        same = Mr[np.ix_(rr, cc)] if r.group[n] == c.group[n] else 0.0
        return same + Ur @ self.Sinv @ Uc.T


class DenseSolution:
    """The whole bordered system solved at once (reference for tiny problems and tests)."""

    def __init__(self, lin, global_rows, describe_singular=None):
        self.lin, self.L = lin, lin.layout
        self.nk = lin.layout.n_global + sum(g.n_rows for g in (global_rows or []))
        sink = _DenseSink(lin.layout, self.nk)
        _assemble(lin, sink, global_rows)
        self.matrix, self.rhs = sink.matrix, sink.rhs
        self.condition, scale = _equilibrated_condition(self.matrix)
        if not np.isfinite(self.condition) or self.condition > CONDITION_LIMIT:
            raise SingularSystemError(f"the bordered normal equations are singular (condition {self.condition:.1e})")
        Me = self.matrix * scale[:, None] * scale[None, :]
        self.x = scale * np.linalg.solve(Me, scale * self.rhs)
        self._scale = scale
        self._inverse = None

    def correction(self, unknown):
        ref = self.L.ref(unknown)
        return self.x[self.L.full_address(ref)[:, None] + np.arange(ref.size)]

    def corrections(self):
        L = self.L
        out = []
        for kind, n in (("photo", L.n_photos), ("point", L.n_points), ("shape", L.n_shapes)):
            out.append(self.correction(Unknown(kind, np.arange(n))) if n else np.zeros((0, SIZES[kind])))
        return tuple(out)

    def cofactor(self, r, c):
        if self._inverse is None:
            self._inverse = _scaled_inverse(self.matrix, self._scale)
        ra = self.L.full_address(r)[:, None, None] + np.arange(r.size)[None, :, None]
        ca = self.L.full_address(c)[:, None, None] + np.arange(c.size)[None, None, :]
        return self._inverse[ra, ca]


def _singular_group(lin, group, M):
    """The error for a singular group block: contradictory constraints, or undetermined points."""
    L, P = lin.layout, lin.parameters
    points, shapes = L.members(group)
    names = [repr(P.name("point", p)) for p in points]
    u = L.group_unknowns[group]
    C = M[u:, :u]
    items = sorted({lt.term.labels[n] for t, lt in enumerate(lin.terms) if lt.W is None
                    and L.term_rows[t][0] == "g" for n in np.flatnonzero(L.term_rows[t][2] == group)})
    if len(C):
        # the weakest direction of the equilibrated block: in the multipliers when constraint rows
        # depend on each other (C^T k = 0), in the unknowns when the points are not determined
        _, scale = _equilibrated_condition(M)
        lam, vectors = np.linalg.eigh(M * scale[:, None] * scale[None, :])
        weakest = vectors[:, np.argmin(np.abs(lam))]
        if np.sum(weakest[u:] ** 2) > 0.5:
            norms = np.linalg.norm(C, axis=1, keepdims=True)
            s = np.linalg.svd(C / np.where(norms > 0, norms, 1.0), compute_uv=False)
            return ConstraintConflictError(
                f"constraints {', '.join(map(repr, items))} on points {', '.join(names)} are redundant or "
                "contradict each other: their Jacobian is (nearly) rank deficient "
                f"(smallest singular value {s[-1] / s[0]:.1e} of the scaled rows)")
    if len(shapes) and not len(C):
        return SingularSystemError(f"shape {P.name('shape', shapes[0])!r} has no condition")
    what = f"point {names[0]}" if len(names) == 1 else f"points {', '.join(names)}"
    if items:
        what += f" (with {', '.join(map(repr, items))})"
    return SingularSystemError(f"{what} not determined: the rays do not intersect well enough "
                               "(too few photos, or a too small intersection angle) for the constraints given")


# ----------------------------------------------------------------------------
# the iteration


@dataclass
class IterationResult:
    parameters: Parameters
    residuals: list               # per layout term (N, n_l) or None
    linearization: Linearization  # at the last iteration
    solution: object              # ReducedSolution or DenseSolution of the last iteration
    global_rows: list
    history: list                 # dicts: iteration, max_correction, sigma0, free
    converged: bool


def _unknown_scales(params, scale):
    """Size of a unit correction of each unknown: 1 for angles, the network size for lengths.

    The d of a sphere, Eq. (50), has the units of a squared length and varies
    like 2 L (L + |centre|) when the sphere moves or grows by L.
    """
    shapes = np.full(params.shapes.shape, scale)
    for s, kind in enumerate(params.shape_kinds):
        if kind == "sphere":
            shapes[s, 3] = 2 * scale * (scale + np.linalg.norm(params.shapes[s, :3]))
    photos = np.broadcast_to(np.r_[1.0, 1.0, 1.0, scale, scale, scale], params.photos.shape)
    return photos, np.full(params.points.shape, scale), shapes


def _correction_size(dx, scales):
    """Largest correction: angles in radians, lengths in units of the network size."""
    parts = [np.abs(d / s).ravel() for d, s in zip(dx, scales) if d.size]
    return float(max(p.max() for p in parts)) if parts else 0.0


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
            Bdx += step * _mv(J, solution.correction(u))
        k = _mv(lt.W, Bdx)
        out.append(-lt.Q * _mv(np.swapaxes(lt.A, 1, 2), k))
    return out


def weighted_square_sum(lin, residuals):
    return float(sum(np.sum(v ** 2 / lt.Q) for lt, v in zip(lin.terms, residuals) if v is not None))


def iterate(parameters, terms, datum=None, max_iterations=30, tolerance=1e-10, dense=False,
            scale=None, describe_singular=None, max_step=1.0, divergence_limit=100.0, max_damped=12):
    """Gauss-Newton / Gauss-Helmert iterations until the corrections are below ``tolerance``.

    ``datum`` is an object with ``rows(linearization, iteration) -> list of
    GlobalRows`` (or None) called at every iteration before solving (the
    datum analysis and its inner or minimal constraints, photolib.datum).
    The size of a correction is measured in radians for angles and in units
    of ``scale`` (default: the extent of the points) for lengths; a
    correction larger than ``max_step`` is shortened to that size (damped
    step, recorded as ``step`` in the history).
    Returns an :class:`IterationResult`; raises :class:`ConvergenceError`
    when the limit is reached, :class:`DivergenceError` when the corrections
    explode or become NaN.
    """
    layout = Layout(parameters, terms)
    params = parameters.copy()
    if scale is None:
        scale = _network_size(params)
    scales = _unknown_scales(params, scale)
    residuals = [None if t.exact else np.zeros((t.n, sum(a.values.reshape(t.n, -1).shape[1]
                                                       for a in t.observed if a.sigma is not None)))
                 for t in layout.terms]
    redundancy = None
    history = []
    Solver = DenseSolution if dense else ReducedSolution
    for iteration in range(1, max_iterations + 1):
        lin = linearize(params, layout, residuals)
        global_rows = datum.rows(lin, iteration) if datum is not None else []
        solution = Solver(lin, global_rows, describe_singular)
        dx = solution.corrections()
        size = _correction_size(dx, scales)
        growing = len(history) >= 4 and all(history[-k]["max_correction"] > history[-k - 1]["max_correction"]
                                            for k in range(1, 4)) and size > history[-1]["max_correction"]
        damped = len(history) >= max_damped and all(h["step"] < 1.0 for h in history[-max_damped:]) \
            and size > max_step
        if not np.isfinite(size) or size > divergence_limit or (growing and size > 1e-3) or damped:
            why = (", growing for five iterations" if growing else
                   f", larger than {max_step} for {max_damped + 1} iterations" if damped else "")
            raise DivergenceError(f"the adjustment diverged at iteration {iteration}: largest correction "
                                  f"{size:.3g} (radians, or network sizes){why}; check the approximations "
                                  "and the control", history)
        step = min(1.0, max_step / size) if size > 0 else 1.0
        if step < 1.0:
            dx = tuple(d * step for d in dx)
            solution.step = step
        residuals = residual_update(lin, solution)
        params.photos += dx[0]
        params.points += dx[1]
        params.shapes += dx[2]
        if redundancy is None:
            redundancy = _redundancy(lin, global_rows)
        vpv = weighted_square_sum(lin, residuals)
        history.append({"iteration": iteration, "max_correction": size * step, "step": step,
                        "sigma0": float(np.sqrt(vpv / redundancy)) if redundancy > 0 else float("nan"),
                        "datum_rows": int(sum(g.n_rows for g in global_rows))})
        if size < tolerance and step == 1.0:
            return IterationResult(params, residuals, lin, solution, global_rows, history, True)
    raise ConvergenceError(f"no convergence in {max_iterations} iterations: the last correction was "
                           f"{history[-1]['max_correction']:.3g} (tolerance {tolerance:g})", history)


def _redundancy(lin, global_rows):
    """n - u + c: observed condition rows minus unknowns plus constraint rows (datum rows included)."""
    n = sum(lt.F.size for lt in lin.terms if lt.W is not None)
    c = sum(lt.F.size for lt in lin.terms if lt.W is None) + sum(g.n_rows for g in global_rows)
    return n - lin.parameters.n_unknowns + c


def _network_size(params):
    pts = np.vstack([params.points, params.photos[:, 3:]]) if len(params.photos) else params.points
    if len(pts) < 2:
        return 1.0
    return float(max(np.sqrt(np.mean(np.sum((pts - pts.mean(axis=0)) ** 2, axis=1))), 1e-12))


def solve_reduced(lin, global_rows=None):
    """One reduced solve of a linearization (see :class:`ReducedSolution`)."""
    return ReducedSolution(lin, global_rows or [])


def solve_dense(lin, global_rows=None):
    """One dense solve of a linearization (see :class:`DenseSolution`)."""
    return DenseSolution(lin, global_rows or [])
