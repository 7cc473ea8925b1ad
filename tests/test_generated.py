"""Every generated function against sympy and against finite differences.

For each catalogue entry, N random instances are evaluated in ONE call of
the generated function; its misclosure F and every Jacobian block must equal
sympy's own evaluation of :attr:`Condition.expression` and
:meth:`Condition.jacobian` (lambdified without common-subexpression
elimination, so an independent evaluation path), and central finite
differences of the generated F.  Two families of instances: well-conditioned
ones, and near-degenerate ones (nearly coincident or collinear points, angles
1e-3 from a singular value, points nearly coplanar, a line nearly parallel to
the YZ-plane, ...).
"""
import functools

import numpy as np
import pytest
import sympy as sp

from photolib import conditions
from photolib.model.rotation import apply_rotation_increment, rotation_opk
from photolib.symbolic import CATALOGUE, entry

NAMES = [c.name for c in CATALOGUE]
N = 20                # instances per generated call
STEP = 1e-6           # central-difference step
TINY = 1e-3           # "nearly": lengths and angles this far from degenerate
SYMPY_RTOL = 1e-10
# Near gimbal lock (phi' 1e-3 from pi/2) an angle's derivative divides by
# 1 - sin(phi')^2 ~ 1e-6: any evaluation order loses ~1e6 eps ~ 1e-10.
SYMPY_RTOL_DEGENERATE = 1e-8
FD_RTOL = 1e-6
# Near-degenerate instances put some lengths at TINY.  The central difference
# then has a truncation error ~ (STEP / TINY)^2 = 1e-6 relative, and 1/d-type
# conditions (scale from a distance) amplify it: allow 1e-4.
FD_RTOL_DEGENERATE = 1e-4


# --------------------------------------------------------------------------
# sympy reference
# --------------------------------------------------------------------------

@functools.lru_cache(maxsize=None)
def sympy_function(name):
    """lambdify F and every Jacobian block of the entry, once per entry."""
    condition = entry(name)
    symbols = [s for b in condition.blocks for s in b.symbols]
    expressions = list(condition.expression)
    for block in condition.differentiated:
        expressions += list(condition.jacobian(block.name))
    return sp.lambdify(symbols, expressions, modules="numpy", cse=False)


def sympy_reference(name, args):
    """(F, J) of the entry evaluated by sympy, same layout as the generated code."""
    condition = entry(name)
    n = np.broadcast_shapes(*(np.shape(a)[:1] for a in args))[0]
    columns = []
    for block, array in zip(condition.blocks, args):
        array = np.asarray(array, dtype=float)
        columns += [array] if block.size == 1 else [array[..., k] for k in range(block.size)]
    values = [np.broadcast_to(np.asarray(v, dtype=float), (n,))
              for v in sympy_function(name)(*columns)]
    rows = condition.rows
    F = np.stack(values[:rows], axis=-1)
    J, k = {}, rows
    for block in condition.differentiated:
        size = rows * block.size
        J[block.name] = np.stack(values[k:k + size], axis=-1).reshape(n, rows, block.size)
        k += size
    return F, J


# --------------------------------------------------------------------------
# comparisons
# --------------------------------------------------------------------------

def first_order_scale(name, args, J):
    """Per instance and row: sum |dF/dx| |x| + 1e-300, the size of F's terms."""
    condition = entry(name)
    scale = 1e-300
    for block, array in zip(condition.blocks, args):
        if block.role == "constant":
            continue
        x = np.abs(np.asarray(array, dtype=float)).reshape(len(array), 1, block.size)
        scale = scale + np.sum(np.abs(J[block.name]) * x, axis=-1)
    return scale


def row_scale(J):
    """Per instance and row: the largest |Jacobian entry| over all blocks."""
    return np.max(np.concatenate([np.abs(v) for v in J.values()], axis=-1), axis=-1) + 1e-300


def assert_close(what, actual, expected, scale, rtol):
    """|actual - expected| <= rtol (|expected| + scale), reporting the worst entry."""
    error = np.abs(actual - expected) / (np.abs(expected) + scale)
    worst = np.unravel_index(np.argmax(error), error.shape)
    assert error[worst] <= rtol, (
        f"{what}: relative error {error[worst]:.2e} > {rtol:.0e} at {worst}: "
        f"got {actual[worst]!r}, expected {expected[worst]!r}")


def central_differences(name, args, block_index):
    """d F / d block by central differences of the generated F (vectorized over instances)."""
    function = conditions.function(name)
    array = np.asarray(args[block_index], dtype=float)
    size = 1 if array.ndim == 1 else array.shape[-1]
    columns = []
    for c in range(size):
        shifted = []
        for sign in (+1.0, -1.0):
            moved = array.copy()
            if array.ndim == 1:
                moved += sign * STEP
            else:
                moved[:, c] += sign * STEP
            call = list(args)
            call[block_index] = moved
            shifted.append(function(*call)[0])
        columns.append((shifted[0] - shifted[1]) / (2 * STEP))
    return np.stack(columns, axis=-1)


def check_entry(name, args, fd_rtol, sympy_rtol=SYMPY_RTOL):
    condition = entry(name)
    F, J = conditions.function(name)(*args)
    F_ref, J_ref = sympy_reference(name, args)
    assert F.shape == (N, condition.rows)
    assert sorted(J) == sorted(b.name for b in condition.differentiated)
    f_scale = first_order_scale(name, args, J_ref)
    assert_close(f"{name}: F vs sympy", F, F_ref, f_scale, sympy_rtol)
    j_scale = row_scale(J_ref)[..., None]
    for k, block in enumerate(condition.blocks):
        if block.role == "constant":
            continue
        assert J[block.name].shape == (N, condition.rows, block.size)
        assert_close(f"{name}: J[{block.name}] vs sympy", J[block.name], J_ref[block.name],
                     j_scale, sympy_rtol)
        fd = central_differences(name, args, k)
        assert_close(f"{name}: J[{block.name}] vs central differences", J[block.name], fd,
                     j_scale, fd_rtol)


# --------------------------------------------------------------------------
# random instances
# --------------------------------------------------------------------------

def unit_vectors(rng, n):
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def perpendicular_units(rng, u):
    """A unit vector perpendicular to each row of u."""
    v = np.cross(u, rng.normal(size=u.shape))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def collinearity_args(rng, n, phi=None):
    """Camera, object point in front of it (W in [-12, -6]), photo point, interior orientation."""
    angles = rng.uniform(-0.6, 0.6, (n, 3))
    if phi is not None:
        angles[:, 1] = phi
    station = rng.uniform(-5, 5, (n, 3))
    camera_frame = np.column_stack([rng.uniform(-3, 3, (n, 2)), rng.uniform(-12, -6, n)])
    obj = np.array([s + rotation_opk(*a).T @ u for a, s, u in zip(angles, station, camera_frame)])
    photo = rng.uniform(-0.05, 0.05, (n, 2))
    interior = np.broadcast_to([0.15, 0.001, -0.002], (n, 3)).copy()
    return {"exterior_orientation": np.column_stack([angles, station]), "object_point": obj,
            "photo_coordinates": photo, "interior_orientation": interior}


def random_attitudes(rng, n):
    """n rotation matrices of any attitude (QR of normal matrices), flattened row by row (n, 9)."""
    Q, T = np.linalg.qr(rng.normal(size=(n, 3, 3)))
    Q = Q * np.sign(np.diagonal(T, axis1=1, axis2=2))[:, None, :]
    Q[np.linalg.det(Q) < 0] *= -1.0
    return Q.reshape(n, 9)


def collinearity_increment_args(rng, n, attitude=None):
    """Like collinearity_args for R = R(dtheta) R0: R0 any attitude, dtheta within +-0.6 rad."""
    attitude = random_attitudes(rng, n) if attitude is None else attitude
    increment = rng.uniform(-0.6, 0.6, (n, 3))
    R = apply_rotation_increment(attitude.reshape(n, 3, 3), increment)
    station = rng.uniform(-5, 5, (n, 3))
    camera_frame = np.column_stack([rng.uniform(-3, 3, (n, 2)), rng.uniform(-12, -6, n)])
    obj = station + np.einsum("nji,nj->ni", R, camera_frame)
    args = collinearity_args(rng, n)
    args.update(exterior_orientation=np.column_stack([increment, station]), object_point=obj, attitude=attitude)
    return args


def camera_args(rng, n, name, attitude=None):
    """Brown (mm), OpenCV (pixels) and BAL (pixels) cameras with points in front, distortion of a real lens."""
    if name.startswith("bal"):
        rotation = rng.uniform(-0.6, 0.6, (n, 3)) if attitude is None else TINY * rng.normal(size=(n, 3))
        camera = np.column_stack([rotation, rng.uniform(-1, 1, (n, 2)), rng.uniform(-12, -6, n),
                                  rng.uniform(300, 900, n), rng.uniform(-0.3, 0.3, n), rng.uniform(-0.1, 0.1, n)])
        point = rng.uniform(-3, 3, (n, 3))
        args = {"camera": camera, "object_point": point, "image_point": rng.uniform(-300, 300, (n, 2))}
        if name.endswith("increment"):
            args["attitude"] = random_attitudes(rng, n) if attitude is None else attitude
        return args
    args = collinearity_increment_args(rng, n, attitude)
    if name == "brown_collinearity":     # f = 50 mm, photo radius ~15 mm: k1 r^2 ~ 1e-2
        args["camera"] = np.column_stack([rng.uniform(45, 55, n), rng.uniform(-0.2, 0.2, (n, 2)),
                                          rng.uniform(-5e-5, 5e-5, n), rng.uniform(-1e-7, 1e-7, n),
                                          rng.uniform(-1e-10, 1e-10, n), rng.uniform(-1e-5, 1e-5, (n, 2))])
        args["photo_coordinates"] = rng.uniform(-15, 15, (n, 2))
    else:                                # fx, fy ~ 1500 px, principal point near (960, 540)
        args["camera"] = np.column_stack([rng.uniform(1400, 1600, (n, 2)), rng.uniform(900, 1000, n),
                                          rng.uniform(500, 580, n), rng.uniform(-0.2, 0.2, n),
                                          rng.uniform(-0.05, 0.05, n), rng.uniform(-1e-3, 1e-3, (n, 2)),
                                          rng.uniform(-0.01, 0.01, n)])
        args["pixel_coordinates"] = rng.uniform(0, 1900, (n, 2))
    return args


CAMERA_MODELS = ("brown_collinearity", "opencv_collinearity", "bal_projection", "bal_projection_increment")


# Block defaults. Photo and similarity angles stay within +-0.6 rad, far from gimbal
# lock; other blocks U(-5, 5); one-symbol observations positive; an attitude R0 of the
# increment forms any rotation.
def _block_default(block, rng, n):
    if block.name == "attitude":
        return random_attitudes(rng, n)
    if block.name in ("sphere", "circle"):        # centre U(-3, 3); d in [1, 10] or R in [1, 5]
        last = rng.uniform(1, 10, n) if block.name == "sphere" else rng.uniform(1, 5, n)
        return np.column_stack([rng.uniform(-3, 3, (n, 3)), last])
    if block.role == "exterior_orientation":      # omega, phi, kappa, Xc, Yc, Zc
        return np.column_stack([rng.uniform(-0.6, 0.6, (n, 3)), rng.uniform(-5, 5, (n, 3))])
    if block.role == "orientation" and block.size == 7:   # s, omega, phi, kappa, Cx, Cy, Cz
        return np.column_stack([rng.uniform(0.5, 2, n), rng.uniform(-0.5, 0.5, (n, 3)),
                                rng.uniform(-10, 10, (n, 3))])
    if block.size == 1:
        if block.role == "observation":           # lengths, radii, angles: positive
            return rng.uniform(1, 10, n) if block.name != "theta" else rng.uniform(0.3, 2.8, n)
        if block.role == "constant":
            return rng.uniform(-np.pi, np.pi, n)
        return rng.uniform(0.5, 2.0, n)
    return rng.uniform(-5, 5, (n, block.size))


def well_conditioned(name, rng, n=N):
    """{block name: array} of n generic instances of the entry."""
    args = {b.name: _block_default(b, rng, n) for b in entry(name).blocks}
    if name == "collinearity":
        args.update(collinearity_args(rng, n))
    if name == "collinearity_increment":
        args.update(collinearity_increment_args(rng, n))
    if name in CAMERA_MODELS:
        args.update(camera_args(rng, n, name))
    if name == "exterior_orientation_similarity_increment":   # keep R(dtheta) R0 R^T R0^T from gimbal lock
        args["exterior_orientation"][:, :3] = rng.uniform(-0.3, 0.3, (n, 3))
    if name in ("exterior_orientation_similarity",):
        args["exterior_observed"][:, :3] = rng.uniform(-0.6, 0.6, (n, 3))
    return args


def near(n, value):
    """value -/+ TINY, alternating sign: the angles 1e-3 from a singular one."""
    return value + TINY * np.where(np.arange(n) % 2, 1.0, -1.0)


def nearly_coincident(rng, point):
    return point + TINY * unit_vectors(rng, len(point))


def _near_angle_in(args, rng, n, block, index, value):
    args[block] = args[block].copy()
    args[block][:, index] = near(n, value)


def _degenerate_collinearity(a, rng, n):
    a.update(collinearity_args(rng, n, phi=near(n, np.pi / 2)))   # gimbal lock


def _degenerate_distance(a, rng, n):
    first, second, observation = (b.name for b in entry(a["_name"]).blocks)
    a[second] = nearly_coincident(rng, a[first])
    a[observation] = TINY * rng.uniform(0.5, 1.5, n)


def _degenerate_vertical_plane(a, rng, n):   # points 1, 2 nearly on one vertical
    a["point_2"] = a["point_1"] + np.column_stack([TINY * unit_vectors(rng, n)[:, :2], rng.uniform(1, 3, n)])


def _degenerate_same_height(a, rng, n):
    a["point_i"][:, 2] = a["point_1"][:, 2] + TINY * rng.normal(size=n)


def _degenerate_general_plane(a, rng, n):    # 1, 2, 3 nearly collinear
    t = rng.uniform(-2, 2, (n, 1))
    a["point_3"] = nearly_coincident(rng, a["point_1"] + t * (a["point_2"] - a["point_1"]))


def _degenerate_vertical_line(a, rng, n):
    a["point_i"] = a["point_1"] + np.column_stack([TINY * rng.normal(size=(n, 2)), rng.uniform(1, 3, n)])


def _degenerate_general_line(a, rng, n):     # line nearly parallel to the YZ-plane
    a["point_2"][:, 0] = a["point_1"][:, 0] + TINY * rng.normal(size=n)
    t = rng.uniform(-2, 2, (n, 1))
    a["point_i"] = nearly_coincident(rng, a["point_1"] + t * (a["point_2"] - a["point_1"]))


def _degenerate_angle(a, rng, n):            # theta 1e-3 from 0 and from pi
    theta = np.where(np.arange(n) % 2, TINY, np.pi - TINY)
    u = unit_vectors(rng, n)
    v = perpendicular_units(rng, u)
    a["point_2"] = a["point_1"] + rng.uniform(1, 4, (n, 1)) * u
    a["point_3"] = a["point_1"] + rng.uniform(1, 4, (n, 1)) * (np.cos(theta)[:, None] * u
                                                              + np.sin(theta)[:, None] * v)
    a["theta"] = theta


def _degenerate_sphere(a, rng, n):           # small sphere, point near its centre
    a["sphere"][:, 3] = TINY**2 - np.sum(a["sphere"][:, :3] ** 2, axis=1)
    a["point_j"] = nearly_coincident(rng, a["sphere"][:, :3])


def _degenerate_sphere_five_points(a, rng, n):   # points 1-4 nearly coplanar
    for k in "1234":
        a[f"point_{k}"][:, 2] = 0.5 + TINY * rng.normal(size=n)


def _degenerate_circle_point(a, rng, n):
    a["circle"][:, 3] = TINY
    a["point_j"] = nearly_coincident(rng, a["circle"][:, :3])


def _degenerate_circle_plane(a, rng, n):     # points 1, 2 and the centre nearly collinear
    t = rng.uniform(-2, 2, (n, 1))
    centre = a["circle"][:, :3]
    a["point_2"] = nearly_coincident(rng, centre + t * (a["point_1"] - centre))


def _degenerate_cylinder(a, rng, n):         # a thin cylinder, the point nearly on its axis
    a["cylinder"][:, 6] = TINY
    a["point_j"] = nearly_coincident(rng, a["cylinder"][:, :3] + rng.uniform(-2, 2, (n, 1)) * a["cylinder"][:, 3:6])


def _degenerate_cylinder_axis(a, rng, n):    # a nearly zero direction
    a["cylinder"][:, 3:6] = TINY * unit_vectors(rng, n)


def _degenerate_small_cylinder(a, rng, n):   # radius 1e-3
    a["cylinder"][:, 6] = TINY
    a["radius"] = TINY * rng.uniform(0.5, 1.5, n)


def _degenerate_cylinder_similarity(a, rng, n):   # Phi 1e-3 from pi/2 and a nearly zero direction
    _degenerate_similarity(a, rng, n)
    a["cylinder"][:, 3:6] = TINY * unit_vectors(rng, n)


def _degenerate_orientation(index, value, also=None):
    """Angle number `index` of the orientation block 1e-3 from `value`; optionally more."""
    def modify(a, rng, n):
        _near_angle_in(a, rng, n, "orientation", index, value)
        if also:
            also(a, rng, n)
    return modify


def _model_i_near_model_1(a, rng, n):
    a["model_i"] = nearly_coincident(rng, a["model_1"])


def _degenerate_scale(a, rng, n):            # model length d = 1e-3
    a["model_t"] = nearly_coincident(rng, a["model_r"])
    a["known_distance"] = a["orientation"] * TINY


def _degenerate_trace(a, rng, n):            # alpha 1e-3 from pi/2 (beta barely matters) or pi
    a["orientation"] = a["orientation"].copy()
    a["orientation"][:, 0] = np.where(np.arange(n) % 2, np.pi / 2 + TINY, np.pi - TINY)


def _degenerate_azimuth(a, rng, n):          # kappa 1e-3 from 0 and pi, side of length 1e-3
    a["orientation"] = np.where(np.arange(n) % 2, TINY, np.pi - TINY)
    a["leveled_i"] = nearly_coincident(rng, a["leveled_1"])


def _degenerate_small_sphere(a, rng, n):     # radius 1e-3
    a["sphere"][:, 3] = TINY**2 - np.sum(a["sphere"][:, :3] ** 2, axis=1)
    a["radius"] = TINY * rng.uniform(0.5, 1.5, n)


def _degenerate_small_circle(a, rng, n):
    a["circle"][:, 3] = TINY
    a["radius"] = TINY * rng.uniform(0.5, 1.5, n)


def _nearly_observed(parameters, observed):
    """Observed values 1e-3 from the parameters: a misclosure near zero."""
    def modify(a, rng, n):
        a[observed] = a[parameters] + TINY * rng.normal(size=a[parameters].shape)
    return modify


def _degenerate_similarity(a, rng, n):       # Phi of the similarity 1e-3 from pi/2
    _near_angle_in(a, rng, n, "orientation", 2, np.pi / 2)


def _degenerate_exterior_similarity(a, rng, n):   # transformed photo 1e-3 from phi' = pi/2
    a["orientation"][:, 1:4] = 1e-4 * rng.normal(size=(n, 3))
    a["exterior_orientation"][:, 1] = near(n, np.pi / 2)


def _collinearity_increment_at_gimbal_lock(a, rng, n):
    """R0 exactly at phi = pi/2 (where Eq. (26) in omega, phi, kappa is singular), increments 1e-3."""
    opk = np.column_stack([rng.uniform(-np.pi, np.pi, n), np.full(n, np.pi / 2), rng.uniform(-np.pi, np.pi, n)])
    a.update(collinearity_increment_args(rng, n, np.array([rotation_opk(*e).reshape(9) for e in opk])))
    a["exterior_orientation"][:, :3] = TINY * rng.normal(size=(n, 3))


def _camera_at_gimbal_lock(a, rng, n):
    """Camera models: R0 exactly at phi = pi/2, increments 1e-3 (BAL's angle-axis: |a| 1e-3, near its 0/0)."""
    name = a["_name"]
    opk = np.column_stack([rng.uniform(-np.pi, np.pi, n), np.full(n, np.pi / 2), rng.uniform(-np.pi, np.pi, n)])
    a.update(camera_args(rng, n, name, np.array([rotation_opk(*e).reshape(9) for e in opk])))
    if "exterior_orientation" in a:
        a["exterior_orientation"][:, :3] = TINY * rng.normal(size=(n, 3))


def _observed_exterior_near_gimbal_lock(a, rng, n):
    """R0 with phi 1e-3 from pi/2 (omega and kappa nearly undefined), observed angles 1e-3 from R0's."""
    opk = np.column_stack([rng.uniform(-3, 3, n), near(n, np.pi / 2), rng.uniform(-3, 3, n)])
    a["attitude"] = np.array([rotation_opk(*e).reshape(9) for e in opk])
    a["exterior_orientation"][:, :3] = 1e-4 * rng.normal(size=(n, 3))
    a["exterior_observed"] = np.column_stack([opk, a["exterior_orientation"][:, 3:]]) + TINY * rng.normal(size=(n, 6))


def _absolute_control_increment_at_gimbal_lock(a, rng, n):
    """R0 exactly at phi = pi/2 (where Eq. (1) in omega, phi, kappa is singular), increments 1e-3."""
    opk = np.column_stack([rng.uniform(-np.pi, np.pi, n), np.full(n, np.pi / 2), rng.uniform(-np.pi, np.pi, n)])
    a["attitude"] = np.array([rotation_opk(*e).reshape(9) for e in opk])
    a["orientation"][:, 1:4] = TINY * rng.normal(size=(n, 3))


def _level_increment_at_gimbal_lock(a, rng, n):
    """R0 = R_phi R_omega exactly at phi = pi/2 (omega without effect there), increments 1e-3."""
    a["attitude"] = np.array([rotation_opk(w, np.pi / 2, 0.0).reshape(9) for w in rng.uniform(-np.pi, np.pi, n)])
    a["orientation"] = TINY * rng.normal(size=(n, 2))


DEGENERATE = {
    "absolute_control_increment": _absolute_control_increment_at_gimbal_lock,
    **{f"{name}_increment": _level_increment_at_gimbal_lock for name in
       ("vertical_planes_level", "horizontal_plane_level", "vertical_line_level", "horizontal_lines_level")},
    "collinearity": _degenerate_collinearity,
    "collinearity_increment": _collinearity_increment_at_gimbal_lock,
    **{name: _camera_at_gimbal_lock for name in CAMERA_MODELS},
    "observed_exterior_increment": _observed_exterior_near_gimbal_lock,
    "observed_exterior_attitude": _observed_exterior_near_gimbal_lock,
    "exterior_orientation_similarity_increment": _degenerate_exterior_similarity,
    "camera_camera_distance": _degenerate_distance,
    "point_point_distance": _degenerate_distance,
    "camera_point_distance": _degenerate_distance,
    "vertical_plane": _degenerate_vertical_plane,
    "horizontal_plane": _degenerate_same_height,
    "general_plane": _degenerate_general_plane,
    "vertical_line": _degenerate_vertical_line,
    "horizontal_line_level": _degenerate_same_height,
    "horizontal_line_plan": _degenerate_vertical_plane,
    "general_line": _degenerate_general_line,
    "angle": _degenerate_angle,
    "sphere": _degenerate_sphere,
    "sphere_five_points": _degenerate_sphere_five_points,
    "circle_point": _degenerate_circle_point,
    "circle_plane": _degenerate_circle_plane,
    "sphere_radius": _degenerate_small_sphere,
    "circle_radius": _degenerate_small_circle,
    "cylinder": _degenerate_cylinder,
    "cylinder_axis": _degenerate_cylinder_axis,
    "cylinder_radius": _degenerate_small_cylinder,
    "cylinder_similarity": _degenerate_cylinder_similarity,
    "point_coordinates": _nearly_observed("object_point", "control_coordinates"),
    "observed_exterior": _nearly_observed("exterior_orientation", "exterior_observed"),
    "observed_camera": _nearly_observed("camera", "camera_observed"),
    "point_similarity": _degenerate_similarity,
    "exterior_orientation_similarity": _degenerate_exterior_similarity,
    "sphere_similarity": _degenerate_similarity,
    "circle_similarity": _degenerate_similarity,
    "absolute_control": _degenerate_orientation(2, np.pi / 2),          # phi: gimbal lock
    "scale_from_distance": _degenerate_scale,
    "vertical_plane_trace": _degenerate_trace,
    "vertical_plane_parallel_XZ": _degenerate_orientation(0, np.pi / 2),
    "vertical_plane_parallel_YZ": _degenerate_orientation(0, np.pi / 2),
    "vertical_planes_level": _degenerate_orientation(
        1, np.pi / 2, lambda a, rng, n: a.update(model_2=nearly_coincident(rng, a["model_1"]))),
    "horizontal_plane_level": _degenerate_orientation(1, np.pi / 2, _degenerate_orientation(0, np.pi)),
    "vertical_line_level": _degenerate_orientation(1, np.pi / 2, _model_i_near_model_1),
    "horizontal_line_single_rotation": lambda a, rng, n: (
        a.update(orientation=np.where(np.arange(n) % 2, TINY, np.pi - TINY)), _model_i_near_model_1(a, rng, n)),
    "horizontal_lines_level": _degenerate_orientation(1, np.pi / 2),
    "azimuth_side_along_Y": _degenerate_azimuth,
    "azimuth_side_along_X": _degenerate_azimuth,
}


def near_degenerate(name, rng, n=N):
    args = well_conditioned(name, rng, n)
    args["_name"] = name
    DEGENERATE[name](args, rng, n)
    del args["_name"]
    return args


def ordered(name, args):
    return [args[b.name] for b in entry(name).blocks]


# --------------------------------------------------------------------------
# tests
# --------------------------------------------------------------------------

def test_every_entry_has_near_degenerate_instances():
    missing = sorted(set(NAMES) - set(DEGENERATE))
    assert not missing, f"add near-degenerate instances to tests/test_generated.py for {missing}"


@pytest.mark.parametrize("name", NAMES)
def test_well_conditioned_instances(name, rng):
    check_entry(name, ordered(name, well_conditioned(name, rng)), FD_RTOL)


@pytest.mark.parametrize("name", NAMES)
def test_near_degenerate_instances(name, rng):
    check_entry(name, ordered(name, near_degenerate(name, rng)), FD_RTOL_DEGENERATE,
                SYMPY_RTOL_DEGENERATE)


@pytest.mark.parametrize("name", NAMES)
def test_leading_axes_broadcast(name, rng):
    """Instances laid out (4, 5) give the same numbers as 20 in a row."""
    args = ordered(name, well_conditioned(name, rng))
    F, J = conditions.function(name)(*args)
    F2, J2 = conditions.function(name)(*(np.reshape(a, (4, 5) + np.shape(a)[1:]) for a in args))
    assert F2.shape == (4, 5) + F.shape[1:]
    np.testing.assert_array_equal(F2.reshape(F.shape), F)
    for block in J:
        np.testing.assert_array_equal(J2[block].reshape(J[block].shape), J[block])


def test_checker_detects_a_wrong_jacobian(rng):
    """The comparisons above are not vacuous: an error of 1e-5 of the row scale is caught."""
    name = "general_plane"
    args = ordered(name, well_conditioned(name, rng))
    F, J = conditions.function(name)(*args)
    scale = row_scale(J)[..., None]
    wrong = J["point_3"].copy()
    wrong[7, 0, 1] += 1e-5 * scale[7, 0, 0]
    with pytest.raises(AssertionError, match="central differences"):
        assert_close("general_plane: J[point_3] vs central differences", wrong,
                     central_differences(name, args, 2), scale, FD_RTOL)
