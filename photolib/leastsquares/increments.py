"""Local rotation increments of the sequential system: R <- R(dtheta) R0 at any attitude.

The Gauss-Helmert engine (photolib.leastsquares.dense) steps a rotation
as a local increment where the paper's angles are singular: omega, phi,
kappa of Eq. (1) (generated ``absolute_control_increment``) and the
levelling omega, phi of R_phi R_omega, Eq. (15)-(22) (the generated
``*_level_increment`` forms).  The conditions are evaluated at dtheta = 0
about the current rotation R0; after each step the angles are read back
from R, so omega, phi, kappa stay the reported form.
"""
import math

import numpy as np

from .. import conditions
from ..generated.sequential import absolute_control_increment
from ..model.rotation import apply_rotation_increment, opk_from_matrix, rotation_opk

__all__ = ["LEVEL_FORMS", "at_increment", "absolute_control_at_increment", "level_at_increment",
    "rotation_step"]


def at_increment(orientation):
    """(orientation with dtheta = 0, R0 row by row) of Eq. (1) in increment form; orientation (..., 7)."""
    at = np.array(orientation, dtype=float)
    R0 = np.array([rotation_opk(*o) for o in at[..., 1:4].reshape(-1, 3)]).reshape(at.shape[:-1] + (9,))
    at[..., 1:4] = 0.0
    return at, R0


def absolute_control_at_increment(orientation, model_point, control_point):
    """absolute_control_increment called with absolute_control's arguments (dtheta = 0 about R0)."""
    at, R0 = at_increment(orientation)
    return absolute_control_increment(at, model_point, control_point, R0)


# The levelling conditions in (omega, phi), R = R_phi R_omega, and their local increment forms
LEVEL_FORMS = {name: f"{name}_increment" for name in
               ("vertical_planes_level", "horizontal_plane_level", "vertical_line_level", "horizontal_lines_level")}


def level_at_increment(name, orientation, *blocks):
    """The increment form of a levelling condition called with its (omega, phi) arguments (dtheta = 0 about R0)."""
    angles = np.asarray(orientation, dtype=float).reshape(-1, 2)
    R0 = np.array([rotation_opk(w, p, 0.0) for w, p in angles]).reshape(np.shape(orientation)[:-1] + (9,))
    return conditions.evaluate(LEVEL_FORMS[name], np.zeros(np.shape(orientation)), *blocks, R0)


def _level_step(angles, d):
    """(omega, phi) of R_phi(d_phi) R_omega(d_omega) R_phi(phi) R_omega(omega), read from its third row."""
    R = apply_rotation_increment(rotation_opk(angles[0], angles[1], 0.0), [d[0], d[1], 0.0])
    r3 = R[2]
    return np.array([math.atan2(-r3[1], r3[2]), math.atan2(r3[0], math.hypot(r3[1], r3[2]))])


def rotation_step(x, cols, dx, local):
    """x + dx; with ``local`` the rotation columns as R <- R(dtheta) R0, the angles read back from R."""
    x = x.copy()
    if local is None:
        x[cols] += dx
        return x
    step = np.zeros(len(x))
    step[cols] = dx
    rot = list(local)
    if len(rot) == 2:
        new = _level_step(x[rot], step[rot])
    else:
        new = np.array(opk_from_matrix(apply_rotation_increment(rotation_opk(*x[rot]), step[rot])))
    x[cols] += dx
    x[rot] = x[rot] - step[rot] + np.remainder(new - (x[rot] - step[rot]) + math.pi, 2 * math.pi) - math.pi
    return x
