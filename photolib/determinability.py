"""Which of the seven absolute-orientation parameters a set of control determines.

For control items and object-space coordinates, the conditions of every
item (the object-space catalogue: Eq. (27)-(54), and Eq. (1) for control
points) are differentiated with respect to the seven parameters in the
*tangent parametrisation* at the solution,

    X = O + (1 + ds) R(domega, dphi, dkappa) (X0 - O) + dC,

i.e. a small scale change about the reference point O, small rotations
about the OBJECT X, Y, Z axes through O, and small translations along X, Y,
Z.  This is Eq. (1)'s generated ``absolute_control`` Jacobian evaluated at
s = 1, omega = phi = kappa = 0, C = O with model_point = X0 - O, chained
with each condition's Jacobian with respect to its points.  The parameters
are named as in Eq. (1): s, omega, phi, kappa, Cx, Cy, Cz, with this
tangent meaning (omega, phi, kappa = rotations about the object X, Y, Z
axes; the kappa of Eq. (1) is always the rotation about the object Z axis).

The reference point O is the centroid of the control points (items of
kind control_point) when there are any, else the centroid of every point
the control names: so "rotation about the object Z axis" is a rotation
about the vertical through O, and is not mixed with a translation.

The Jacobian is whitened by the conditions' weight (A A^T)^-1 (unit sigma
for every coordinate) and translations are measured in units of the
control's size L, so the singular values say how strongly each direction
is fixed per unit of coordinate noise.  Shape parameters (sphere, circle)
are eliminated by projection.  Rank = number of singular values above
1e-8 of the largest (or of L); a parameter is *determined* when its unit
vector is orthogonal to the null space; the null space is described in
words in the object frame.
"""
from dataclasses import dataclass, field, replace

import numpy as np

from .conditions import instances, point_blocks
from .control import ControlError, ControlItem
from .sequential import Chain, Observations, Term, assemble, circle_fit, sphere_fit
from .sequential_adjustment import block_eigh, cofactor_of_conditions

__all__ = ["PARAMETERS", "Determinability", "object_terms", "analyse", "rank_analysis", "describe",
           "paper_cases", "analyse_case", "equivalences", "PAPER_CLAIMS", "format_table"]

PARAMETERS = ("s", "omega", "phi", "kappa", "Cx", "Cy", "Cz")
AXES = {"X": np.array([1.0, 0.0, 0.0]), "Y": np.array([0.0, 1.0, 0.0]), "Z": np.array([0.0, 0.0, 1.0])}


# --------------------------------------------------------------------------- object-space conditions

def _pattern(name, idx):
    """Point blocks of ``name`` over the paper's instance pattern of an item's point indices (n, 3)."""
    inst = instances(name, len(idx))
    return {b: ("points", idx[inst[:, k]]) for k, b in enumerate(point_blocks(name))}


def _pair(name, a, b, idx, blocks_extra=None):
    names = point_blocks(name)
    out = {names[0]: ("points", idx[None, a]), names[1]: ("points", idx[None, b])}
    out.update(blocks_extra or {})
    return out


def _control_sigmas(item):
    s = item.sigma
    return tuple(s) if isinstance(s, (tuple, list)) else (s, s, s)


def object_terms(item, obs, chain, first_col, object_xyz):
    """The object-space conditions of one control item, written on Eq. (1)-transformed model points.

    Parameters
    ----------
    item : ControlItem
    obs : Observations
        Holds the model coordinates (and gets the item's observed values).
    chain : Chain
        Eq. (1) from model to object coordinates (the seven parameters' sources).
    first_col : int
        Column of the first shape parameter this item may add.
    object_xyz : callable
        ids -> (n, 3) current object coordinates (initial values of shape parameters).

    Returns
    -------
    (terms, shape_names, shape_values) : list of Term, list of str, list of float
    """
    idx = obs.points(item.points, item)
    kind, n = item.kind, len(item.points)
    T = lambda name, blocks, rows=None: Term(name, item, blocks, rows=rows, chain=chain)  # noqa: E731
    terms, names, values = [], [], []
    if kind == "distance":
        cams = [p in obs.camera_ids for p in item.points]
        D = ("vector", [("l", obs.scalar(item.name, item.value, item.sigma))])
        if all(cams):
            terms.append(T("camera_camera_distance", _pair("camera_camera_distance", 0, 1, idx, {"L_ir": D})))
        elif any(cams):
            a, b = (0, 1) if cams[0] else (1, 0)
            terms.append(T("camera_point_distance", _pair("camera_point_distance", a, b, idx, {"D_ij": D})))
        else:
            terms.append(T("point_point_distance", _pair("point_point_distance", 0, 1, idx, {"S_js": D})))
    elif kind in ("angle", "horizontal_angle", "vertical_angle"):
        if kind == "horizontal_angle":
            terms.append(T("horizontal_plane", _pattern("horizontal_plane", idx)))
            if item.axis:           # the side apex -> point 2 along Y: X2 - X1 = 0 (row x of Eq. (39))
                axis = item.axis.upper()
                if axis not in ("X", "Y"):
                    raise ControlError(f"{item.label}: axis must be 'X' or 'Y', got {item.axis!r}")
                terms.append(T("vertical_line", _pair("vertical_line", 0, 1, idx), rows=[0 if axis == "Y" else 1]))
        elif kind == "vertical_angle":
            terms.append(T("vertical_plane", _pattern("vertical_plane", idx)))
        if item.value is not None:
            theta = ("vector", [("l", obs.scalar(item.name, item.value, item.sigma))])
            terms.append(T("angle", {"point_1": ("points", idx[None, 0]), "point_2": ("points", idx[None, 1]),
                                     "point_3": ("points", idx[None, 2]), "theta": theta}))
    elif kind == "vertical_plane":
        axis = (item.axis or "").upper()
        if axis in ("XZ", "YZ"):   # Y_i - Y_1 = 0 (XZ) or X_i - X_1 = 0 (YZ): a row of Eq. (39)
            terms.append(T("vertical_line", _pattern("vertical_line", idx), rows=[1 if axis == "XZ" else 0]))
        elif axis:
            raise ControlError(f"{item.label}: axis must be 'XZ' or 'YZ', got {item.axis!r}")
        else:
            terms.append(T("vertical_plane", _pattern("vertical_plane", idx)))
    elif kind == "horizontal_plane":
        terms.append(T("horizontal_plane", _pattern("horizontal_plane", idx)))
    elif kind == "plane":
        terms.append(T("general_plane", _pattern("general_plane", idx)))
    elif kind == "vertical_line":
        terms.append(T("vertical_line", _pattern("vertical_line", idx)))
    elif kind == "horizontal_line":
        terms.append(T("horizontal_line_level", _pattern("horizontal_line_level", idx)))
        if n >= 3:
            terms.append(T("horizontal_line_plan", _pattern("horizontal_line_plan", idx)))
    elif kind == "line":
        terms.append(T("general_line", _pattern("general_line", idx)))
    elif kind in ("sphere", "circle"):
        P = object_xyz(item.points)
        if kind == "sphere":
            centre, radius = sphere_fit(P, item)
        else:
            centre, radius, _ = circle_fit(P, item)
        if kind == "sphere" and item.value is None:                 # Eq. (50) with a, b, c, d
            names, values = [f"{item.name}.{c}" for c in "abcd"], list(centre) + [radius ** 2 - centre @ centre]
            terms.append(T("sphere", {"point_j": ("points", idx),
                                      "sphere": ("vector", [("x", first_col + k) for k in range(4)])}))
        else:
            if item.value is None:
                names, values = [f"{item.name}.{c}" for c in ("X0", "Y0", "Z0", "R")], list(centre) + [radius]
                circle = [("x", first_col + k) for k in range(4)]
            else:
                names, values = [f"{item.name}.{c}" for c in ("X0", "Y0", "Z0")], list(centre)
                circle = [("x", first_col + k) for k in range(3)] + [
                    ("l", obs.scalar(item.name, item.value, item.sigma))]
            terms.append(T("circle_point", {"point_j": ("points", idx), "circle": ("vector", circle)}))
            if kind == "circle":
                terms.append(T("circle_plane", {**_pattern("circle_plane", idx), "circle": ("vector", circle)}))
    elif kind == "control_point":
        known = [k for k, c in enumerate(item.value) if c is not None]
        sig = _control_sigmas(item)
        target = [("l", obs.scalar(f"{item.name}.{'XYZ'[k]}", item.value[k], sig[k])) if k in known else ("c", 0.0)
                  for k in range(3)]
        terms.append(Term("absolute_control", item, {"orientation": ("vector", chain.sources),
                                                      "model_point": ("points", idx[None, 0]),
                                                      "control_point": ("vector", target)}, rows=known))
    else:
        raise ControlError(f"{item.label}: no object-space condition for kind {kind!r}")
    return terms, names, values


def build_conditions(items, obs, chain, object_xyz, first_col=7):
    """Terms of all items, and the names and initial values of their shape parameters."""
    terms, names, values = [], [], []
    for item in items:
        if not isinstance(item, ControlItem):
            raise ControlError(f"expected ControlItems, got {type(item).__name__}")
        t, n, v = object_terms(item, obs, chain, first_col + len(names), object_xyz)
        terms += t
        names += n
        values += v
    return terms, names, values


# --------------------------------------------------------------------------- rank analysis

def _whitener(A, q):
    """W with W^T W = (A Q A^T)^-1 on its range (dependent conditions dropped).

    Judged unit-free on D M D with a unit diagonal (D = diag(M)^(-1/2)): the
    conditions differ in units, so their eigenvalues cannot be compared unscaled.
    """
    M = cofactor_of_conditions(A, q)
    if M.size == 0:
        return np.zeros((0, 0))
    d = np.diag(M)
    D = np.where(d > 0, 1.0 / np.sqrt(np.where(d > 0, d, 1.0)), 0.0)
    w, V = block_eigh(M * D[:, None] * D[None, :])     # the same range and W^T W, block by block
    keep = w > 1e-12 * max(w.max(initial=0.0), 1e-300)
    return (V[:, keep] / np.sqrt(w[keep])).T * D[None, :]


def rank_analysis(A, B, q, column_scale, n_main=7, rtol=1e-8, reference=1.0, min_singular=0.0, rank=None):
    """Rank, singular values (n_main,), null space (n_main, k, scaled) and whitened Jacobian of conditions.

    The shape-parameter columns (after the first n_main) are projected out;
    ``column_scale`` multiplies the main columns (units).  A direction
    counts when its singular value exceeds ``rtol`` of the largest (or of
    ``reference``) and ``min_singular`` (with variances q in their true
    units, 1 / singular value is the direction's standard deviation).
    A given ``rank`` overrides the count (the null space is then the
    n_main - rank weakest directions).
    """
    W = _whitener(A, q)
    J = W @ B
    Jm = J[:, :n_main] * column_scale[None, :]
    if J.shape[1] > n_main and J.shape[0]:
        Jn = J[:, n_main:]
        U, sv, _ = np.linalg.svd(Jn, full_matrices=False)
        U = U[:, sv > 1e-10 * max(sv.max(initial=0.0), 1e-300)]
        Jm = Jm - U @ (U.T @ Jm)
    if Jm.shape[0] == 0:
        return 0, np.zeros(n_main), np.eye(n_main), Jm
    _, sv, Vt = np.linalg.svd(Jm, full_matrices=True)
    singular = np.zeros(n_main)
    singular[:len(sv)] = sv
    if rank is None:
        rank = int(np.sum(singular > max(rtol * max(singular.max(), reference), min_singular)))
    null = Vt[rank:].T                              # scaled coordinates, orthonormal
    return rank, singular, null, Jm


def _null_basis(M, tol=1e-9):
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


def _canonical_axes(M, tol=1e-6):
    """Unit directions spanning the column space of M (3, r), object axes first where they lie in it."""
    if M.shape[1] == 0:
        return []
    U, sv, _ = np.linalg.svd(M, full_matrices=False)
    U = U[:, sv > 1e-9 * max(sv.max(initial=0.0), 1e-300)]
    chosen = [e for e in (AXES["X"], AXES["Y"], AXES["Z"]) if np.linalg.norm(e - U @ (U.T @ e)) < tol]
    rest = U
    if chosen:
        C = np.array(chosen).T
        rest = U - C @ (C.T @ U)
        u2, s2, _ = np.linalg.svd(rest, full_matrices=False)
        rest = u2[:, s2 > 1e-6]
    out = list(chosen)
    if rest.shape[1] == 1:
        out.append(rest[:, 0])
    elif rest.shape[1] >= 2:       # prefer the projection of Z, then of X
        for e in (AXES["Z"], AXES["X"], AXES["Y"]):
            p = rest @ (rest.T @ e)
            if np.linalg.norm(p) > 1e-6:
                a = p / np.linalg.norm(p)
                out.append(a)
                rest = rest - np.outer(a, a) @ rest
                u2, s2, _ = np.linalg.svd(rest, full_matrices=False)
                rest = u2[:, s2 > 1e-6]
                if rest.shape[1] == 1:
                    out.append(rest[:, 0])
                    break
    return [_sign(a) for a in out]


def _sign(a):
    a = np.asarray(a, float) / np.linalg.norm(a)
    return a if a[np.argmax(np.abs(a))] > 0 else -a


def _fmt(v):
    v = np.round(np.asarray(v, float), 2) + 0.0        # no "-0.00"
    return f"({v[0]:.2f}, {v[1]:.2f}, {v[2]:.2f})"


def _axis_words(a):
    for name, e in AXES.items():
        if abs(a @ e) > 1 - 1e-9:
            return f"the object {name} axis"
    return f"axis {_fmt(a)}"


def _translation_words(a):
    for name, e in AXES.items():
        if abs(a @ e) > 1 - 1e-9:
            return f"translation along {name}"
    return f"translation along {_fmt(a)}"


def _point_words(P):
    return _fmt(P)


def describe(null, origin):
    """(free, fixed) words for a null space (7, k) of the tangent parametrisation about ``origin``.

    Free directions: translations along object axes (or other directions);
    a scale change (about a point when translations are fixed); rotations
    about object axes or named axes (through a point when translations are
    fixed).  Fixed: the complements (scale; rotations; translations).
    """
    k = null.shape[1]
    free, fixed = [], []
    c_t = _null_basis(null[:4]) if k else np.zeros((0, 0))
    T = null @ c_t if k else np.zeros((7, 0))
    trans = _canonical_axes(T[4:7]) if k else []
    Tb = np.array(trans).T if trans else np.zeros((3, 0))

    def drop_free_translation(dC):
        return dC - Tb @ (Tb.T @ dC) if trans else dC

    rem = null @ _complement(c_t, k) if k else np.zeros((7, 0))
    c_s = _null_basis(rem[1:4]) if rem.shape[1] else np.zeros((0, 0))
    scale_vec = None
    if c_s.shape[1] == 1:
        scale_vec = rem @ c_s[:, 0]
        scale_vec = scale_vec / scale_vec[0]
        dC = drop_free_translation(scale_vec[4:7])
        free.append("scale" if len(trans) == 3 else f"scale about the point {_point_words(origin - dC)}")
    rot = rem @ _complement(c_s, rem.shape[1]) if rem.shape[1] else np.zeros((7, 0))
    axes = _canonical_axes(rot[1:4]) if rot.shape[1] else []
    for a in axes:
        y = np.linalg.lstsq(rot[1:4], a, rcond=None)[0]
        vec = rot @ y
        if scale_vec is not None:
            vec = vec - vec[0] * scale_vec
        dC = drop_free_translation(vec[4:7])
        words = f"rotation about {_axis_words(a)}"
        if len(trans) < 3:
            words += f" through {_point_words(origin - np.cross(a, dC))}"
            if abs(a @ dC) > 1e-6 * max(1.0, np.linalg.norm(dC)):
                words += " (with a translation along it)"
        free.append(words)
    free += [_translation_words(a) for a in trans]
    if scale_vec is None:
        fixed.append("scale")
    Ab = np.array(axes).T if axes else np.zeros((3, 0))
    fixed += [f"rotation about {_axis_words(a)}" for a in _canonical_axes(_complement(Ab, 3))] if len(axes) < 3 else []
    fixed += [_translation_words(a) for a in _canonical_axes(_complement(Tb, 3))] if len(trans) < 3 else []
    return free, fixed


# --------------------------------------------------------------------------- the analysis

@dataclass
class Determinability:
    """What a set of control determines (tangent parametrisation about ``origin``, see the module).

    rank               rank of the whitened Jacobian of the conditions wrt the seven parameters
    singular_values    (7,) descending; zero ones are the free directions
    determined         parameter names (of s, omega, phi, kappa, Cx, Cy, Cz) fixed individually
    free, fixed        the free and the fixed directions in words (object frame)
    null_space         (7, k) basis of the free directions (ds, dω, dφ, dκ, dCx, dCy, dCz), translations in m
    fixed_fraction     (7,) |projection of each parameter's unit vector onto the fixed directions|^2
    """
    rank: int
    singular_values: np.ndarray
    determined: list
    free: list
    fixed: list
    null_space: np.ndarray
    fixed_fraction: np.ndarray
    origin: np.ndarray
    length_scale: float
    conditions: int
    jacobian: np.ndarray = field(repr=False, default=None)

    def as_dict(self):
        return {"rank": self.rank, "determined": list(self.determined), "free": list(self.free),
                "fixed": list(self.fixed), "singular_values": [float(v) for v in self.singular_values]}

    def summary(self):
        return (f"rank {self.rank}: determined {', '.join(self.determined) or 'none'}; "
                f"free: {', '.join(self.free) or 'none'}")


def reference_point(items, coordinates):
    """O: centroid of the control points, else of every point the control names."""
    cps = [i.points[0] for i in items if i.kind == "control_point"]
    ids = cps or list(dict.fromkeys(p for i in items for p in i.points))
    return np.mean([np.asarray(coordinates[p], float) for p in ids], axis=0) if ids else np.zeros(3)


def analyse(items, object_points, camera_stations=None, origin=None, sigma=None, max_std=0.1):
    """The determinability of ``items`` given true (or solved) object-space coordinates.

    Parameters
    ----------
    items : list of ControlItem
    object_points, camera_stations : dict id -> (3,) object coordinates
    origin : (3,), optional
        Reference point O of the rotations and scale (default :func:`reference_point`).
    sigma : float, optional
        Object-space standard deviation of the coordinates (for noisy,
        adjusted coordinates): a direction whose standard deviation exceeds
        ``max_std`` (rad; relative scale; translation in units of the
        control's size) then counts as free.  None: exact coordinates, a
        purely numerical rank.
    """
    items = [items] if isinstance(items, ControlItem) else list(items)
    cams = dict(camera_stations or {})
    coords = {**object_points, **cams}
    for item in items:
        if not isinstance(item, ControlItem):
            raise ControlError(f"expected ControlItems, got {type(item).__name__}")
        for pid in item.points:
            if pid not in coords:
                raise ControlError(f"{item.label}: unknown point id {pid!r} (not in the object points)")
            if not np.all(np.isfinite(np.asarray(coords[pid], float))):
                raise ControlError(f"{item.label}: point {pid!r} has non-finite coordinates {coords[pid]}")
    O = reference_point(items, coords) if origin is None else np.asarray(origin, float)
    relative = {k: np.asarray(v, float) - O for k, v in coords.items()}
    obs = Observations(relative, sigma=1.0, camera_ids=cams)
    chain = Chain.full(0)
    terms, names, values = build_conditions(items, obs, chain, lambda ids: np.array([coords[p] for p in ids]))
    x = np.concatenate([[1.0, 0.0, 0.0, 0.0], O, values])
    F, A, B, _ = assemble(terms, x, obs.values)
    used = list(dict.fromkeys(p for i in items for p in i.points))
    L = float(np.sqrt(np.mean([np.sum(relative[p] ** 2) for p in used]))) if used else 1.0
    L = L if L > 0 else 1.0
    scale = np.array([1.0, 1.0, 1.0, 1.0, L, L, L])
    min_singular = 0.0 if sigma is None else sigma / max_std
    rank, sv, null_scaled, J = rank_analysis(A, B, obs.variances, scale, reference=L, min_singular=min_singular)
    null = null_scaled * scale[:, None]
    null = np.linalg.qr(null)[0] if null.shape[1] else null
    fixed_fraction = 1.0 - np.sum(null_scaled ** 2, axis=1)
    determined = [p for p, f in zip(PARAMETERS, fixed_fraction) if f > 1 - (1e-9 if sigma is None else 1e-6)]
    free, fixed = describe(null, O)
    return Determinability(rank=rank, singular_values=sv, determined=determined, free=free, fixed=fixed,
                           null_space=null, fixed_fraction=np.clip(fixed_fraction, 0.0, 1.0), origin=O,
                           length_scale=L, conditions=len(F), jacobian=J)


# --------------------------------------------------------------------------- the paper's cases

PAPER_CLAIMS = {
    "one_known_distance": "distances of any kind determine the scale s only",
    "one_vertical_plane": "one vertical plane is not sufficient to level the model",
    "vertical_plane_parallel_to_XZ": "a vertical plane parallel to XZ fixes omega and kappa",
    "vertical_plane_parallel_to_YZ": "a vertical plane parallel to YZ: similar (phi and kappa)",
    "two_nonparallel_vertical_planes": "two or more non-parallel vertical planes level the model (omega, phi)",
    "two_parallel_vertical_planes": "parallel vertical planes do not level the model",
    "one_horizontal_plane": "a horizontal plane levels the model (omega, phi)",
    "one_inclined_plane": "an inclined plane determines no parameter",
    "one_vertical_line": "a vertical line levels the model (omega, phi)",
    "two_vertical_lines": "several vertical lines level the model (omega, phi)",
    "one_horizontal_line": "one horizontal line: a single rotation",
    "two_nonparallel_horizontal_lines": "two or more non-parallel horizontal lines level the model",
    "two_parallel_horizontal_lines": "(implied) parallel horizontal lines do not level the model",
    "one_inclined_line": "an inclined line determines no parameter",
    "known_angle": "angles are reconstructed correctly: a known angle alone fixes nothing",
    "known_horizontal_angle": "a known horizontal angle is equivalent to a horizontal plane",
    "known_vertical_angle": "a known vertical angle is equivalent to a vertical plane",
    "horizontal_angle_side_along_Y_apex_origin": "levels, fixes the azimuth and, with the apex as origin, "
                                                 "the translations; the model must already be scaled",
    "known_shape_without_dimensions": "shapes alone determine no parameter",
    "known_shape_with_dimensions": "a shape of known dimensions determines the scale",
    "known_circle_with_radius": "a shape of known dimensions determines the scale",
}


def analyse_case(name, seed=0):
    """Determinability of a named case of photolib.simulate.CASES, on its true scene."""
    from .simulate import case_scene
    model = case_scene(name, seed)
    return analyse(model.items, model.scene.object_points, model.scene.camera_stations), model


def paper_cases(seed=0, names=None):
    """The determinability table: one dict per case (case, rank, determined, free, fixed, singular_values, ...)."""
    from .simulate import CASES
    rows = []
    for name in (names or CASES):
        d, model = analyse_case(name, seed)
        rows.append({"case": name, **d.as_dict(), "items": [i.name for i in model.items],
                     "conditions": d.conditions, "paper": PAPER_CLAIMS.get(name, CASES[name][0]),
                     "fixed_fraction": [float(v) for v in d.fixed_fraction]})
    return rows


def format_table(rows):
    """The table as fixed-width text."""
    head = ("case", "rank", "determined", "free directions")
    body = [(r["case"], str(r["rank"]), ", ".join(r["determined"]) or "-", "; ".join(r["free"]) or "-")
            for r in rows]
    widths = [max(len(x[k]) for x in [head] + body) for k in range(3)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(row[:3], widths)) + "  " + row[3] for row in [head] + body]
    lines.insert(1, "-" * min(len(lines[0]) + 40, 160))
    return "\n".join(lines)


def _same_null_space(a, b, tol=1e-6):
    """Largest principal-angle sine between the null spaces of two analyses (0: identical)."""
    if a.null_space.shape[1] != b.null_space.shape[1]:
        return 1.0
    if a.null_space.shape[1] == 0:
        return 0.0
    Qa = np.linalg.qr(a.null_space / np.r_[1, 1, 1, 1, [a.length_scale] * 3][:, None])[0]
    Qb = np.linalg.qr(b.null_space / np.r_[1, 1, 1, 1, [a.length_scale] * 3][:, None])[0]
    return float(np.linalg.norm(Qa - Qb @ (Qb.T @ Qa), 2))


def _analysis(items, scene):
    return analyse(items, scene.object_points, scene.camera_stations)


def _compare(claim, paper, label_a, a, label_b, b):
    gap = _same_null_space(a, b)
    same_rank, same_space = a.rank == b.rank, gap < 1e-6
    sense = ("same rank and the same fixed subspace" if same_space else
             "same rank, different fixed subspace" if same_rank else "different rank")
    return {"claim": claim, "paper": paper, "cases": [label_a, label_b], "holds": bool(same_space),
            "sense": sense, "ranks": [a.rank, b.rank], "subspace_gap": gap,
            "fixed": [a.fixed, b.fixed], "free": [a.free, b.free]}


def equivalences(seed=0):
    """Check the paper's equivalences and claims computationally on one seeded scene.

    Returns a list of dicts: claim, paper (what the paper says), cases,
    holds (bool), sense (in what sense it holds or fails), ranks and the
    fixed / free words.  Two control sets are equivalent in the strong sense
    when their free directions (null spaces) coincide.
    """
    from .simulate import surface_scene
    sc = surface_scene(seed)
    c = sc.control
    plain = lambda item: replace(item, axis="")  # noqa: E731
    A = lambda *names: _analysis([c[n] if isinstance(n, str) else n for n in names], sc)  # noqa: E731
    out = []
    out.append(_compare("one vertical line = two non-parallel vertical planes",
                        "one given vertical line is equivalent to two given vertical planes that are not parallel",
                        "vertical line (gnomon)", A("gnomon"),
                        "two non-parallel vertical planes (rock faces)", A("rock_face_1", "rock_face_2")))
    line = A("deck_edge_x")
    perpendicular = A(plain(c["side_panel"]))
    containing = A(plain(c["front_panel"]))
    r = _compare("a horizontal line = the vertical plane PERPENDICULAR to it",
                 "the condition of a horizontal line is equivalent to that of a vertical plane",
                 "horizontal line along X (deck edge)", line, "vertical plane with normal X (side panel)",
                 perpendicular)
    out.append(r)
    out.append(_compare("a horizontal line = a vertical plane CONTAINING it",
                        "the condition of a horizontal line is equivalent to that of a vertical plane",
                        "horizontal line along X (deck edge)", line,
                        "vertical plane containing it, normal Y (front panel)", containing))
    out.append(_compare("a known vertical angle = the vertical plane of the angle",
                        "a known vertical angle is equivalent to a known vertical plane",
                        "vertical angle on the front panel", A("panel_angle"),
                        "the front panel as a vertical plane", A(plain(c["front_panel"]))))
    out.append(_compare("a known horizontal angle = a horizontal plane",
                        "a known horizontal angle [is equivalent] to a known horizontal plane",
                        "horizontal angle at the deck corner", A("deck_corner"), "the deck", A("deck")))
    out.append(_compare("a horizontal plane = two or more vertical planes (levelling)",
                        "this is the same as the preceding instance of two or more vertical planes",
                        "the deck", A("deck"), "two rock faces", A("rock_face_1", "rock_face_2")))
    out.append(_compare("a vertical line = a horizontal plane (both level the model)",
                        "the z'-axis becomes parallel to the Z-axis in both",
                        "vertical line (gnomon)", A("gnomon"), "the deck", A("deck")))
    claims = [
        ("one vertical plane does not level the model", "rock_face_1",
         lambda d: d.rank == 1 and not {"omega", "phi"} <= set(d.determined)),
        ("two parallel vertical planes do not level the model", (plain(c["front_panel"]), plain(c["back_panel"])),
         lambda d: d.rank == 1),
        ("two parallel horizontal lines do not level the model", ("deck_edge_x", "deck_edge_back"),
         lambda d: d.rank == 1),
        ("an inclined plane determines nothing", "slab", lambda d: d.rank == 0),
        ("an inclined line determines nothing", "strut", lambda d: d.rank == 0),
        ("a known angle alone determines nothing", "terrain_angle", lambda d: d.rank == 0),
        ("a shape without dimensions determines nothing", "boulder", lambda d: d.rank == 0),
        ("a shape with a known dimension determines the scale only", "boulder_sized",
         lambda d: d.rank == 1 and d.determined == ["s"]),
        ("distances determine only the scale", ("base", "gnomon_length"),
         lambda d: d.rank == 1 and d.determined == ["s"]),
        ("one horizontal line gives a single rotation", "deck_edge_x", lambda d: d.rank == 1),
        ("a vertical plane parallel to XZ fixes omega and kappa", "front_panel",
         lambda d: d.rank == 2 and d.determined == ["omega", "kappa"]),
        ("horizontal angle with a side along Y, apex as origin: all but the scale",
         ("deck_corner_along_Y", "apex_origin"),
         lambda d: d.rank == 6 and d.determined == ["omega", "phi", "kappa", "Cx", "Cy", "Cz"]),
    ]
    for claim, names, test in claims:
        names = (names,) if isinstance(names, (str, ControlItem)) else names
        d = A(*names)
        out.append({"claim": claim, "paper": claim, "cases": [", ".join(n if isinstance(n, str) else n.name
                                                                        for n in names)],
                    "holds": bool(test(d)), "sense": d.summary(), "ranks": [d.rank], "subspace_gap": None,
                    "fixed": [d.fixed], "free": [d.free]})
    return out
