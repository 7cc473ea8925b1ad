"""The Gauss-Helmert model A v + B dx + w = 0 for the sequential system's small dense problems.

The sequential cases (photolib.sequential) and the general absolute
orientation (photolib.sequential.absolute_orientation) write conditions F(x, l) = 0
between a few parameters x (the seven of Eq. (1), or some of them, and
shape parameters) and the observations l (model coordinates, observed
values).  Linearized at the current estimates, A = dF/dl and B = dF/dx
from the generated Jacobians, the conditions A v + B dx + w = 0 are solved
with the weight (A Q A^T)^-1 of the conditions, all matrices dense:

=============================  =============================================================
:class:`Observations`          the observation vector l and its variances
:class:`Chain`                 object coordinates X = s R x + C of model points, Eq. (1)
:class:`Term`                  one generated condition over the instances of one control item
:class:`Assembly`              misclosures F, A = dF/dl and B = dF/dx of fixed terms: one
                               generated call per condition for all its instances, the
                               bookkeeping done once (:func:`assemble`: once, for one call)
:func:`gauss_helmert`          the iterated adjustment, an :class:`Adjustment`
=============================  =============================================================

The solve (minimum norm over known free directions) and the test for
conditions that repeat earlier ones are in photolib.leastsquares.linalg.  Errors
(photolib.leastsquares.errors) name the control items involved:
:class:`AdjustmentError` (no observational error, dependent conditions, no
convergence) and :class:`NotDeterminedError` (singular normal equations).
The simultaneous system (bundle) has its own sparse engine, photolib.leastsquares.iterate.
"""
from dataclasses import dataclass

import numpy as np

from .. import conditions
from ..generated.sequential import absolute_control, absolute_control_increment
from .errors import AdjustmentError, InputError, NotDeterminedError
from .increments import (LEVEL_FORMS, absolute_control_at_increment, at_increment, level_at_increment,
                         rotation_step)
from .linalg import bordered_scale, minimum_norm_solve
from .statistics import a_posteriori_sigma0

__all__ = ["Observations", "Chain", "Term", "Assembly", "assemble", "cofactor_of_conditions", "condition_blocks",
    "block_eigh", "Adjustment", "gauss_helmert"]


def _point(lookup, pid, item):
    """Model coordinates (3,) of point (or camera station) ``pid``; InputError naming the item if unknown or bad."""
    if pid not in lookup:
        raise InputError(f"{item.label}: unknown point id {pid!r} (not in the model)")
    xyz = np.asarray(lookup[pid], dtype=float)
    if xyz.shape != (3,) or not np.all(np.isfinite(xyz)):
        raise InputError(f"{item.label}: point {pid!r} has non-finite or malformed coordinates {lookup[pid]}")
    return xyz


class Observations:
    """The observation vector l of a Gauss-Helmert adjustment: model coordinates and observed values.

    Model coordinates get the variance sigma^2 (1 when sigma is unknown);
    observed scalar values (a known distance, angle or radius) get their
    item's sigma^2, or 0 when the value is exact.
    """

    def __init__(self, lookup, sigma=None, camera_ids=()):
        self.lookup, self.sigma, self.camera_ids = lookup, sigma, set(camera_ids)
        self._values, self._variances, self.labels, self._points = [], [], [], {}

    def point(self, pid, item):
        """Indices (3,) of a point's (or camera station's) model coordinates."""
        if pid not in self._points:
            xyz = _point(self.lookup, pid, item)
            start = len(self._values)
            self._values += list(xyz)
            self._variances += [(self.sigma or 1.0) ** 2] * 3
            self.labels += [(pid, c) for c in "xyz"]
            self._points[pid] = np.arange(start, start + 3)
        return self._points[pid]

    def points(self, ids, item):
        return np.array([self.point(pid, item) for pid in ids])

    def scalar(self, label, value, sigma):
        self._values.append(float(value))
        self._variances.append(0.0 if sigma is None else float(sigma) ** 2)
        self.labels.append((label, "value"))
        return len(self._values) - 1

    @property
    def values(self):
        return np.array(self._values)

    @property
    def variances(self):
        return np.array(self._variances)

    @property
    def point_ids(self):
        return list(self._points)

    def residuals(self, v):
        """Residuals by point id (3,) and by observed value label."""
        out = {pid: v[idx] for pid, idx in self._points.items()}
        out.update({lab: float(v[k]) for k, (lab, c) in enumerate(self.labels) if c == "value"})
        return out


class Chain:
    """Object coordinates X = s R x + C of model points by Eq. (1) (generated absolute_control).

    ``sources`` gives each of the seven orientation entries as ("x", column
    of the parameter vector) or ("c", constant value); the Jacobians of a
    condition written in object space follow by the chain rule
    dF/dx = dF/dX dX/dx, dF/dparameters = dF/dX dX/dorientation.
    """

    def __init__(self, sources):
        self.sources = list(sources)

    @classmethod
    def full(cls, first=0):
        return cls([("x", first + k) for k in range(7)])

    def orientation(self, x):
        return np.array([x[c] if kind == "x" else c for kind, c in self.sources])

    def local(self, rotation):
        """True when the chain's omega, phi, kappa are the parameter columns ``rotation`` (stepped locally)."""
        return rotation is not None and self.sources[1:4] == [("x", c) for c in rotation]

    def apply(self, x, model, n_params, rotation=None):
        """(X, dX/dx, dX/dmodel); with ``rotation`` (see :meth:`local`) the rotation columns of dX/dx are
        with respect to the local increment dtheta of R(dtheta) R0 at dtheta = 0 (any attitude)."""
        orientation = self.orientation(x)
        if self.local(rotation):
            at, R0 = at_increment(orientation)
            F, J = absolute_control_increment(at, model, np.zeros(3), R0)
        else:
            F, J = absolute_control(orientation, model, np.zeros(3))
        dX_dx = np.zeros(F.shape + (n_params,))
        for k, (kind, c) in enumerate(self.sources):
            if kind == "x":
                dX_dx[..., c] += J["orientation"][..., k]
        return F, dX_dx, J["model_point"]


class Term:
    """One generated condition function written for every instance of one control item.

    ``blocks`` maps each block name of the generated function to its source:
    ("points", index array (N, 3) into the observations), ("vector",
    [("x", col) | ("l", index) | ("c", value), ...]) one source per
    component, or ("const", array).  ``rows`` keeps some rows only;
    ``chain`` maps the point blocks to object space by Eq. (1).
    """

    def __init__(self, name, item, blocks, rows=None, chain=None):
        self.name, self.item, self.blocks, self.rows, self.chain = name, item, blocks, rows, chain
        self.spec = conditions.spec(name)

    def evaluate(self, x, l, rotation=None):
        """(F (N, r), dF/dx (N, r, u), dF/dl (N, r, K), l indices (N, K)) of the term's N instances.

        ``rotation``: parameter columns of omega, phi, kappa whose Jacobians are
        taken with respect to the local increment (Eq. (1) terms and chains).
        """
        assembly = Assembly([self], rotation)
        F, dF_dx, dF_dl = assembly.groups[0].evaluate(x, l, assembly.transform(x, l))
        return F, dF_dx, dF_dl, assembly.groups[0].l_index

    def local(self, rotation):
        """True when this term takes its rotation as a local increment: omega, phi, kappa of Eq. (1) in the
        three ``rotation`` columns, or the levelling omega, phi in two."""
        if rotation is None:
            return False
        if len(rotation) == 2:
            return self.name in LEVEL_FORMS and self.blocks["orientation"][1] == [("x", c) for c in rotation]
        return (self.name == "absolute_control"
                and self.blocks["orientation"][1][1:4] == [("x", c) for c in rotation])

    def instances(self):
        """Number of instances: the leading shapes of the blocks' sources broadcast (1 for a single instance)."""
        shapes = []
        for bname, _, size in self.spec["blocks"]:
            kind, src = self.blocks[bname]
            shape = () if kind == "vector" else np.shape(src)      # a vector: one value per term
            shapes.append(shape if kind == "const" and size == 1 else shape[:-1])
        shape = np.broadcast_shapes(*shapes)
        return int(shape[0]) if shape else 1

    def pattern(self, rotation):
        """What decides whether terms can share one generated call: condition, rows, kinds of the sources."""
        kinds = []
        for bname, _, _ in self.spec["blocks"]:
            kind, src = self.blocks[bname]
            kinds.append((kind, self.chain is not None) if kind == "points" else
                         (kind, tuple(k for k, _ in src)) if kind == "vector" else (kind,))
        return (self.name, self.local(rotation), None if self.rows is None else tuple(self.rows), tuple(kinds))


def _generated(name, local, args):
    """(F, J) of a catalogue condition (Eq. (1) in its increment form when ``local``)."""
    with np.errstate(all="ignore"):       # degenerate geometry gives non-finite values, checked by the caller
        if not local:
            return conditions.evaluate(name, *args)
        return level_at_increment(name, *args) if name in LEVEL_FORMS else absolute_control_at_increment(*args)


def _stack(arrays, counts, shape):
    """The per-term arrays broadcast to (count,) + shape and stacked along the instances."""
    return np.concatenate([np.broadcast_to(a, (n,) + shape) for a, n in zip(arrays, counts)])


class _Group:
    """Terms of one :meth:`Term.pattern`: all their instances in one generated call, term after term.

    Built once: for each block of the generated function, where every
    instance reads it -- indices (N, 3) into l for points (and their rows in
    the stack of Eq. (1)-transformed points when chained), per component the
    columns of x or l or the constant values (N,), or the constant array --
    and the l indices (N, K) of the columns of dF/dl.
    """

    def __init__(self, terms, chained, rotation):
        first = terms[0]
        self.name, self.rows, self.blocks = first.name, first.rows, first.spec["blocks"]
        self.local = first.local(rotation)
        self.counts = [term.instances() for term in terms]
        self.sources, index = [], []
        for bname, _, size in self.blocks:
            kind = first.blocks[bname][0]
            sources = [term.blocks[bname][1] for term in terms]
            if kind == "points":
                l_index = _stack([np.asarray(s, int).reshape(-1, 3) for s in sources], self.counts, (3,))
                stacked = None if first.chain is None else _stack([c[bname] for c in chained], self.counts, ())
                self.sources.append(("points", l_index, stacked))
                index.append(l_index)
            elif kind == "vector":
                components = []
                for k, (what, _) in enumerate(first.blocks[bname][1]):
                    values = np.repeat([src[k][1] for src in sources], self.counts)
                    components.append((what, values.astype(int) if what in "xl" else values.astype(float)))
                    if what == "l":
                        index.append(values.astype(int)[:, None])
                self.sources.append(("vector", components))
            else:
                self.sources.append(("const", _stack([np.asarray(s, float) for s in sources], self.counts,
                                                     (size,) if size > 1 else ())))
        self.l_index = np.concatenate(index, axis=1) if index else np.zeros((sum(self.counts), 0), int)

    def arguments(self, x, l, transformed):
        """The generated function's arguments for all instances (Eq. (1) values of chained point blocks)."""
        args = []
        for (_, _, size), source in zip(self.blocks, self.sources):
            if source[0] == "points":
                args.append(l[source[1]] if source[2] is None else transformed[0][source[2]])
            elif source[0] == "vector":
                values = [x[v] if what == "x" else l[v] if what == "l" else v for what, v in source[1]]
                args.append(np.stack(values, axis=-1) if size > 1 else values[0])
            else:
                args.append(source[1])
        return args

    def evaluate(self, x, l, transformed):
        """(F (N, r), dF/dx (N, r, u), dF/dl (N, r, K)) of all instances; the columns of dF/dl are l_index."""
        F, J = _generated(self.name, self.local, self.arguments(x, l, transformed))
        if self.rows is not None:
            F, J = F[:, self.rows], {k: v[:, self.rows] for k, v in J.items()}
        N, r = F.shape
        dF_dx, dF_dl = np.zeros((N, r, len(x))), []
        for (bname, _, _), source in zip(self.blocks, self.sources):
            if source[0] == "points":
                Jb = J[bname]
                if source[2] is not None:                     # chain rule through X = s R x + C, Eq. (1)
                    dF_dx += np.einsum("nrk,nku->nru", Jb, transformed[1][source[2]])
                    Jb = np.einsum("nrk,nkm->nrm", Jb, transformed[2][source[2]])
                dF_dl.append(Jb if Jb.shape == (N, r, 3) else np.broadcast_to(Jb, (N, r, 3)))
            elif source[0] == "vector":
                Jb = J[bname]
                for k, (what, column) in enumerate(source[1]):
                    if what == "x":
                        np.add.at(dF_dx, (np.arange(N)[:, None], np.arange(r)[None, :], column[:, None]),
                                  Jb[..., k])
                    elif what == "l":
                        dF_dl.append(Jb[..., k:k + 1])
        return F, dF_dx, np.concatenate(dF_dl, axis=2) if dF_dl else np.zeros((N, r, 0))


class Assembly:
    """The conditions of fixed terms, their bookkeeping done once: :meth:`at` gives (F, A, B, items).

    Terms of one :meth:`Term.pattern` share one generated call (a
    :class:`_Group`), all chained model points of one chain go through the
    generated Eq. (1) ``absolute_control`` in one call, and the rows are put
    back term by term, each term's instances in order; per evaluation the
    cost is a few numpy calls per condition, not per term or instance.
    ``rotation``: the columns of omega, phi, kappa differentiated as a local
    increment (see :meth:`Chain.apply`).
    """

    def __init__(self, terms, rotation=None):
        self.terms, self.rotation = list(terms), rotation
        self.chains, chained = [], [{} for _ in self.terms]      # (chain, l index (P,)), per term its positions
        by_chain, start = {}, 0
        for t, term in enumerate(self.terms):
            if term.chain is not None:
                for bname, (kind, src) in term.blocks.items():
                    if kind == "points":
                        by_chain.setdefault(tuple(term.chain.sources), []).append((t, bname, np.asarray(src, int)))
        for members in by_chain.values():
            flat = np.concatenate([src.reshape(-1, 3) for _, _, src in members])
            self.chains.append((self.terms[members[0][0]].chain, flat))
            for t, bname, src in members:
                n = len(src.reshape(-1, 3))
                chained[t][bname] = np.arange(start, start + n)
                start += n
        groups = {}
        for t, term in enumerate(self.terms):
            groups.setdefault(term.pattern(rotation), []).append(t)
        self.members = list(groups.values())
        self.groups = [_Group([self.terms[t] for t in m], [chained[t] for t in m], rotation) for m in self.members]
        self._layout = None

    def transform(self, x, l):
        """(X (P, 3), dX/dx (P, 3, u), dX/dmodel (P, 3, 3)) of every chained model point, Eq. (1)."""
        if not self.chains:
            return None
        parts = [chain.apply(x, l[flat], len(x), self.rotation) for chain, flat in self.chains]
        return tuple(np.concatenate([p[j] for p in parts]) for j in range(3))

    def _rows(self, shapes):
        """(order of the grouped rows term by term, item of each row, rows and columns of A's entries)."""
        first_row, n_rows, rows_A, cols_A, m = {}, {}, [], [], 0
        for group, members, (N, r, K) in zip(self.groups, self.members, shapes):
            row_index = (m + np.arange(N * r)).reshape(N, r)
            rows_A.append(np.broadcast_to(row_index[:, :, None], (N, r, K)).reshape(-1))
            cols_A.append(np.broadcast_to(group.l_index[:, None, :], (N, r, K)).reshape(-1))
            for t, n in zip(members, group.counts):
                first_row[t], n_rows[t] = m, n * r
                m += n * r
        order = np.concatenate([np.arange(first_row[t], first_row[t] + n_rows[t]) for t in range(len(self.terms))]) \
            if self.terms else np.zeros(0, int)
        items = [self.terms[t].item for t in range(len(self.terms)) for _ in range(n_rows[t])]
        rows_A = np.concatenate(rows_A) if rows_A else np.zeros(0, int)
        cols_A = np.concatenate(cols_A) if cols_A else np.zeros(0, int)
        return order, items, np.argsort(order)[rows_A] if m else rows_A, cols_A, m

    def at(self, x, l, rows=None):
        """Misclosures F (m,), A = dF/dl (m, n), B = dF/dx (m, u) and the item of each row at (x, l).

        ``rows`` (bool mask over all rows) keeps a subset of the conditions.
        """
        transformed = self.transform(x, l)
        evaluated = [group.evaluate(x, l, transformed) for group in self.groups]
        shapes = [Jl.shape for _, _, Jl in evaluated]
        if self._layout is None or self._layout[0] != shapes:
            self._layout = (shapes, self._rows(shapes))
        order, items, rows_A, cols_A, m = self._layout[1]
        F = np.concatenate([F.reshape(-1) for F, _, _ in evaluated])[order] if evaluated else np.zeros(0)
        B = np.vstack([Jx.reshape(Jx.shape[0] * Jx.shape[1], len(x)) for _, Jx, _ in evaluated])[order] if evaluated \
            else np.zeros((0, len(x)))
        A = np.zeros((m, len(l)))
        if m:
            np.add.at(A, (rows_A, cols_A), np.concatenate([Jl.reshape(-1) for _, _, Jl in evaluated]))
        if rows is not None:
            keep = np.flatnonzero(rows)
            return F[keep], A[keep], B[keep], [items[k] for k in keep]
        return F, A, B, items


def assemble(terms, x, l, rows=None, rotation=None):
    """Misclosures F (m,), A = dF/dl (m, n), B = dF/dx (m, u) and the item of each row (:class:`Assembly`).

    ``rows`` (bool mask over all rows) keeps a subset of the conditions;
    ``rotation`` the columns of omega, phi, kappa differentiated as a local
    increment (see :meth:`Chain.apply`).  A caller evaluating the same terms
    again keeps one :class:`Assembly` instead.
    """
    return Assembly(terms, rotation).at(x, l, rows)


def _euler_covariance(assembly, x, l, q, rows, cols, names, context, fallback):
    """(N, Qxx, cond) of the estimates in omega, phi, kappa at the solution; ``fallback`` where singular."""
    F, A, B, items = assembly.at(x, l, rows)
    Mi = weight_of_conditions(cofactor_of_conditions(A, q), items, context)
    Bs = B[:, cols]
    N = Bs.T @ Mi @ Bs
    try:
        _, Qxx, cond = minimum_norm_solve(N, np.zeros(len(cols)), 0, [names[c] for c in cols], context)
    except NotDeterminedError:
        return fallback
    return N, Qxx, cond


@dataclass
class Adjustment:
    """Outcome of :func:`gauss_helmert`."""
    parameters: np.ndarray       # (u,) estimates (held entries at their given values)
    covariance: np.ndarray       # (u, u) covariance of the estimates (zero rows for held ones)
    residuals: np.ndarray        # (n,) v, adjusted observations l + v
    misclosure: float            # largest |F| at the solution
    redundancy: int              # conditions minus estimated (determined) parameters
    vpv: float                   # v^T P v
    sigma0: float                # a posteriori sqrt(vpv / redundancy), nan when redundancy = 0
    iterations: int
    normal_matrix: np.ndarray    # B^T (A Q A^T)^-1 B of the estimated parameters
    condition_number: float      # of the normal matrix after unit-diagonal scaling
    solved: np.ndarray           # (u,) bool: estimated (True) or held (False)
    conditions: int


def _names_of(rows, items):
    names = list(dict.fromkeys(items[r].name if hasattr(items[r], "name") else str(items[r]) for r in rows))
    return ", ".join(repr(n) for n in names)


def cofactor_of_conditions(A, q):
    """A Q A^T, Q = diag(q), the cofactor matrix of the conditions.

    The sequential problems are small (tens to hundreds of conditions): a
    multi-threaded BLAS product there costs more in starting its threads
    than in arithmetic on a busy machine, so small ones are summed by
    einsum in one thread.  Larger ones are sparse (a condition involves
    the few observations of one instance): their products are summed over
    the observations two conditions share (:func:`_sparse_cofactor`).
    """
    if A.shape[0] ** 2 * A.shape[1] <= 2e7:
        return np.einsum("ik,jk->ij", A * q, A)
    return _sparse_cofactor(A, q)


SPARSE_PAIRS = 10_000_000      # at most this many products summed sparsely (their index arrays fit in memory)


def _sparse_cofactor(A, q):
    """A Q A^T summed observation by observation: q_k A_ik A_jk of every pair (i, j) of conditions involving k.

    Falls back to the dense product when the pairs would outnumber the
    dense product's terms or SPARSE_PAIRS (observations in very many conditions).
    """
    m = A.shape[0]
    k, i = np.nonzero(A.T)                          # the entries (i, k) of A, observation by observation
    counts = np.bincount(k, minlength=A.shape[1])
    per = counts[k]                                 # conditions sharing each entry's observation
    if int(per.sum()) > min(A.size * m // 8, SPARSE_PAIRS):
        return (A * q) @ A.T
    left = np.repeat(np.arange(len(k)), per)        # each entry with every entry of its observation
    first = np.cumsum(counts)[k] - per              # the first entry of that observation
    right = np.repeat(first, per) + np.arange(len(left)) - np.repeat(np.cumsum(per) - per, per)
    products = (A[i, k] * q[k])[left] * A[i[right], k[right]]
    return np.bincount(i[left] * m + i[right], weights=products, minlength=m * m).reshape(m, m)


def condition_blocks(M):
    """Index arrays of the independent blocks of a symmetric M (rows linked by a non-zero entry), by size.

    Conditions of different control items rarely share an observation, so
    A Q A^T is block diagonal up to a permutation; its blocks are
    decomposed as batches of equal size instead of one dense m x m problem.
    """
    m = len(M)
    linked = M != 0
    labels = np.arange(m)
    while True:                                 # the smallest row index of each block, by propagation
        new = np.minimum(labels, np.where(linked, labels[None, :], m).min(axis=1))
        new = new[new]
        if np.array_equal(new, labels):
            break
        labels = new
    blocks = {}
    for lab in np.unique(labels):
        idx = np.flatnonzero(labels == lab)
        blocks.setdefault(len(idx), []).append(idx)
    return [np.array(group) for group in blocks.values()]


def block_eigh(M):
    """(w ascending, V) of a symmetric M as np.linalg.eigh, computed block by block (:func:`condition_blocks`)."""
    m = len(M)
    w, V, col = np.empty(m), np.zeros((m, m)), 0
    for idx in condition_blocks(M):
        wb, Vb = np.linalg.eigh(M[idx[:, :, None], idx[:, None, :]])
        for b in range(len(idx)):
            size = idx.shape[1]
            w[col:col + size] = wb[b]
            V[idx[b], col:col + size] = Vb[b]
            col += size
    order = np.argsort(w, kind="stable")
    return w[order], V[:, order]


def weight_of_conditions(M, items, context):
    """(A Q A^T)^-1, with a clear error when some conditions carry no error or are dependent.

    Unit-free: a condition without error has a zero diagonal (its conditions differ in units, a
    diagonal cannot be compared with another's); dependence is judged on D M D with a unit diagonal.
    """
    d = np.diag(M)
    bad = np.flatnonzero(~(d > 0))
    if bad.size:
        raise AdjustmentError(f"{context}: conditions of {_names_of(bad, items)} involve no observation "
                              "with a standard deviation (give the model sigma or the value's sigma)")
    Ds = 1.0 / np.sqrt(d)
    S = M * Ds[:, None] * Ds[None, :]
    inverse = np.zeros_like(M)
    for idx in condition_blocks(S):             # the blocks in batches of equal size
        w, V = np.linalg.eigh(S[idx[:, :, None], idx[:, None, :]])
        dependent = np.flatnonzero(w[:, 0] <= 1e-12 * w[:, -1])
        if dependent.size:
            b = dependent[0]
            rows = idx[b][np.abs(V[b, :, 0]) > 1e-3]
            raise AdjustmentError(f"{context}: the conditions of {_names_of(rows, items)} are dependent "
                                  "(the same condition given twice?)")
        inverse[idx[:, :, None], idx[:, None, :]] = (V / w[:, None, :]) @ np.swapaxes(V, 1, 2)
    return inverse * Ds[:, None] * Ds[None, :]


def gauss_helmert(terms, x0, observations, solve=None, nullity=0, names=None, context="adjustment",
                  max_iterations=60, tolerance=1e-12, rows=None, rotation=None, assemble_at=None):
    """Iterated Gauss-Helmert adjustment of the conditions F(x, l) = 0.

    At each iteration, with A = dF/dl and B = dF/dx at the current
    estimates (x, l + v), the linearized conditions A v + B dx + w = 0 with
    w = F - A v are solved by

        M = A Q A^T,  N = B^T M^-1 B,  dx = -N^-1 B^T M^-1 w,
        k = -M^-1 (B dx + w),  v = Q A^T k,

    Q the diagonal cofactor (variances) of l.  ``solve`` (bool mask) picks
    the estimated parameters, the others are held at x0.  ``nullity`` > 0
    solves a known rank defect by the minimum-norm step (used only to
    measure the fit of undetermined problems).  ``rows`` (bool mask over
    the assembled conditions) keeps some conditions only, e.g. to drop ones
    that repeat others.  ``rotation`` (three columns: omega, phi, kappa of
    Eq. (1); or two: the levelling omega, phi of R_phi R_omega, Eq. (15)-(22))
    steps the rotation as a local increment, R <- R(dtheta) R0,
    whose Jacobian has full rank at every attitude (also at phi = +-90
    degrees), when all three are estimated and nullity is 0; the
    covariance is then that of (omega, phi, kappa) at the solution, or of
    dtheta where omega, phi, kappa are singular (phi = +-90 degrees).
    ``assemble_at`` (x, v) -> (F, A, B, items), optional: the evaluation of
    the conditions at the solution, for a caller that keeps (memoizes) it.

    Raises AdjustmentError (no observational error, dependent conditions,
    no convergence) or NotDeterminedError (singular normal equations), with
    ``context`` and the item names in the message.
    """
    x = np.array(x0, dtype=float)
    names = names or [f"x{k}" for k in range(len(x))]
    solve = np.ones(len(x), bool) if solve is None else np.asarray(solve, bool)
    l, q = observations.values, observations.variances
    v = np.zeros_like(l)
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(l))):
        raise AdjustmentError(f"{context}: non-finite initial values or observations")
    cols = np.flatnonzero(solve)
    local = None
    if rotation is not None and nullity == 0 and solve[list(rotation)].all():
        local = tuple(int(c) for c in rotation)
    stepped = Assembly(terms, local)                   # the bookkeeping once, not per step
    at_solution = stepped if local is None else Assembly(terms)
    for iteration in range(1, max_iterations + 1):
        F, A, B, items = stepped.at(x, l + v, rows)
        if not (np.all(np.isfinite(F)) and np.all(np.isfinite(A)) and np.all(np.isfinite(B))):
            raise AdjustmentError(f"{context}: the conditions cannot be evaluated (degenerate geometry)")
        w = F - A @ v
        Mi = weight_of_conditions(cofactor_of_conditions(A, q), items, context)
        Bs = B[:, cols]
        N = Bs.T @ Mi @ Bs
        dx, Qxx, cond = minimum_norm_solve(N, -Bs.T @ Mi @ w, nullity, [names[c] for c in cols], context)
        k = -Mi @ (Bs @ dx + w)
        v_new = q * (A.T @ k)
        x = rotation_step(x, cols, dx, local)
        change = np.max(np.abs(dx) / (1.0 + np.abs(x[cols])), initial=0.0)
        dv = np.max(np.abs(v_new - v), initial=0.0) / (1.0 + np.max(np.abs(l), initial=0.0))
        v = v_new
        if change < tolerance and dv < tolerance:
            break
    else:
        raise AdjustmentError(f"{context}: the iterations did not converge in {max_iterations} steps "
                              f"(last step {change:.1e}); check the control for blunders")
    if local is not None:                  # the covariance of omega, phi, kappa where they are regular
        N, Qxx, cond = _euler_covariance(at_solution, x, l + v, q, rows, cols, names, context, (N, Qxx, cond))
    F = at_solution.at(x, l + v, rows)[0] if assemble_at is None else assemble_at(x, v)[0]
    m = len(F)
    redundancy = m - (len(cols) - nullity)
    vpv = float(np.sum(np.where(q > 0, v * v / np.where(q > 0, q, 1.0), 0.0)))
    cov = np.zeros((len(x), len(x)))
    cov[np.ix_(cols, cols)] = Qxx
    return Adjustment(parameters=x, covariance=cov, residuals=v,
                      misclosure=float(np.max(np.abs(F), initial=0.0)), redundancy=int(redundancy),
                      vpv=vpv, sigma0=a_posteriori_sigma0(vpv, redundancy),
                      iterations=iteration, normal_matrix=N, condition_number=float(cond),
                      solved=solve.copy(), conditions=m)
