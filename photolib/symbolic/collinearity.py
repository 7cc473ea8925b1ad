"""Collinearity, Eq. (26): the backbone of the simultaneous system."""
import numpy as np
import sympy as sp

from .core import Block, Condition, point
from .instances import TINY, attitudes_at_gimbal_lock, collinearity_args, collinearity_increment_args, near
from .rotation import R_increment, R_opk

omega, phi, kappa = sp.symbols("omega phi kappa", real=True)
Xc, Yc, Zc = sp.symbols("X_c Y_c Z_c", real=True)
x, y = sp.symbols("x y", real=True)
f, x0, y0 = sp.symbols("f x_0 y_0", real=True)

exterior = Block("exterior_orientation", "exterior_orientation", (omega, phi, kappa, Xc, Yc, Zc))
obj = point("object_point", "j")
photo = Block("photo_coordinates", "observation", (x, y))
interior = Block("interior_orientation", "constant", (f, x0, y0))

# The local rotation increment R <- R(dtheta) R0 (any attitude): the photo's unknowns are the
# increment (d_omega, d_phi, d_kappa) about its current attitude R0 and its camera station.
d_omega, d_phi, d_kappa = sp.symbols("d_omega d_phi d_kappa", real=True)
exterior_increment = Block("exterior_orientation", "exterior_orientation", (d_omega, d_phi, d_kappa, Xc, Yc, Zc))
attitude = Block("attitude", "constant", sp.symbols("r_11 r_12 r_13 r_21 r_22 r_23 r_31 r_32 r_33", real=True))


def attitude_matrix():
    """R = R(dtheta) R0, R0 the photo's current attitude (the constant block of nine elements)."""
    return R_increment(d_omega, d_phi, d_kappa) * sp.Matrix(3, 3, attitude.symbols)


def _photo_coordinates(M):
    """F = observed minus computed photo coordinates of Eq. (26) with the attitude M."""
    U, V, W = M * (sp.Matrix(obj.symbols) - sp.Matrix([Xc, Yc, Zc]))
    return sp.Matrix([x - x0 + f * U / W, y - y0 + f * V / W])


# test data (photolib.symbolic.instances)

def _in_front(a, rng, n):
    a.update(collinearity_args(rng, n))


def _at_gimbal_lock(a, rng, n):
    a.update(collinearity_args(rng, n, phi=near(n, np.pi / 2)))


def _in_front_of_any_attitude(a, rng, n):
    a.update(collinearity_increment_args(rng, n))


def _increment_at_gimbal_lock(a, rng, n):
    """R0 exactly at phi = pi/2 (where Eq. (26) in omega, phi, kappa is singular), increments 1e-3."""
    a.update(collinearity_increment_args(rng, n, attitudes_at_gimbal_lock(rng, n)))
    a["exterior_orientation"][:, :3] = TINY * rng.normal(size=(n, 3))


# the conditions

def _collinearity():
    F = _photo_coordinates(R_opk(omega, phi, kappa))
    return Condition(
        eq="26", name="collinearity", family="collinearity", kind="observed",
        well_conditioned=_in_front, near_degenerate=_at_gimbal_lock,
        title="collinearity of camera station, object point and image point",
        blocks=[exterior, obj, photo, interior], expression=F,
        count="2 per observed image point", independent=lambda n: 2 * n,
        min_points=1, shared=1, repeat=False,
        doc=("Eq. (26): x - x0 = -f U/W, y - y0 = -f V/W with [U V W] = M (X - Xc), "
             "M = R_kappa R_phi R_omega.  F is observed minus computed photo "
             "coordinates; linearized it is v + B Delta + B.. Delta.. = F0."),
    )


def _collinearity_increment():
    return Condition(
        eq="26", name="collinearity_increment", family="collinearity", kind="observed",
        well_conditioned=_in_front_of_any_attitude, near_degenerate=_increment_at_gimbal_lock,
        title="collinearity with the photo attitude as a local increment (any attitude)",
        blocks=[exterior_increment, obj, photo, interior, attitude], expression=_photo_coordinates(attitude_matrix()),
        count="2 per observed image point", independent=lambda n: 2 * n,
        min_points=1, shared=1, repeat=False,
        doc=("Eq. (26) with M = R(dtheta) R0: R0 = [r_11 .. r_33] the photo's current attitude "
             "(row by row), R(dtheta) = R_kappa(d_kappa) R_phi(d_phi) R_omega(d_omega) the "
             "local increment.  The adjustment evaluates it at dtheta = 0 and updates "
             "R <- R(dtheta) R0 (photolib.rotation.apply_rotation_increment): its Jacobian "
             "with respect to dtheta has full rank at every attitude, where the one of "
             "omega, phi, kappa loses rank at phi = +-pi/2 (gimbal lock)."),
    )


CONDITIONS = [_collinearity(), _collinearity_increment()]
