"""Assembly and solution of the bordered normal equations: the reduction to the photos.

The normal equations of every observed term and the rows of every
constraint (photolib.leastsquares.terms, in the order of photolib.leastsquares.layout) are
accumulated as the bordered system of the paper's appendix::

    [ N  C^T ] [dx]   [ -B^T W w ]
    [ C   0  ] [ k ] = [ -F       ].

:class:`ReducedSolution` eliminates each group block M_g (points, shape
parameters and multipliers of local constraints), leaving the reduced
normal equations for the photos and the global multipliers::

    S = [N_yy  C_y^T; C_y  0] - sum_g K_g^T M_g^-1 K_g,

so the cost grows linearly with the number of points.  The sum is taken
as dense matrix products over pieces of groups that observe few photos
(:func:`_subtract_coupling`).  Above ITERATIVE_PHOTOS photos S is not
formed: the reduced system is solved by projected conjugate gradients with
matrix-free products S v (photolib.leastsquares.pcg); then blocks of the inverse
(the statistics) are not available.
:class:`DenseSolution` solves the whole bordered system at once (a
reference for tiny problems and tests).  Both give blocks of the inverse,
the cofactor matrix Q_xx, through ``cofactor(r, c)``.

Whether a block is singular, and why, is decided on a unit-free form of it,
the same for any length unit, any size of the network and any uniform
change of the sigmas (photolib.leastsquares.singularity); the solves use the same
scaling.
"""
from dataclasses import dataclass

import numpy as np

from .errors import ConstraintConflictError, SingularSystemError
from .layout import Ref
from .linalg import bordered_scale, equilibrated_condition, scaled_condition, scaled_inverse
from .pcg import ReducedOperator, preconditioner, projected_pcg
from .singularity import CONDITION_LIMIT, global_conflict, singular_group
from .terms import SIZES, Unknown, matvec as _mv

__all__ = ["ITERATIVE_PHOTOS", "ReducedSolution", "DenseSolution", "solve_reduced", "solve_dense"]

#: above this many photos the reduced camera system is solved by conjugate gradients (photolib.leastsquares.pcg)
ITERATIVE_PHOTOS = 500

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
        self.n = int(layout.group_dim.sum()) + 6 * layout.n_slots + n_global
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
    padding = L.padding()                  # unused columns of the camera slots: dx = 0 there
    if len(padding):
        sink.add(Ref("y", padding, 1, photo=padding // 6, column=0), Ref("y", padding, 1, photo=padding // 6,
                 column=0), np.ones((len(padding), 1, 1)))
    if global_rows is not None:
        n_static = L.n_global
        offset = n_static
        for gr in global_rows:
            for unknown, coeff in gr.blocks:
                rows = Ref("k", np.full(len(unknown.index), offset), gr.n_rows)
                _add_constraint(sink, rows, L.ref(unknown), coeff)
            if gr.rhs is not None:
                sink.add_rhs(Ref("k", np.array([offset]), gr.n_rows), np.asarray(gr.rhs)[None, :])
            offset += gr.n_rows


def _add_constraint(sink, rows, col, C):
    """Constraint rows C (N, r, size) on block ``col``: C and C^T in the bordered matrix."""
    if sink.wants(rows, col):
        sink.add(rows, col, C)
    if sink.wants(col, rows):
        sink.add(col, rows, np.swapaxes(C, 1, 2))


# ----------------------------------------------------------------------------
# solving


def _chunks(groups, d, w, budget=3_000_000):
    per = max(1, budget // max(1, (6 * w) ** 2 + d * d + d * 6 * w))
    for start in range(0, len(groups), per):
        yield groups[start:start + per]


def _subtract_coupling(S_yy, L, e, K):
    """S_yy -= sum_g K_g^T M_g^-1 K_g of one class of groups, as dense products of pieces of groups.

    The groups are sorted by their first photo and taken a few hundred at a
    time: the photos a piece observes are few, so its K and X = M^-1 K are
    small dense matrices over those photos and K^T X one matrix product
    (BLAS) added into their rows and columns of S_yy.
    """
    n, d, w = len(e.groups), e.d, e.w
    photo = L.slot_photo[e.groups, :w]
    order = np.argsort(photo[:, 0], kind="stable")
    size = max(1, 768 // d)
    for start in range(0, n, size):
        rows = order[start:start + size]
        photos, local = np.unique(photo[rows], return_inverse=True)
        m, width = len(rows), 6 * len(photos)
        columns = (6 * local.reshape(m, w)[:, :, None] + np.arange(6)).reshape(m, 1, 6 * w)
        index = (np.arange(m)[:, None, None], np.arange(d)[None, :, None], columns)
        Kd, Xd = np.zeros((m, d, width)), np.zeros((m, d, width))
        Kd[index], Xd[index] = K[rows], e.X[rows]
        address = (6 * photos[:, None] + np.arange(6)).reshape(-1)
        S_yy[np.ix_(address, address)] -= Kd.reshape(m * d, width).T @ Xd.reshape(m * d, width)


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
    scale: np.ndarray             # (n, d)      the unit-free scaling of M_g (bordered_scale)
    K: np.ndarray = None          # (n, d, 6w)  the coupling K_g, kept by the iterative solver only


class ReducedSolution:
    """Solution of the bordered normal equations by the reduction to the photos.

    Holds the eliminated group blocks, the reduced matrix S and its solution;
    :meth:`cofactor` returns blocks of the inverse (the cofactor matrix Q_xx)
    for statistics.
    """

    def __init__(self, lin, global_rows, describe_singular=None, iterative=None):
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
        y_scale = bordered_scale(S_yy)                  # Jacobi on N_yy (before the elimination)
        k_norm2 = np.sum((S_ky * y_scale[None, :]) ** 2, axis=1)
        self.rhs_global = bk.copy()                      # -F of the global rows (for messages)
        self.eliminations = []
        self.iterative = self._choose_iterative(iterative, B)
        for d, w, groups in L.classes:
            for part in _chunks(groups, d, w):
                e, K = self._eliminate(part, d, w, B)
                idx = e.addr
                Kt = np.swapaxes(K, 1, 2)
                if self.iterative:                          # S is never formed: products S v (photolib.leastsquares.pcg)
                    e.K = K
                else:
                    _subtract_coupling(S_yy, L, e, K)
                by -= np.bincount(idx.reshape(-1), _mv(Kt, e.t).reshape(-1),
                                  minlength=self.ny)
                if self.nk:
                    Kk = self._Kk(part, d, B)
                    KtV = Kt @ e.V
                    flat = (idx[:, :, None] * self.nk + np.arange(self.nk)).reshape(-1)
                    S_yk -= np.bincount(flat, KtV.reshape(-1), minlength=self.ny * self.nk).reshape(self.ny, self.nk)
                    S_kk -= np.einsum("ndk,ndl->kl", Kk, e.V, optimize=True)
                    observed = np.diagonal(B["M"][L.m_off[part][:, None] + np.arange(d * d)[None, :]]
                                           .reshape(len(part), d, d), axis1=1, axis2=2) > 0
                    k_norm2 += np.einsum("ndk,nd->k", Kk ** 2, np.where(observed, e.scale, 0.0) ** 2)
                    bk -= np.einsum("ndk,nd->k", Kk, e.t)
                self.eliminations.append(e)
        keep = np.r_[0:6 * L.n_slots, self.ny:n]           # drop the dummy slot
        self.keep = keep
        self.global_rows = global_rows or []
        if self.iterative:
            self._solve_iterative(S_yy, S_yk, S_kk, by, bk)
            return
        full = np.block([[S_yy, S_yk], [S_yk.T, S_kk]])
        self.S = full[np.ix_(keep, keep)]
        self.b = np.concatenate([by, bk])[keep]
        # the global rows to unit norm over the scaled unknowns, as in bordered_scale of the whole system
        k_scale = np.where(k_norm2 > 0, 1.0 / np.sqrt(np.where(k_norm2 > 0, k_norm2, 1.0)), 1.0)
        scale = np.concatenate([np.where(y_scale > 0, y_scale, 1.0), k_scale])[keep]
        self.scale = scale
        self.condition = float(scaled_condition(self.S, scale))
        if not np.isfinite(self.condition) or self.condition > CONDITION_LIMIT:
            message = describe_singular(self) if describe_singular else ""
            if isinstance(message, ConstraintConflictError):
                raise message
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

    def _choose_iterative(self, iterative, B):
        """Conjugate gradients above ITERATIVE_PHOTOS photos (or when asked), when no global row is on a group."""
        on_groups = bool(np.any(B["Kk"]))
        if self.L.n_cameras:
            if iterative:
                raise ValueError("the iterative reduced solve does not take cameras under self-calibration")
            return False
        if iterative and on_groups:
            raise ValueError("the iterative reduced solve needs global constraint rows on photos only; this network "
                             "has global rows on points or shapes (inner constraints?): use the dense reduced solve")
        if iterative is None:
            return self.L.n_photos > ITERATIVE_PHOTOS and not on_groups
        return bool(iterative)

    def _solve_iterative(self, N_yy, S_yk, S_kk, by, bk):
        """The photo corrections and global multipliers by projected PCG (photolib.leastsquares.pcg); S is not formed,
        so its condition is not known (nan) and blocks of its inverse are not available."""
        L, ny = self.L, 6 * self.L.n_photos
        operator = ReducedOperator(N_yy[:ny, :ny], self.eliminations, L.n_photos)
        rows = S_yk[:ny].T                              # the global rows on the photos: C
        y, k, self.pcg_iterations = projected_pcg(operator.matvec, preconditioner(operator, rows), rows, by[:ny], bk)
        self.S, self.b, self.scale, self.condition = None, None, None, float("nan")
        self.r = np.zeros(self.ny + self.nk)
        self.r[:ny], self.r[self.ny:] = y, k
        self.dy = self.r[:ny].reshape(-1, 6)
        self.k_global = self.r[self.ny:]
        self._back_substitute()
        self._Sinv = None
        self._Qzz = self._Qzy = None

    def global_conflict(self, direction):
        """The ConstraintConflictError of a dependency in ``direction`` (photolib.leastsquares.singularity)."""
        return global_conflict(self, direction)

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
        u = L.group_unknowns[part][:, None]
        column = np.arange(d)[None, :]
        shapes = (column < u) & (column >= u - L.group_shape_unknowns[part][:, None])
        cond, scale = equilibrated_condition(M, shapes)
        bad = ~np.isfinite(cond) | (cond > CONDITION_LIMIT)
        if bad.any():
            first = np.flatnonzero(bad)[0]
            raise singular_group(self.lin, int(part[first]), M[first], scale[first], cond[first])
        Minv = scaled_inverse(M, scale)
        K = self._K(part, d, w, B)
        bg = B["bg"][L.b_off[part][:, None] + np.arange(d)[None, :]]
        X = Minv @ K
        V = Minv @ self._Kk(part, d, B) if self.nk else np.zeros((len(part), d, 0))
        t = _mv(Minv, bg)
        addr = (6 * L.slot_photo[part, :w][:, :, None] + np.arange(6)[None, None, :]).reshape(len(part), 6 * w)
        return _Elimination(part, d, w, Minv, X, V, t, addr, scale), K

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
        """(d photos (P, 6), d points (M, 3), d shapes (S, W), d cameras (C, 8))."""
        L = self.L
        points = self.correction(Unknown("point", np.arange(L.n_points))) if L.n_points else np.zeros((0, 3))
        return self.dy, points, L.shape_corrections(self.correction), _camera_corrections(self)

    @property
    def Sinv(self):
        """Inverse of the reduced matrix, with zero rows for the dummy photo (full reduced addresses)."""
        if self.iterative:
            raise ValueError(f"blocks of the cofactor matrix need the inverse of the reduced camera system, which "
                             f"the iterative solve of {self.L.n_photos} photos does not form (above "
                             f"ITERATIVE_PHOTOS = {ITERATIVE_PHOTOS} photos): statistics are not available")
        if self._Sinv is None:
            n = self.ny + self.nk
            inv = np.zeros((n, n))
            inv[np.ix_(self.keep, self.keep)] = scaled_inverse(self.S, self.scale)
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
            key = r.group * (L.n_slots + 1) + c.photo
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
        L = self.L
        shapes = np.zeros(len(self.rhs), dtype=bool)
        for block in L.shape_blocks:
            shapes[L.full_address(L.ref(block))[:, None] + np.arange(block.size)] = True
        self.condition, scale = equilibrated_condition(self.matrix, shapes)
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
        for kind, n in (("photo", L.n_photos), ("point", L.n_points)):
            out.append(self.correction(Unknown(kind, np.arange(n))) if n else np.zeros((0, SIZES[kind])))
        return tuple(out) + (L.shape_corrections(self.correction), _camera_corrections(self))

    def cofactor(self, r, c):
        if self._inverse is None:
            self._inverse = scaled_inverse(self.matrix, self._scale)
        ra = self.L.full_address(r)[:, None, None] + np.arange(r.size)[None, :, None]
        ca = self.L.full_address(c)[:, None, None] + np.arange(c.size)[None, None, :]
        return self._inverse[ra, ca]


def _camera_corrections(solution):
    """The corrections (C, 8) of the cameras under self-calibration."""
    n = solution.L.n_cameras
    return solution.correction(Unknown("camera", np.arange(n))) if n else np.zeros((0, SIZES["camera"]))


def solve_reduced(lin, global_rows=None):
    """One reduced solve of a linearization (see :class:`ReducedSolution`)."""
    return ReducedSolution(lin, global_rows or [])


def solve_dense(lin, global_rows=None):
    """One dense solve of a linearization (see :class:`DenseSolution`)."""
    return DenseSolution(lin, global_rows or [])
