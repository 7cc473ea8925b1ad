"""True geometry satisfies every condition; perturbed geometry does not; ranks.

For every constraint and shape entry: points exactly on their plane, line,
sphere or circle give a misclosure at round-off; one point moved off gives a
clearly non-zero one; and the Jacobian of all instances of an item of n
points, with respect to all its point coordinates (plus the shape
parameters), has the rank the entry states (``Condition.independent`` and
``Condition.net``).  The errata of Eq. (45) and Eq. (54) are shown to be
real.  The sequential conditions vanish at the true angles and not at wrong
ones.
"""
import numpy as np
import pytest
import sympy as sp

from photolib import conditions
from photolib.model.kinds import KIND_TABLE, SHAPE_KINDS
from photolib.model.rotation import (rotation_about_line, rotation_kappa, rotation_omega, rotation_opk,
                                     rotation_phi)
from photolib.symbolic import CATALOGUE, entry
from photolib.symbolic import lines as symbolic_lines
from photolib.symbolic.instances import spread, unit

ROUND_OFF = 1e-9        # true geometry: |F| <= ROUND_OFF * (size of F's terms)
CLEARLY = 1e-4          # perturbed geometry: max |F| >= CLEARLY * (size of F's terms)
RANK_RTOL = 1e-9        # singular values below RANK_RTOL * largest count as zero
OFFSET = 0.1            # how far a perturbed point leaves its geometry
POINT_ROLES = ("object_point", "model_point", "camera_station")


# --------------------------------------------------------------------------
# true geometry: each constraint's own (Condition.true_geometry in photolib/symbolic/),
# (points (n, 3), shape parameters or None, off-geometry direction)
# --------------------------------------------------------------------------

def line_parallel_to_YZ(rng, n):
    """A general line with X_2 = X_1: parallel to the YZ-plane."""
    return symbolic_lines.on_general_line(rng, n, direction=[0.0, rng.uniform(0.5, 1), rng.uniform(0.5, 1)])


def geometry(name):
    return entry(name).true_geometry


vertical_plane, horizontal_plane, vertical_line, horizontal_line, general_line, sphere, circle, cylinder = (
    geometry(name) for name in ("vertical_plane", "horizontal_plane", "vertical_line", "horizontal_line_level",
                                "general_line", "sphere", "circle_point", "cylinder"))


# independent conditions from n points, as the paper (corrected) states them: a second statement of
# Condition.independent for the paper's entries (a new entry, not in the paper, has only its own)
PAPER_COUNTS = {
    "vertical_plane": lambda n: n - 2, "horizontal_plane": lambda n: n - 1,
    "general_plane": lambda n: n - 3, "vertical_line": lambda n: 2 * (n - 1),
    "horizontal_line_level": lambda n: n - 1, "horizontal_line_plan": lambda n: n - 2,
    "general_line": lambda n: 2 * (n - 2), "sphere": lambda n: n,
    "sphere_five_points": lambda n: n - 4, "circle_point": lambda n: n,
    "circle_plane": lambda n: n - 2,
}
CONSTRAINTS = [c.name for c in CATALOGUE if c.kind in ("constraint", "shape")
               and any(b.role == "object_point" for b in c.blocks)]
CASES = [(name, n) for name in CONSTRAINTS
         for n in range(entry(name).min_points, entry(name).min_points + 4)]


# --------------------------------------------------------------------------
# one item: all its instances evaluated, the full Jacobian assembled
# --------------------------------------------------------------------------

def item_system(name, points, shape=None, instances=None, evaluate=conditions.evaluate):
    """Misclosures (m,) and Jacobian (m, 3n [+ 4]) of one item of n points.

    Columns: the 3n point coordinates in order, then the shape parameters.
    ``evaluate`` may be the raw generated function (all rows kept).
    """
    n = len(points)
    index = conditions.instances(name, n) if instances is None else instances
    blocks = conditions.spec(name)["blocks"]
    args, column = [], 0
    for block, role, size in blocks:
        if role in POINT_ROLES:
            args.append(points[index[:, column]])
            column += 1
        elif role == "shape":
            args.append(np.broadcast_to(shape, (len(index), size)))
        else:
            raise AssertionError(f"{name}: unexpected block {block} ({role}) in a constraint")
    F, J = (evaluate(name, *args) if evaluate is conditions.evaluate
            else conditions.function(name)(*args))
    rows = F.shape[1]
    jacobian = np.zeros((len(index), rows, 3 * n + (0 if shape is None else len(shape))))
    column = 0
    for block, role, size in blocks:
        if role in POINT_ROLES:
            for k, point in enumerate(index[:, column]):
                jacobian[k, :, 3 * point:3 * point + 3] += J[block][k]
            column += 1
        else:
            jacobian[:, :, 3 * n:] += J[block]
    return F.reshape(-1), jacobian.reshape(-1, jacobian.shape[-1])


def terms_size(jacobian, points, shape=None):
    """sum |dF/dx| |x| over all unknowns, largest row: the size of F's terms."""
    x = np.abs(np.concatenate([points.reshape(-1), [] if shape is None else shape]))
    return float(np.max(np.abs(jacobian) @ x))


def rank(matrix):
    s = np.linalg.svd(matrix, compute_uv=False)
    return int(np.sum(s > RANK_RTOL * s[0])) if s.size and s[0] > 0 else 0


def net_rank(jacobian, n_shape):
    """Conditions left on the points once the shape parameters are eliminated."""
    return rank(jacobian) - rank(jacobian[:, -n_shape:])


# --------------------------------------------------------------------------
# constraints and shapes
# --------------------------------------------------------------------------

def test_every_constraint_has_a_true_geometry():
    missing = [name for name in CONSTRAINTS if not callable(entry(name).true_geometry)]
    assert not missing, f"give these catalogue entries a true_geometry in photolib/symbolic/: {missing}"
    assert set(PAPER_COUNTS) <= set(CONSTRAINTS)


@pytest.mark.parametrize("name, n", CASES)
def test_true_geometry_satisfies(name, n, rng):
    points, shape, _ = geometry(name)(rng, n)
    F, J = item_system(name, points, shape)
    assert np.max(np.abs(F)) <= ROUND_OFF * terms_size(J, points, shape), F


@pytest.mark.parametrize("moved", ["first", "last"])
@pytest.mark.parametrize("name, n", CASES)
def test_perturbed_geometry_violates(name, n, moved, rng):
    points, shape, off = geometry(name)(rng, n)
    k = 0 if moved == "first" else n - 1
    points[k] += OFFSET * off
    F, J = item_system(name, points, shape)
    assert np.max(np.abs(F)) >= CLEARLY * terms_size(J, points, shape), F


@pytest.mark.parametrize("name, n", CASES)
def test_jacobian_rank_is_the_independent_count(name, n, rng):
    points, shape, _ = geometry(name)(rng, n)
    _, J = item_system(name, points, shape)
    assert rank(J) == entry(name).independent(n) == PAPER_COUNTS.get(name, entry(name).independent)(n)


@pytest.mark.parametrize("n", range(5, 9))
def test_sphere_net_conditions(n, rng):
    """Eq. (50) for n points: n equations, n - 4 conditions on the points."""
    points, shape, _ = sphere(rng, n)
    _, J = item_system("sphere", points, shape)
    assert rank(J) == n
    assert rank(J[:, -4:]) == 4
    assert net_rank(J, 4) == n - 4 == entry("sphere").net(n)


@pytest.mark.parametrize("extra", range(4))
@pytest.mark.parametrize("kind", SHAPE_KINDS)
def test_net_conditions_of_every_shape_kind(kind, extra, rng):
    """All the conditions of a shape kind (photolib.model.kinds) over n points: the points see its parameters
    but those its internal conditions fix (the cylinder's |d| = 1, a.d = 0), and the conditions left on the
    points are the entry's net count (n - 4 for a sphere, 2n - 6 for a circle, n - 5 for a cylinder)."""
    shape_row = KIND_TABLE[kind].shape
    n = max(entry(name).min_points for name in shape_row.conditions) + extra
    points, shape, _ = geometry(shape_row.conditions[0])(rng, n)
    J = np.vstack([item_system(name, points, shape)[1] for name in shape_row.conditions])
    internal = sum(entry(name).rows for name in shape_row.internal)
    net = next(entry(name).net for name in shape_row.conditions if entry(name).net)
    assert rank(J[:, -len(shape):]) == len(shape) - internal
    assert net_rank(J, len(shape)) == net(n)


def circle_system(points, shape, printed=False):
    """Eq. (53) for every point and Eq. (54) for i = 3..n (printed: i = 3 only)."""
    F1, J1 = item_system("circle_point", points, shape)
    index = conditions.instances("circle_plane", len(points))
    F2, J2 = item_system("circle_plane", points, shape, index[:1] if printed else index)
    return np.concatenate([F1, F2]), np.vstack([J1, J2])


@pytest.mark.parametrize("n", range(3, 7))
def test_circle_conditions_corrected(n, rng):
    """Eq. (53) + Eq. (54) for every i >= 3: 2n - 2 equations, 2n - 6 net conditions."""
    points, shape, _ = circle(rng, n)
    _, J = circle_system(points, shape)
    assert rank(J) == 2 * n - 2
    assert net_rank(J, 4) == 2 * n - 6 == entry("circle_plane").net(n)


@pytest.mark.parametrize("n", range(3, 7))
def test_circle_conditions_as_printed_are_incomplete(n, rng):
    """The printed set (Eq. (54) for points 1, 2, 3 only) has n - 3 net conditions."""
    points, shape, _ = circle(rng, n)
    _, J = circle_system(points, shape, printed=True)
    assert net_rank(J, 4) == n - 3
    if n >= 4:
        assert n - 3 < entry("circle_plane").net(n)


def test_circle_printed_set_misses_a_point_off_the_plane(rng):
    """Point 4 on the circle's sphere but off its plane: the printed set is satisfied."""
    points, shape, _ = circle(rng, 5)
    centre, radius = shape[:3], shape[3]
    normal = unit(np.cross(points[0] - centre, points[1] - centre))
    radial = unit(points[3] - centre)
    points[3] = centre + radius * (np.cos(0.3) * radial + np.sin(0.3) * normal)
    F_printed, J = circle_system(points, shape, printed=True)
    F_corrected, _ = circle_system(points, shape)
    scale = terms_size(J, points, shape)
    assert np.max(np.abs(F_printed)) <= ROUND_OFF * scale
    assert np.max(np.abs(F_corrected)) >= CLEARLY * scale


# --------------------------------------------------------------------------
# general line: Eq. (44)-(46) corrected against the printed Eq. (45)
# --------------------------------------------------------------------------

def printed_eq45():
    """Eq. (45) exactly as printed, and its Jacobian, lambdified (sympy)."""
    X1, Y1, Z1 = symbolic_lines.p1.symbols
    X2, Y2, Z2 = symbolic_lines.p2.symbols
    Xi, Yi, Zi = symbolic_lines.pi.symbols
    F = sp.Matrix([(Xi - X1) * (Y2 - Y1) - (X2 - X1) * (Yi - Y1),
                   (Xi - X1) * (Z2 - Z1) - (X2 - X1) * (Zi - Z1)])
    symbols = (X1, Y1, Z1, X2, Y2, Z2, Xi, Yi, Zi)
    return sp.lambdify(symbols, F, "numpy"), sp.lambdify(symbols, F.jacobian(symbols), "numpy")


def printed_eq45_system(points):
    """Misclosures and Jacobian (2(n-2), 3n) of the printed Eq. (45) for one line."""
    value, jacobian = printed_eq45()
    n = len(points)
    F = np.zeros((n - 2, 2))
    J = np.zeros((n - 2, 2, 3 * n))
    for k, i in enumerate(range(2, n)):
        args = [*points[0], *points[1], *points[i]]
        F[k] = np.asarray(value(*args), float).reshape(2)
        block = np.asarray(jacobian(*args), float)
        for column, point in enumerate((0, 1, i)):
            J[k, :, 3 * point:3 * point + 3] += block[:, 3 * column:3 * column + 3]
    return F.reshape(-1), J.reshape(-1, 3 * n)


@pytest.mark.parametrize("n", range(3, 7))
@pytest.mark.parametrize("geometry", [general_line, line_parallel_to_YZ, vertical_line])
def test_general_line_rank_in_every_direction(geometry, n, rng):
    """Eq. (44) corrected: 2 independent rows per further point, whatever the direction."""
    points, _, _ = geometry(rng, n)
    F, J = item_system("general_line", points)
    assert J.shape[0] == 2 * (n - 2)
    assert np.max(np.abs(F)) <= ROUND_OFF * terms_size(J, points)
    assert rank(J) == 2 * (n - 2)
    _, J_all_rows = item_system("general_line", points, evaluate=None)   # 3 rows, rank 2
    assert J_all_rows.shape[0] == 3 * (n - 2)
    assert rank(J_all_rows) == 2 * (n - 2)


@pytest.mark.parametrize("n", range(3, 7))
def test_horizontal_line_gives_2n_minus_3(n, rng):
    """Eq. (41) and (42) together: 2n - 3 independent conditions."""
    points, _, _ = horizontal_line(rng, n)
    _, J_level = item_system("horizontal_line_level", points)
    _, J_plan = item_system("horizontal_line_plan", points)
    assert rank(np.vstack([J_level, J_plan])) == 2 * n - 3


@pytest.mark.parametrize("n", range(3, 7))
def test_printed_eq45_loses_rank_on_a_line_parallel_to_YZ(n, rng):
    """Erratum: printed Eq. (45) gives 2(n - 2) in general but only n - 2 when X_2 = X_1."""
    points, _, _ = general_line(rng, n)
    assert rank(printed_eq45_system(points)[1]) == 2 * (n - 2)
    points, _, _ = line_parallel_to_YZ(rng, n)
    assert points[1, 0] == pytest.approx(points[0, 0])
    F, J = printed_eq45_system(points)
    assert np.max(np.abs(F)) <= ROUND_OFF * terms_size(J, points)
    assert rank(J) == n - 2


def test_printed_eq45_lets_a_point_slide_off_a_YZ_line(rng):
    """On a line with X_2 = X_1, point i moved within the plane X = X_1 satisfies Eq. (45)."""
    points, _, _ = line_parallel_to_YZ(rng, 4)
    direction = unit(points[1] - points[0])
    points[3] += OFFSET * np.cross([1.0, 0.0, 0.0], direction)     # stays at X = X_1
    F_printed, J = printed_eq45_system(points)
    F_corrected, _ = item_system("general_line", points)
    scale = terms_size(J, points)
    assert np.max(np.abs(F_printed)) <= ROUND_OFF * scale
    assert np.max(np.abs(F_corrected)) >= CLEARLY * scale


def test_printed_eq45_rows_are_cross_product_rows(rng):
    """The two printed rows are rows z and -y of (P_i - P_1) x (P_2 - P_1)."""
    p1, p2, pi = rng.uniform(-5, 5, (3, 3))
    value, _ = printed_eq45()
    printed = np.asarray(value(*p1, *p2, *pi), float).reshape(2)
    F, _ = conditions.function("general_line")(p1, p2, pi)
    np.testing.assert_allclose(printed, [F[2], -F[1]], rtol=1e-12)


def test_general_line_rows_drop_the_dominant_axis():
    rows = conditions.general_line_rows([[0, 0, 0], [0, 0, 0], [0, 0, 0]],
                                        [[5, 1, 1], [0, 5, 1], [0, 0.1, 5]])
    np.testing.assert_array_equal(rows, [[1, 2], [0, 2], [0, 1]])


# --------------------------------------------------------------------------
# simultaneous observed conditions at their true values
# --------------------------------------------------------------------------

def _distance_case(rng):
    a, b = rng.uniform(-10, 10, (2, 3))
    return [a, b, np.linalg.norm(a - b)], 2


def _angle_case(rng):
    p1, p2, p3 = rng.uniform(-10, 10, (3, 3))
    u, v = p2 - p1, p3 - p1
    return [p1, p2, p3, np.arccos(u @ v / np.linalg.norm(u) / np.linalg.norm(v))], 3


def _collinearity_case(rng):
    angles, station = rng.uniform(-0.5, 0.5, 3), rng.uniform(-5, 5, 3)
    obj = station + rotation_opk(*angles).T @ np.array([1.0, -2.0, -9.0])
    f, x0, y0 = 0.15, 0.001, -0.002
    U, V, W = rotation_opk(*angles) @ (obj - station)
    photo = np.array([x0 - f * U / W, y0 - f * V / W])
    return [np.concatenate([angles, station]), obj, photo, np.array([f, x0, y0])], 2


OBSERVED = {
    "collinearity": _collinearity_case,
    "camera_camera_distance": _distance_case,
    "point_point_distance": _distance_case,
    "camera_point_distance": _distance_case,
    "angle": _angle_case,
}


@pytest.mark.parametrize("name", sorted(OBSERVED))
def test_observed_condition_vanishes_at_true_values(name, rng):
    """True observation: F ~ 0; the observation 0.01 (1 + |value|) off: F clearly not."""
    args, observation = OBSERVED[name](rng)
    F, J = conditions.evaluate(name, *args)
    blocks = [b for b, _, _ in conditions.spec(name)["blocks"]]
    scale = sum(float(np.max(np.abs(J[b]).reshape(F.size, -1) @ np.abs(np.ravel(a))))
                for b, a in zip(blocks, args) if b in J)
    assert np.max(np.abs(F)) <= ROUND_OFF * scale
    wrong = list(args)
    value = np.asarray(args[observation], dtype=float)
    wrong[observation] = value + 0.01 * (1 + np.abs(value))
    assert np.max(np.abs(conditions.evaluate(name, *wrong)[0])) >= CLEARLY * scale


# --------------------------------------------------------------------------
# sequential conditions: model = inverse similarity of true object geometry
# --------------------------------------------------------------------------

def to_model(object_points, rotation, scale=1.0, shift=np.zeros(3)):
    """Model coordinates x with X = scale R x + shift, R orthogonal."""
    return (np.asarray(object_points) - shift) @ rotation / scale


def sequential_args(name, model_points, orientation, extra=()):
    """Arguments of all instances of one item (points follow conditions.instances)."""
    index = conditions.instances(name, len(model_points))
    args = [np.broadcast_to(orientation, (len(index),) + np.shape(orientation))]
    args += [model_points[index[:, k]] for k in range(index.shape[1])]
    args += [np.broadcast_to(e, (len(index),)) for e in extra]
    return args


def _kappa_shift_scale(rng):
    """The part of a similarity the levelling conditions must not see."""
    return rotation_kappa(rng.uniform(-np.pi, np.pi)), rng.uniform(0.5, 2), rng.uniform(-10, 10, 3)


def case_vertical_plane_trace(rng, n):
    """Eq. (5)-(12): after x' = R(alpha, beta) x the plane is vertical with trace azimuth beta."""
    alpha, beta = rng.uniform(-1, 1), rng.uniform(-np.pi, np.pi)
    trace = np.array([np.cos(beta), np.sin(beta), 0.0])
    points = (rng.uniform(-10, 10, 3) + np.outer(spread(rng, n), trace)
              + np.outer(rng.uniform(-5, 5, n), [0, 0, 1]))
    R = rotation_about_line(trace, alpha)
    return to_model(points, R, rng.uniform(0.5, 2), rng.uniform(-10, 10, 3)), np.array([alpha, beta]), ()


def case_vertical_plane_parallel_XZ(rng, n):
    omega, kappa = rng.uniform(-1, 1, 2)
    points = np.column_stack([spread(rng, n), np.full(n, rng.uniform(-5, 5)), rng.uniform(-5, 5, n)])
    R = rotation_kappa(kappa) @ rotation_omega(omega)
    return to_model(points, R, rng.uniform(0.5, 2), rng.uniform(-10, 10, 3)), np.array([omega, kappa]), ()


def case_vertical_plane_parallel_YZ(rng, n):
    phi, kappa = rng.uniform(-1, 1, 2)
    points = np.column_stack([np.full(n, rng.uniform(-5, 5)), spread(rng, n), rng.uniform(-5, 5, n)])
    R = rotation_kappa(kappa) @ rotation_phi(phi)
    return to_model(points, R, rng.uniform(0.5, 2), rng.uniform(-10, 10, 3)), np.array([phi, kappa]), ()


def _levelled(geometry):
    """Model of a geometry under a full similarity; (omega, phi) are its levelling angles."""
    def case(rng, n):
        omega, phi = rng.uniform(-1, 1, 2)
        R_azimuth, scale, shift = _kappa_shift_scale(rng)
        points = geometry(rng, n)[0]
        R = R_azimuth @ rotation_phi(phi) @ rotation_omega(omega)
        return to_model(points, R, scale, shift), np.array([omega, phi]), ()
    return case


def case_horizontal_line_single_rotation(rng, n):
    """Eq. (22): one horizontal line of plan azimuth beta_0, tilted by tau about its normal."""
    tau, beta0 = rng.uniform(-1, 1), rng.uniform(-np.pi, np.pi)
    direction = np.array([np.cos(beta0), np.sin(beta0), 0.0])
    points = rng.uniform(-10, 10, 3) + np.outer(spread(rng, n), direction)
    R = rotation_about_line([-np.sin(beta0), np.cos(beta0), 0.0], tau)
    return to_model(points, R), np.array(tau), (beta0,)


def _azimuth(axis):
    """Eq. (23)-(24): levelled points of one side, along the Y- (or X-) axis after R_kappa."""
    def case(rng, n):
        kappa = rng.uniform(-np.pi, np.pi)
        along, fixed = spread(rng, n), np.full(n, rng.uniform(-5, 5))
        xy = [fixed, along] if axis == "Y" else [along, fixed]
        points = np.column_stack(xy + [np.full(n, rng.uniform(-5, 5))])
        model = to_model(points, rotation_kappa(kappa), rng.uniform(0.5, 2), rng.uniform(-10, 10, 3))
        return model, np.array(kappa), ()
    return case


SEQUENTIAL = {
    "vertical_plane_trace": case_vertical_plane_trace,
    "vertical_plane_parallel_XZ": case_vertical_plane_parallel_XZ,
    "vertical_plane_parallel_YZ": case_vertical_plane_parallel_YZ,
    "vertical_planes_level": _levelled(vertical_plane),
    "horizontal_plane_level": _levelled(horizontal_plane),
    "vertical_line_level": _levelled(vertical_line),
    "horizontal_lines_level": _levelled(horizontal_line),
    "horizontal_line_single_rotation": case_horizontal_line_single_rotation,
    "azimuth_side_along_Y": _azimuth("Y"),
    "azimuth_side_along_X": _azimuth("X"),
}


def test_every_sequential_condition_has_a_true_geometry():
    names = {c.name for c in CATALOGUE if c.family == "sequential"}
    increments = {f"{name}_increment" for name in SEQUENTIAL}      # checked against their base form below
    missing = sorted(names - set(SEQUENTIAL) - increments - {"absolute_control", "absolute_control_increment",
                                                              "scale_from_distance"})
    assert not missing, f"add a true geometry to tests/test_constraints.py for {missing}"


@pytest.mark.parametrize("name", sorted(n for n in SEQUENTIAL if f"{n}_increment" in {c.name for c in CATALOGUE}))
def test_level_increment_form_equals_its_base_form_at_dtheta_0(name, rng):
    """R = R_phi(d_phi) R_omega(d_omega) R0 at d = 0 is R0: the increment form gives the base F (true geometry: 0)."""
    n = entry(name).min_points + 2
    model, orientation, extra = SEQUENTIAL[name](rng, n)
    base, increment = conditions.function(name), conditions.function(f"{name}_increment")
    blocks = [b.name for b in entry(name).blocks if b.role == "model_point"]
    inst = conditions.instances(name, n)
    points = [model[inst[:, k]] for k in range(len(blocks))]
    for angles in (orientation, orientation + rng.uniform(-0.3, 0.3, 2)):
        R0 = (rotation_phi(angles[1]) @ rotation_omega(angles[0])).reshape(9)
        F, _ = base(angles, *points)
        G, _ = increment(np.zeros(2), *points, R0)
        assert np.allclose(F, G, atol=1e-12)
    assert np.abs(increment(np.zeros(2), *points, (rotation_phi(orientation[1]) @ rotation_omega(orientation[0]))
                            .reshape(9))[0]).max() < 1e-9


def test_eq1_increment_form_holds_for_the_true_similarity_at_any_attitude(rng):
    """Eq. (1) with R = R(dtheta) R0: zero for X = s R x + C, R0 any attitude (also phi = 90 deg)."""
    from photolib.model.rotation import apply_rotation_increment, rotation_opk
    f = conditions.function("absolute_control_increment")
    for R0 in [rotation_opk(*rng.uniform(-np.pi, np.pi, 3)) for _ in range(5)] + [rotation_opk(0.3, np.pi / 2, 1.0)]:
        dtheta, s, C = rng.uniform(-0.5, 0.5, 3), rng.uniform(0.5, 2.0), rng.uniform(-10, 10, 3)
        x = rng.uniform(-5, 5, (6, 3))
        X = s * x @ apply_rotation_increment(R0, dtheta).T + C
        F, _ = f(np.r_[s, dtheta, C], x, X, R0.reshape(9))
        assert np.abs(F).max() < 1e-12
        F, _ = f(np.r_[s, dtheta, C], x, X + [0.0, 0.0, 1e-3], R0.reshape(9))
        assert np.allclose(F[:, 2], -1e-3)


@pytest.mark.parametrize("name", sorted(SEQUENTIAL))
def test_sequential_true_angles_satisfy(name, rng):
    n = entry(name).min_points + 2
    model, orientation, extra = SEQUENTIAL[name](rng, n)
    F, J = conditions.evaluate(name, *sequential_args(name, model, orientation, extra))
    size = float(np.max(np.abs(F))) + max(float(np.max(np.abs(v))) for v in J.values())
    size *= float(np.max(np.abs(model)))
    assert np.max(np.abs(F)) <= ROUND_OFF * size, F
    for k in range(np.size(orientation)):
        wrong = np.atleast_1d(np.array(orientation, dtype=float))
        wrong[k] += 0.05
        wrong = wrong.reshape(np.shape(orientation))
        F_wrong, _ = conditions.evaluate(name, *sequential_args(name, model, wrong, extra))
        assert np.max(np.abs(F_wrong)) >= CLEARLY * size, (name, k, F_wrong)


# independent equations on the orientation unknowns the paper claims
@pytest.mark.parametrize("name, n, expected", [
    ("vertical_plane_trace", 3, 2), ("vertical_plane_parallel_XZ", 3, 2),
    ("vertical_plane_parallel_YZ", 3, 2), ("horizontal_plane_level", 3, 2),
    ("vertical_line_level", 2, 2), ("horizontal_line_single_rotation", 2, 1),
    ("azimuth_side_along_Y", 2, 1), ("azimuth_side_along_X", 2, 1),
    ("vertical_planes_level", 5, 1),       # one vertical plane cannot level the model
    ("horizontal_lines_level", 5, 1),      # one horizontal line cannot either
])
def test_sequential_orientation_rank(name, n, expected, rng):
    model, orientation, extra = SEQUENTIAL[name](rng, n)
    F, J = conditions.evaluate(name, *sequential_args(name, model, orientation, extra))
    assert rank(J["orientation"].reshape(F.size, -1)) == expected


@pytest.mark.parametrize("name, geometry", [("vertical_planes_level", vertical_plane),
                                            ("horizontal_lines_level", horizontal_line)])
def test_two_non_parallel_items_level_the_model(name, geometry, rng):
    """Eq. (16) and (22): two non-parallel planes (lines) fix omega and phi."""
    omega, phi = rng.uniform(-1, 1, 2)
    R = rotation_phi(phi) @ rotation_omega(omega)
    blocks = []
    for _ in range(2):
        model = to_model(geometry(rng, 4)[0], R)
        F, J = conditions.evaluate(name, *sequential_args(name, model, np.array([omega, phi])))
        assert np.max(np.abs(F)) <= ROUND_OFF * 100 * np.max(np.abs(model))
        blocks.append(J["orientation"].reshape(F.size, 2))
    assert rank(np.vstack(blocks)) == 2


def test_absolute_control_vanishes_at_the_true_similarity(rng):
    s, angles, C = 1.7, rng.uniform(-1, 1, 3), rng.uniform(-10, 10, 3)
    model = rng.uniform(-5, 5, (6, 3))
    control = s * model @ rotation_opk(*angles).T + C
    orientation = np.broadcast_to(np.concatenate([[s], angles, C]), (6, 7))
    F, _ = conditions.evaluate("absolute_control", orientation, model, control)
    assert np.max(np.abs(F)) <= 1e-12 * np.max(np.abs(control))
    for k in range(7):
        wrong = orientation.copy()
        wrong[:, k] += 0.01
        assert np.max(np.abs(conditions.evaluate("absolute_control", wrong, model, control)[0])) > 1e-3


def test_scale_from_distance_true_scale(rng):
    s = 2.3
    r, t = rng.uniform(-5, 5, (2, 4, 3))
    D = s * np.linalg.norm(r - t, axis=1)
    F, _ = conditions.evaluate("scale_from_distance", np.full(4, s), r, t, D)
    assert np.max(np.abs(F)) <= 1e-12 * s
    # Eq. (2): the plain mean of D_i / d_i solves the equations exactly
    mean = np.mean(D / np.linalg.norm(r - t, axis=1))
    assert np.max(np.abs(conditions.evaluate("scale_from_distance", np.full(4, mean), r, t, D)[0])) <= 1e-12
    F_wrong, _ = conditions.evaluate("scale_from_distance", np.full(4, 1.01 * s), r, t, D)
    assert np.min(np.abs(F_wrong)) >= 0.01 * s * 0.99


@pytest.mark.parametrize("axis", ["Y", "X"])
def test_azimuth_from_two_points_eq25(axis, rng):
    """Eq. (25) gives kappa from two points; kappa + pi satisfies Eq. (24) too."""
    name = f"azimuth_side_along_{axis}"
    model, kappa, _ = SEQUENTIAL[name](rng, 2)
    dx, dy = (model[1] - model[0])[:2]
    kappa_25 = np.arctan(-dx / dy) if axis == "Y" else np.arctan(dy / dx)
    for k in (kappa_25, kappa_25 + np.pi):
        F, _ = conditions.evaluate(name, np.array([k]), model[:1], model[1:])
        assert abs(F[0, 0]) <= 1e-12 * np.max(np.abs(model))
    assert np.isclose(np.cos(2 * (kappa_25 - kappa)), 1.0)


# --------------------------------------------------------------------------
# photolib.conditions: errors
# --------------------------------------------------------------------------

def test_unknown_condition_is_a_key_error():
    with pytest.raises(KeyError, match="no_such_condition"):
        conditions.function("no_such_condition")
    with pytest.raises(KeyError, match="no_such_condition"):
        conditions.spec("no_such_condition")


def test_too_few_points_is_a_value_error():
    with pytest.raises(ValueError, match=r"vertical_plane: needs at least 3 points, got 2"):
        conditions.instances("vertical_plane", 2)


def test_instances_follow_the_paper_pattern():
    np.testing.assert_array_equal(conditions.instances("general_plane", 6),
                                  [[0, 1, 2, 3], [0, 1, 2, 4], [0, 1, 2, 5]])
    np.testing.assert_array_equal(conditions.instances("sphere", 5), [[0], [1], [2], [3], [4]])
    np.testing.assert_array_equal(conditions.instances("angle", 3), [[0, 1, 2]])
    with pytest.raises(ValueError, match="angle: takes exactly 3 points, got 4"):
        conditions.instances("angle", 4)


def test_evaluate_general_line_keeps_leading_axes(rng):
    """evaluate() drops the dependent row for (4, 5) instances as for 20 in a row."""
    p1, p2, pi = rng.uniform(-5, 5, (3, 4, 5, 3))
    F, J = conditions.evaluate("general_line", p1, p2, pi)
    F_flat, J_flat = conditions.evaluate("general_line", *(p.reshape(20, 3) for p in (p1, p2, pi)))
    assert F.shape == (4, 5, 2) and J["point_i"].shape == (4, 5, 2, 3)
    np.testing.assert_array_equal(F.reshape(20, 2), F_flat)
    np.testing.assert_array_equal(J["point_2"].reshape(20, 2, 3), J_flat["point_2"])


def test_evaluate_general_line_with_points_1_2_given_once(rng):
    p1, p2 = rng.uniform(-5, 5, (2, 3))
    pi = rng.uniform(-5, 5, (6, 3))
    F, J = conditions.evaluate("general_line", p1, p2, pi)
    F_each, _ = conditions.evaluate("general_line", np.tile(p1, (6, 1)), np.tile(p2, (6, 1)), pi)
    assert F.shape == (6, 2) and J["point_1"].shape == (6, 2, 3)
    np.testing.assert_array_equal(F, F_each)
