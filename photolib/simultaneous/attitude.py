"""A photo's attitude at any angle: the local increment, omega-phi-kappa as output, gimbal lock.

The solvers (the bundle, resection, relative orientation) carry a photo's
attitude as its rotation matrix R and correct it by the local increment
R <- R(dtheta) R0 (photolib.model.rotation.apply_rotation_increment); the
Jacobians of Eq. (26) with respect to dtheta come from the generated
``collinearity_increment`` and have full rank at every attitude.  omega,
phi, kappa (R = R_kappa R_phi R_omega) stay the input and output form; at
phi = +-pi/2 (a camera looking along +-X) only omega -+ kappa is defined
(gimbal lock), so results near it also give R.
"""
import numpy as np

from ..generated.collinearity import collinearity_increment
from ..generated.datum import observed_exterior_increment

__all__ = ["GIMBAL_LOCK", "near_gimbal_lock", "opk_jacobian", "collinearity_at"]

# Within this angle (radians) of phi = +-pi/2, omega and kappa are nearly undefined (gimbal lock):
# their standard deviations are amplified by 1 / cos(phi) > 57, and reports give R as well.
GIMBAL_LOCK = np.deg2rad(1.0)


def near_gimbal_lock(phi):
    """True where phi is within :data:`GIMBAL_LOCK` of +-pi/2."""
    return np.abs(np.asarray(phi, dtype=float)) > np.pi / 2 - GIMBAL_LOCK


def opk_jacobian(rotations):
    """(P, 6, 6): d(omega, phi, kappa, Xc, Yc, Zc) / d(d_omega, d_phi, d_kappa, Xc, Yc, Zc) at dtheta = 0.

    Propagates a covariance of the increment and station to the output form.
    The angle block is J of the generated ``observed_exterior_increment``
    (F = opk(R(dtheta) R0) - l, from sympy); its omega and kappa rows are
    not finite exactly at gimbal lock.
    """
    R = np.asarray(rotations, dtype=float).reshape(-1, 3, 3)
    T = np.broadcast_to(np.eye(6), (len(R), 6, 6)).copy()
    if len(R):
        with np.errstate(all="ignore"):
            _, J = observed_exterior_increment(np.zeros((len(R), 6)), np.zeros((len(R), 6)), R.reshape(-1, 9))
        T[:, :3, :3] = J["exterior_orientation"][:, :3, :3]
    return T


def collinearity_at(rotation, station, object_points, photo_coordinates, interior):
    """(F, J) of Eq. (26) at attitude R and camera station, J["exterior_orientation"] by (dtheta, Xc, Yc, Zc).

    ``rotation`` (3, 3) or (N, 3, 3), ``station`` (3,) or (N, 3); the
    increment is zero (the generated ``collinearity_increment``).
    """
    R = np.asarray(rotation, dtype=float)
    C = np.asarray(station, dtype=float)
    increment = np.concatenate([np.zeros(C.shape[:-1] + (3,)), C], axis=-1)
    return collinearity_increment(increment, object_points, photo_coordinates, interior,
                                  R.reshape(R.shape[:-2] + (9,)))
