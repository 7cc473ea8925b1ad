"""Numeric instances of the catalogue's conditions, for the tests (numpy only, no sympy).

Each :class:`~photolib.symbolic.core.Condition` carries its own test data next to its model:
``well_conditioned`` and ``near_degenerate`` (``(args, rng, n) -> None``, changing in place the
dict {block name: array of n instances} built from the block defaults; tests/test_generated.py) and,
for a constraint on object points, ``true_geometry`` (``(rng, n) -> (points (n, 3), shape parameters
or None, a direction off the geometry)``; tests/test_constraints.py).  The helpers they share are here.
"""
import numpy as np

from photolib.model.rotation import apply_rotation_increment, rotation_opk

TINY = 1e-3           # "nearly": lengths and angles this far from degenerate


def unit(v):
    return v / np.linalg.norm(v)


def unit_vectors(rng, n):
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def perpendicular_units(rng, u):
    """A unit vector perpendicular to each row of u."""
    v = np.cross(u, rng.normal(size=u.shape))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def near(n, value):
    """value -/+ TINY, alternating sign: the angles 1e-3 from a singular one."""
    return value + TINY * np.where(np.arange(n) % 2, 1.0, -1.0)


def nearly_coincident(rng, point):
    return point + TINY * unit_vectors(rng, len(point))


def near_angle_in(args, n, block, index, value):
    """Angle number ``index`` of ``block`` 1e-3 from ``value``."""
    args[block] = args[block].copy()
    args[block][:, index] = near(n, value)


def near_orientation_angle(index, value, also=None):
    """near_degenerate: angle number ``index`` of the orientation block 1e-3 from ``value``; optionally more."""
    def modify(a, rng, n):
        near_angle_in(a, n, "orientation", index, value)
        if also:
            also(a, rng, n)
    return modify


def nearly_observed(parameters, observed):
    """near_degenerate: observed values 1e-3 from the parameters, a misclosure near zero."""
    def modify(a, rng, n):
        a[observed] = a[parameters] + TINY * rng.normal(size=a[parameters].shape)
    return modify


def similarity_near_gimbal_lock(a, rng, n):
    """near_degenerate: Phi of the similarity 1e-3 from pi/2."""
    near_angle_in(a, n, "orientation", 2, np.pi / 2)


def attitudes_at_gimbal_lock(rng, n):
    """n rotations exactly at phi = pi/2 (omega, kappa any), flattened row by row (n, 9)."""
    opk = np.column_stack([rng.uniform(-np.pi, np.pi, n), np.full(n, np.pi / 2), rng.uniform(-np.pi, np.pi, n)])
    return np.array([rotation_opk(*e).reshape(9) for e in opk])


def random_attitudes(rng, n):
    """n rotation matrices of any attitude (QR of normal matrices), flattened row by row (n, 9)."""
    Q, T = np.linalg.qr(rng.normal(size=(n, 3, 3)))
    Q = Q * np.sign(np.diagonal(T, axis1=1, axis2=2))[:, None, :]
    Q[np.linalg.det(Q) < 0] *= -1.0
    return Q.reshape(n, 9)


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


def frame(rng):
    """Two orthonormal vectors e1, e2 and their normal e3, in general position."""
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return q[:, 0], q[:, 1], q[:, 2]


def spread(rng, n):
    """n well-separated parameters in [-5, 5] (no two points nearly coincide)."""
    return np.linspace(-5, 5, n) + rng.uniform(-0.5, 0.5, n)


def on_circle(rng, n, e1, e2):
    """n well-separated unit vectors in the plane of e1, e2."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False) + rng.uniform(0, 0.5, n)
    return np.outer(np.cos(t), e1) + np.outer(np.sin(t), e2)
