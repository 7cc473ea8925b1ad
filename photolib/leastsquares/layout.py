"""The ordering of the unknowns for the reduction: groups of points, constraint rows, photo slots.

Object points tied together by relative control (a plane, a shape, an
observed angle) form a *group* with their shape parameters and the rows of
their local constraints; every other point is a group of its own.  The
photos observing a group are its *slots*.  Groups of equal size and equal
number of slots are stored contiguously, so that photolib.leastsquares.reduction
eliminates them together with batched linear algebra.

Cameras under self-calibration are global blocks next to the photos: camera
c takes the two slots P + 2c, P + 2c + 1 of six columns after the P photos
(its eight parameters, then four padding columns that carry a unit diagonal,
:meth:`Layout.padding`), so the reduction treats them as it treats photos:
a group observed through camera c has both of its slots.
"""
from dataclasses import dataclass

import numpy as np

from .. import conditions
from .terms import GLOBAL_KINDS, SIZES, Unknown

__all__ = ["Layout", "CAMERA_SLOTS"]

CAMERA_SLOTS = -(-SIZES["camera"] // 6)      # slots of six columns that hold a camera's parameters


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
class Ref:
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
    points (3 each), shapes (their parameters each) and the rows of its local
    constraints.
    Exact terms whose instances touch a photo become global rows.
    """

    def __init__(self, parameters, terms):
        self.n_photos = len(parameters.photos)
        self.n_cameras = len(parameters.cameras)
        #: global slots of six columns: the photos, then CAMERA_SLOTS per camera
        self.n_slots = self.n_photos + CAMERA_SLOTS * self.n_cameras
        n_points, n_shapes = len(parameters.points), len(parameters.shapes)
        self.n_points, self.n_shapes = n_points, n_shapes
        self.shape_sizes, self.shape_width = parameters.shape_sizes, parameters.shapes.shape[1]
        #: the Unknowns of all shape parameters, one per shape size
        self.shape_blocks = [parameters.block("shape", np.flatnonzero(self.shape_sizes == size))
                             for size in np.unique(self.shape_sizes)]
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
                touches_photo |= u.kind in GLOBAL_KINDS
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
            nodes = [self._node(u) for u in term.unknowns if u.kind not in GLOBAL_KINDS]
            if len(nodes) > 1:
                uf.union_rows(np.column_stack(nodes))
        _, group = np.unique(uf.roots(), return_inverse=True)
        self.node_group = group.reshape(-1)
        self.n_groups = int(group.max()) + 1 if len(group) else 0
        # local offsets: points first (3 each), then shapes (their parameters each), in index order
        size = np.r_[np.full(n_points, 3), self.shape_sizes].astype(int)
        order = np.lexsort((np.arange(len(size)), np.arange(len(size)) >= n_points, self.node_group))
        before = np.cumsum(size[order]) - size[order]                  # unknowns before, in storage order
        first = np.searchsorted(self.node_group[order], np.arange(self.n_groups))
        self.node_local = np.empty(len(size), dtype=int)
        self.node_local[order] = before - before[first][self.node_group[order]]
        self.group_unknowns = np.bincount(self.node_group, weights=size, minlength=self.n_groups).astype(int)
        #: the shape parameters of each group (the last of its unknowns)
        self.group_shape_unknowns = np.bincount(self.node_group[n_points:], weights=self.shape_sizes,
                                                minlength=self.n_groups).astype(int)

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
            if any(u.kind in GLOBAL_KINDS for u in term.unknowns):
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
        P1 = self.n_slots + 1
        for term in self.terms:
            photos = [u for u in term.unknowns if u.kind in GLOBAL_KINDS]
            others = [u for u in term.unknowns if u.kind not in GLOBAL_KINDS]
            if term.exact or not photos or not others:
                continue
            g = self.node_group[self._node(others[0])]
            for u in photos:
                for slot in self.global_slots(u):
                    keys.append(g * P1 + slot)
        keys = np.unique(np.concatenate(keys)) if keys else np.zeros(0, dtype=int)
        self.slot_keys = keys
        group_of_key = keys // P1
        counts = np.bincount(group_of_key, minlength=self.n_groups)
        self.group_slots = counts
        self.slot_start = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(int)

    def slot(self, group, photo):
        """Slot of ``photo`` among the photos of ``group`` (arrays)."""
        key = group * (self.n_slots + 1) + photo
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
        # photos (global slots) of the slots, padded with the dummy slot n_slots
        self.slot_photo = np.full((self.n_groups, int(width.max()) if self.n_groups else 1), self.n_slots)
        g_of_key = self.slot_keys // (self.n_slots + 1)
        self.slot_photo[g_of_key, np.arange(len(self.slot_keys)) - self.slot_start[g_of_key]] = \
            self.slot_keys % (self.n_slots + 1)
        self.classes = []                         # (d, w, groups in storage order)
        if self.n_groups:
            change = np.flatnonzero((np.diff(d) != 0) | (np.diff(w) != 0)) + 1
            for part in np.split(np.arange(self.n_groups), change):
                self.classes.append((int(d[part[0]]), int(w[part[0]]), order[part]))

    # -- references ---------------------------------------------------------

    @property
    def n_reduced_photos(self):
        return 6 * (self.n_slots + 1)            # with the dummy slot used for padding

    def global_slots(self, unknown):
        """The global slots of a photo or camera Unknown: arrays, one per slot it spans."""
        if unknown.kind == "photo":
            return [unknown.index]
        first = self.n_photos + CAMERA_SLOTS * unknown.index
        return [first + s for s in range(CAMERA_SLOTS)]

    def padding(self):
        """Reduced addresses of the unused columns of the cameras' last slots (a unit diagonal)."""
        first = 6 * self.n_photos + 6 * CAMERA_SLOTS * np.arange(self.n_cameras)
        return (first[:, None] + np.arange(SIZES["camera"], 6 * CAMERA_SLOTS)[None, :]).reshape(-1)

    def ref(self, unknown):
        """The Ref of an Unknown block."""
        if unknown.kind in GLOBAL_KINDS:
            slot = self.global_slots(unknown)[0]
            return Ref("y", 6 * slot + unknown.columns[0], unknown.size, photo=slot, column=unknown.columns[0])
        node = self._node(unknown)
        return Ref("g", self.node_local[node] + unknown.columns[0], unknown.size, group=self.node_group[node])

    def row_ref(self, term_index, n_rows):
        kind, base, groups = self.term_rows[term_index]
        if kind == "k":
            return Ref("k", base, n_rows)
        return Ref("g", self.group_unknowns[groups] + base, n_rows, group=groups)

    def shape_corrections(self, correction):
        """The corrections (S, W) of every shape from ``correction(Unknown)`` of a solution (zeros after each)."""
        out = np.zeros((self.n_shapes, self.shape_width))
        for block in self.shape_blocks:
            out[block.index, :block.size] = correction(block)
        return out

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
        return total_groups + 6 * self.n_slots + ref.base
