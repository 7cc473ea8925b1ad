"""Singular bordered normal equations: a unit-free test, and why (photolib.leastsquares.reduction uses it).

Whether a block [N C^T; C 0] of the bordered system is singular must not
depend on the length unit, on the size of the network or on a uniform
change of the sigmas.  :func:`~photolib.leastsquares.linalg.bordered_scale` gives the symmetric scaling D
(Jacobi on N, constraint rows of unit norm) under which D M D is the same in
all these cases; its condition number is tested against
:data:`CONDITION_LIMIT`, and the solves use the same D.  A singular block is
then either dependent constraint rows (redundant or contradictory: a
:class:`ConstraintConflictError` naming the items whose rows take part) or
unknowns the observations do not determine (:func:`_dependent_rows` tells
which, :func:`singular_group` and :func:`global_conflict` word it).
"""
import numpy as np

from .errors import ConstraintConflictError, SingularSystemError
from .terms import matvec as _mv

__all__ = ["CONDITION_LIMIT", "global_conflict"]

CONDITION_LIMIT = 1e12          # condition number of the unit-free D M D (bordered_scale) treated as singular


def _group_rows(lin, group):
    """(term index, instance) of every constraint row of a group block, in the block's row order."""
    L = lin.layout
    owner = np.zeros((L.group_rows[group], 2), dtype=int)
    for t, lt in enumerate(lin.terms):
        kind, base, groups = L.term_rows[t] or (None, None, None)
        if lt.W is None and kind == "g":
            for n in np.flatnonzero(groups == group):
                owner[base[n]:base[n] + lt.F.shape[1]] = (t, n)
    return owner


def _dependent_rows(C, N):
    """Which of the two ways a scaled bordered block [N C^T; C 0] is singular (unit-free).

    Returns (dependency, weights, smallest): ``dependency`` True when the
    constraint rows depend on each other (a combination of the rows of C,
    each normalized, vanishes: its squared smallest singular value relative
    to the largest is below the determinedness of the unknowns), False when
    the unknowns are not determined (N projected on the null space of C,
    Z^T N Z, has a near-zero eigenvalue relative to the largest of N);
    ``weights`` (rows, k) the combinations of the normalized rows that
    vanish (left singular vectors), ``smallest`` the smallest singular value.
    """
    m, u = C.shape
    rows = C / np.maximum(np.linalg.norm(C, axis=1, keepdims=True), 1e-300)
    U, s, Vt = np.linalg.svd(rows)
    s_all = np.concatenate([s, np.zeros(max(0, m - u))])         # more rows than unknowns: dependent
    ratio2 = (s_all / max(s_all[0], 1e-300)) ** 2
    if m < u:
        Z = Vt[m:].T
        lam = np.linalg.eigvalsh(Z.T @ N @ Z)
        determined = max(lam[0], 0.0) / max(np.linalg.eigvalsh(N)[-1], 1e-300)
    else:
        determined = np.inf
    weak = ratio2 < min(determined, 1.0 / CONDITION_LIMIT)
    weak[-1] = True
    return bool(ratio2[-1] < determined), U[:, weak], float(s_all[-1] / max(s_all[0], 1e-300))


def singular_group(lin, group, M, scale, condition):
    """The error for a singular group block: dependent (redundant or contradictory) constraints, or
    undetermined points, decided on the unit-free block D M D (:func:`_dependent_rows`)."""
    L, P = lin.layout, lin.parameters
    points, shapes = L.members(group)
    names = [repr(P.name("point", p)) for p in points]
    u = L.group_unknowns[group]
    owner = _group_rows(lin, group)
    items = sorted({lin.terms[t].term.labels[n] for t, n in owner})
    Me = M * scale[:, None] * scale[None, :]
    if u < len(M):
        dependency, weights, smallest = _dependent_rows(Me[u:, :u], Me[:u, :u])
        if dependency:
            involved = np.flatnonzero(np.max(np.abs(weights), axis=1) > 0.1 * np.abs(weights).max())
            return _conflict(lin, owner[involved], f"smallest singular value {smallest:.1e} of their unit-free "
                             f"rows; condition {condition:.1e} of the unit-free normal equations, above "
                             f"{CONDITION_LIMIT:.0e}")
    if len(shapes) and u == len(M):
        return SingularSystemError(f"shape {P.name('shape', shapes[0])!r} has no condition")
    what = f"point {names[0]}" if len(names) == 1 else f"points {', '.join(names)}"
    if items:
        what += f" (with {', '.join(map(repr, items))})"
    return SingularSystemError(f"{what} not determined: the rays do not intersect well enough "
                               "(too few photos, or a too small intersection angle) for the constraints given "
                               f"(condition {condition:.1e} of the unit-free normal equations of these points, "
                               f"above {CONDITION_LIMIT:.0e})")


def _conflict(lin, rows, evidence, extra=()):
    """ConstraintConflictError naming the control items (and points) of the dependent ``rows``
    ((term, instance) pairs) and, from ``extra``, global rows by label."""
    P = lin.parameters
    items, points = [], []
    for t, n in rows:
        term = lin.terms[t].term
        items.append(term.labels[n])
        for unknown in term.unknowns:
            if unknown.kind in ("point", "photo"):
                points.append(P.name(unknown.kind, unknown.index[n]))
    items = sorted(set(items) | set(extra))
    points = list(dict.fromkeys(points))
    on = f" on {', '.join(map(repr, points))}" if points else ""
    return ConstraintConflictError(
        f"constraints {', '.join(map(repr, items))}{on} are redundant or contradict each other: a combination "
        f"of their rows vanishes ({evidence}); remove or correct one")


def global_conflict(solution, direction):
    """ConstraintConflictError naming the constraint rows in a near-null ``direction`` of the
    unit-free D S D of a ReducedSolution (photos, then global multipliers) whose weight is not
    negligible: the global rows (constraints on photos, datum rows) and, recovered by
    back-substitution, the local rows of the eliminated groups that take part."""
    L, lin = solution.L, solution.lin
    full = np.zeros(solution.ny + solution.nk)
    full[solution.keep] = direction * solution.scale
    y, k = full[:solution.ny], full[solution.ny:]
    owner = []                                   # (term, instance) of every global row, in row order
    for t, rows in enumerate(L.term_rows):
        if rows is not None and rows[0] == "k":
            owner += [(t, n) for n in range(len(rows[1])) for _ in range(lin.terms[t].F.shape[1])]
    labels = [None] * len(owner) + [gr.label for gr in solution.global_rows for _ in range(gr.n_rows)]
    owner += [None] * (len(labels) - len(owner))
    weights = [np.abs(direction[6 * L.n_slots:])]
    local = []                                   # (group, row in the group's constraint rows)
    for e in solution.eliminations:
        z = -(_mv(e.X, y[e.addr]) + (e.V @ k if solution.nk else 0.0)) / e.scale
        u = L.group_unknowns[e.groups][:, None]
        rows = np.arange(e.d)[None, :] >= u
        g, r = np.nonzero(rows)
        local += [(int(e.groups[a]), int(b - u[a, 0])) for a, b in zip(g, r)]
        weights.append(np.abs(z[g, r]))
    weights = np.concatenate(weights)
    big = weights > 0.1 * weights.max()
    n_global = len(owner)
    rows = [owner[i] for i in np.flatnonzero(big[:n_global]) if owner[i] is not None]
    extra = [labels[i] for i in np.flatnonzero(big[:n_global]) if labels[i] is not None]
    for group in sorted({local[i][0] for i in np.flatnonzero(big[n_global:])}):
        group_owner = _group_rows(lin, group)
        rows += [tuple(group_owner[local[i][1]]) for i in np.flatnonzero(big[n_global:]) if local[i][0] == group]
    return _conflict(lin, rows, f"condition {solution.condition:.1e} of the unit-free reduced normal equations, "
                                f"above {CONDITION_LIMIT:.0e}, along a combination of their multipliers", extra)
