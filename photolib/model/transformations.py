"""The seven similarity transformations of Eq. (1) and the words for a space of them.

Both systems ask which of the seven transformations -- scale, three
rotations, three translations -- their control leaves free: the datum
analysis of the simultaneous system (the free transformations of the
bundle) and the determinability of the sequential system (the free
directions of the seven parameters).  Both describe that space with
:func:`in_words`, in one vocabulary: the elementary transformations are
named as in :data:`TRANSFORMATIONS` (also the datum analysis' status
keys), every other direction by its axis and the point its axis passes
through.

A space is given as a basis (7, d) in the *scaled* coordinates shared by
both analyses: (ds, domega, dphi, dkappa, dCx / L, dCy / L, dCz / L), the
tangent of Eq. (1) about a centre c with translations in units of the size
L of the network, so that every column moves the points by about one
unit.  The rotation of Eq. (1) is passive: a rotation vector w turns the
points by -w, X -> X - w x (X - c).
"""
import numpy as np

__all__ = ["TRANSFORMATIONS", "in_words"]

#: The seven transformations of Eq. (1), in the order of its parameters (s, omega, phi, kappa, Cx, Cy, Cz).
TRANSFORMATIONS = ("scale", "rotation about X", "rotation about Y", "rotation about Z",
                   "translation along X", "translation along Y", "translation along Z")
AXES = np.eye(3)
AXIS_NAMES = "XYZ"
TOL = 1e-6          # a component below this (of a unit basis vector) counts as zero


def in_words(basis, centre=None, size=1.0):
    """(free, fixed): words for the transformations spanned by ``basis`` (7, d) and for their complement.

    Free: "scale" (or "scale about the point (x, y, z)" when a translation
    is fixed), rotations ("rotation about Z", "rotation about the axis
    (a, b, c)", with "through (x, y, z)" when the free translations do not
    make the axis' position arbitrary, and "(with a translation along it)"
    for a screw), then translations; in the order of Eq. (1).  A direction
    that mixes a scale change into a rotation is written as its combination
    of :data:`TRANSFORMATIONS`.  Fixed: the scale, the rotation axes and the
    translation directions the space leaves out.  ``centre`` (default the
    origin) and ``size`` L are those of the scaled coordinates (module).
    """
    basis = np.asarray(basis, float).reshape(7, -1)
    centre = np.zeros(3) if centre is None else np.asarray(centre, float)
    k = basis.shape[1]
    c_t = _null_basis(basis[:4]) if k else np.zeros((k, 0))
    translations = _canonical_axes(basis[4:7] @ c_t)
    Tb = np.array(translations).T if translations else np.zeros((3, 0))

    def across_free(t):
        return t - Tb @ (Tb.T @ t)

    rest = basis @ _complement(c_t, k)
    c_s = _null_basis(rest[1:4])
    free, scale_vec, mixed = [], None, False
    if c_s.shape[1] == 1:
        scale_vec = rest @ c_s[:, 0]
        scale_vec = scale_vec / scale_vec[0]
        free.append("scale" if len(translations) == 3 else
                    f"scale about the point {_point(centre - size * across_free(scale_vec[4:7]))}")
    rotations = rest @ _complement(c_s, rest.shape[1])
    axes = _canonical_axes(rotations[1:4])
    for a in axes:
        v = rotations @ np.linalg.lstsq(rotations[1:4], a, rcond=None)[0]
        if scale_vec is not None:
            v = v - v[0] * scale_vec
        v[4:7] = across_free(v[4:7])
        if abs(v[0]) > TOL:          # no pure scale is free, but this rotation changes the scale
            free.append(_combination(v))
            mixed = True
            continue
        free.append(_rotation_words(a, size * v[4:7], centre, Tb))
    free += [_direction_words(a, "translation along", "translation along") for a in translations]
    fixed = [] if scale_vec is not None or mixed else ["scale"]
    if len(axes) < 3:
        fixed += [_direction_words(a, "rotation about", "rotation about the axis")
                  for a in _canonical_axes(_complement(np.array(axes).T if axes else np.zeros((3, 0)), 3))]
    if len(translations) < 3:
        fixed += [_direction_words(a, "translation along", "translation along")
                  for a in _canonical_axes(_complement(Tb, 3))]
    return free, fixed


def _rotation_words(a, dC, centre, free_translations):
    """A rotation about unit axis ``a`` combined with the translation dC (units of the centre): its words."""
    words = _direction_words(a, "rotation about", "rotation about the axis")
    across = np.eye(3) - np.outer(a, a)
    if np.linalg.matrix_rank(across @ free_translations, tol=TOL) < 2:      # the axis' position matters
        words += f" through {_point(centre - np.cross(a, dC))}"
    if abs(a @ dC) > TOL * max(1.0, np.linalg.norm(dC)):
        words += " (with a translation along it)"
    return words


def _combination(v):
    v = np.where(np.abs(v) < TOL * np.abs(v).max(), 0.0, v)
    v = v / np.abs(v).max()
    return " + ".join(f"{_number(c)} {TRANSFORMATIONS[i]}" for i, c in enumerate(v) if c)


def _direction_words(a, elementary, other):
    for name, e in zip(AXIS_NAMES, AXES):
        if abs(a @ e) > 1 - 1e-9:
            return f"{elementary} {name}"
    return f"{other} {_point(a)}"


def _number(x):
    return f"{round(float(x), 3) + 0.0:.3f}"          # no "-0.000"


def _point(p):
    return "(" + ", ".join(_number(x) for x in p) + ")"


def _null_basis(M, tol=TOL):
    """Orthonormal basis (k, d) of the null space of M (r, k)."""
    if M.shape[1] == 0:
        return np.zeros((0, 0))
    _, sv, Vt = np.linalg.svd(M, full_matrices=True)
    rank = int(np.sum(sv > tol * max(sv.max(initial=0.0), 1.0)))
    return Vt[rank:].T


def _complement(basis, k):
    """Orthonormal complement in R^k of the columns of basis (k, d)."""
    if basis.shape[1] == 0:
        return np.eye(k)
    return _null_basis(basis.T)


def _canonical_axes(M):
    """Unit directions spanning the column space of M (3, r): object axes first where they lie in it,
    then the projections of Z, X, Y on what is left; each with its largest component positive (:func:`_sign`)."""
    if M.shape[1] == 0:
        return []
    U, sv, _ = np.linalg.svd(M, full_matrices=False)
    rest = U[:, sv > TOL * max(sv.max(initial=0.0), 1e-300)]
    chosen = [e for e in AXES if np.linalg.norm(e - rest @ (rest.T @ e)) < TOL]
    out = list(chosen)
    rest = _without(rest, chosen)
    for e in AXES[[2, 0, 1]]:
        if rest.shape[1] == 0:
            break
        if rest.shape[1] == 1:
            out.append(rest[:, 0])
            break
        p = rest @ (rest.T @ e)
        if np.linalg.norm(p) > TOL:
            out.append(p / np.linalg.norm(p))
            rest = _without(rest, [out[-1]])
    return [_sign(a) for a in out]


def _without(U, directions):
    """Orthonormal basis of span(U) with the unit ``directions`` (in it) taken out."""
    if not directions or U.shape[1] == 0:
        return U
    C = np.array(directions).T
    u, s, _ = np.linalg.svd(U - C @ (C.T @ U), full_matrices=False)
    return u[:, s > TOL]


def _sign(a):
    """The unit direction with its largest component (the first of equal ones) positive."""
    a = np.asarray(a, float) / np.linalg.norm(a)
    first = np.flatnonzero(np.abs(a) > np.abs(a).max() - 1e-9)[0]
    return a if a[first] > 0 else -a
