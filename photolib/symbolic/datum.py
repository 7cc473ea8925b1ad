"""Absolute control, weighted approximations and the datum of the simultaneous system.

The paper augments collinearity, Eq. (26), with relative control; a bundle
also needs (a) observed coordinates of control points, full or partial, and
weighted approximate values of the unknowns, and (b) for the datum analysis
(photolib.datum) the effect of the seven-parameter similarity of Eq. (1)
on *every* kind of unknown: object points and camera stations move as
X' = s R (X - X_r) + X_r + C, a photo's attitude becomes M' = M R^T, and
the shape parameters of Eq. (50) and (53) follow their centre and radius.
Evaluated at the identity (s = 1, omega = phi = kappa = 0, C = 0), the
Jacobians with respect to the orientation block are the columns of the
datum matrix G (unknowns x 7).
"""
import numpy as np
import sympy as sp

from photolib.model.rotation import rotation_opk

from .collinearity import attitude, attitude_matrix, exterior_increment
from .core import Block, Condition, point
from .instances import TINY, near, nearly_observed, similarity_near_gimbal_lock
from .rotation import R_opk
from .shapes import circle, sphere
from .similarity import Omega, Phi, Kappa, orientation, reduction, s, similar as _similar

omega, phi, kappa = sp.symbols("omega phi kappa", real=True)
Xc, Yc, Zc = sp.symbols("X_c Y_c Z_c", real=True)
exterior = Block("exterior_orientation", "exterior_orientation", (omega, phi, kappa, Xc, Yc, Zc))
exterior_observed = Block("exterior_observed", "observation",
                          sp.symbols("omega_o phi_o kappa_o X_co Y_co Z_co", real=True))
object_point = point("object_point", "j")
coordinates = Block("control_coordinates", "observation", sp.symbols("X_o Y_o Z_o", real=True))


# test data (photolib.symbolic.instances)

def _observed_near_gimbal_lock(a, rng, n):
    """R0 with phi 1e-3 from pi/2 (omega and kappa nearly undefined), observed angles 1e-3 from R0's."""
    opk = np.column_stack([rng.uniform(-3, 3, n), near(n, np.pi / 2), rng.uniform(-3, 3, n)])
    a["attitude"] = np.array([rotation_opk(*e).reshape(9) for e in opk])
    a["exterior_orientation"][:, :3] = 1e-4 * rng.normal(size=(n, 3))
    a["exterior_observed"] = np.column_stack([opk, a["exterior_orientation"][:, 3:]]) + TINY * rng.normal(size=(n, 6))


def _observed_angles_within_06(a, rng, n):
    a["exterior_observed"][:, :3] = rng.uniform(-0.6, 0.6, (n, 3))


def _increments_within_03(a, rng, n):      # keep R(dtheta) R0 R^T R0^T from gimbal lock
    a["exterior_orientation"][:, :3] = rng.uniform(-0.3, 0.3, (n, 3))


def _transformed_photo_near_gimbal_lock(a, rng, n):
    """The transformed photo 1e-3 from phi' = pi/2."""
    a["orientation"][:, 1:4] = 1e-4 * rng.normal(size=(n, 3))
    a["exterior_orientation"][:, 1] = near(n, np.pi / 2)


def _opk(M):
    """(omega, phi, kappa) of M = R_kappa R_phi R_omega (photolib.rotation.opk_from_matrix)."""
    return [sp.atan2(-M[2, 1], M[2, 2]), sp.asin(M[2, 0]), sp.atan2(-M[1, 0], M[0, 0])]


def _opk_minus_observed(M, observed):
    """(omega, phi, kappa) of M minus observed angles, omega and kappa wrapped to (-pi, pi].

    omega = atan2(-M32, M33), phi = atan2(M31, hypot(M32, M33)), kappa =
    atan2(-M21, M11) (photolib.rotation.opk_from_matrix); the differences
    omega - omega_o are written atan2(sin, cos) so that no 2 pi jump occurs.
    """
    w, p, k = observed
    return [sp.atan2(-M[2, 1] * sp.cos(w) - M[2, 2] * sp.sin(w), M[2, 2] * sp.cos(w) - M[2, 1] * sp.sin(w)),
            sp.atan2(M[2, 0], sp.sqrt(M[2, 1] ** 2 + M[2, 2] ** 2)) - p,
            sp.atan2(-M[1, 0] * sp.cos(k) - M[0, 0] * sp.sin(k), M[0, 0] * sp.cos(k) - M[1, 0] * sp.sin(k))]


def _point_coordinates():
    F = sp.Matrix(object_point.symbols) - sp.Matrix(coordinates.symbols)
    return Condition(
        eq="1", name="point_coordinates", family="datum", kind="observed",
        near_degenerate=nearly_observed("object_point", "control_coordinates"),
        title="observed coordinates of an object point (absolute control, approximate values)",
        blocks=[object_point, coordinates], expression=F,
        count="1 per known coordinate", independent=lambda n: 3, min_points=1, shared=1,
        doc=("F = X_j - X_o: the control coordinates (X, Y, Z) of Eq. (1) used in the "
             "simultaneous system, full or partial (keep the rows of the known "
             "coordinates), observed with a standard deviation, exact (a constraint), or "
             "a weighted approximate value of an unknown point."),
    )


def _observed_exterior():
    F = sp.Matrix(exterior.symbols) - sp.Matrix(exterior_observed.symbols)
    return Condition(
        eq="26", name="observed_exterior", family="datum", kind="observed",
        near_degenerate=nearly_observed("exterior_orientation", "exterior_observed"),
        title="observed (approximate) exterior orientation of a photo",
        blocks=[exterior, exterior_observed], expression=F,
        count="1 per observed parameter", independent=lambda n: 6, min_points=0,
        doc=("F = (omega, phi, kappa, Xc, Yc, Zc) - observed values: weighted approximate "
             "values of the photo parameters of Eq. (26), or, exact, a photo held fixed "
             "(a minimal datum constraint)."),
    )


def _observed_exterior_increment():
    observed = exterior_observed.symbols
    angles = _opk_minus_observed(attitude_matrix(), observed[:3])
    F = sp.Matrix(angles + [exterior_increment.symbols[3 + c] - observed[3 + c] for c in range(3)])
    return Condition(
        eq="26", name="observed_exterior_increment", family="datum", kind="observed",
        near_degenerate=_observed_near_gimbal_lock,
        title="observed (approximate) exterior orientation of a photo, attitude as a local increment",
        blocks=[exterior_increment, exterior_observed, attitude], expression=F,
        count="1 per observed parameter", independent=lambda n: 6, min_points=0,
        doc=("observed_exterior with the photo's attitude R = R(dtheta) R0 (R0 the current "
             "attitude, r_11 .. r_33 row by row, dtheta the local increment of "
             "collinearity_increment): F = (omega, phi, kappa of R, Xc, Yc, Zc) - observed "
             "values, the angle differences of omega and kappa wrapped to (-pi, pi].  Its "
             "Jacobian with respect to dtheta at dtheta = 0 is d(omega, phi, kappa)/d(dtheta): "
             "it also carries cofactors of the increment to omega, phi, kappa.  Singular at "
             "phi = +-pi/2, where omega and kappa are not separately defined."),
    )


def _observed_exterior_attitude():
    observed = exterior_observed.symbols
    difference = attitude_matrix() * R_opk(*observed[:3]).T          # R R_o^T: the identity when R = R_o
    F = sp.Matrix(_opk(difference) + [exterior_increment.symbols[3 + c] - observed[3 + c] for c in range(3)])
    return Condition(
        eq="26", name="observed_exterior_attitude", family="datum", kind="observed",
        near_degenerate=_observed_near_gimbal_lock,
        title="a photo's attitude held as a whole (exact), free of gimbal lock",
        blocks=[exterior_increment, exterior_observed, attitude], expression=F,
        count="3 for the attitude, 1 per held station coordinate", independent=lambda n: 6, min_points=0,
        doc=("observed_exterior_increment when omega, phi and kappa are held together: the "
             "angle rows are omega, phi, kappa of R(dtheta) R0 R_o^T, R_o = R_kappa R_phi R_omega "
             "of the held angles, i.e. the small rotation between the current and the held "
             "attitude.  It vanishes where R = R_o and its Jacobian with respect to dtheta is "
             "regular at every attitude, also at phi = +-pi/2 where the rows of omega and "
             "kappa of observed_exterior_increment become dependent.  Used for exact holds (its "
             "dependence on the held angles loses rank at gimbal lock, like the angles themselves)."),
    )


def _exterior_orientation_similarity():
    M = R_opk(omega, phi, kappa) * R_opk(Omega, Phi, Kappa).T
    F = sp.Matrix(_opk(M) + list(_similar((Xc, Yc, Zc)))) - sp.Matrix(exterior_observed.symbols)
    return Condition(
        eq="1,26", name="exterior_orientation_similarity", family="datum", kind="sequential",
        well_conditioned=_observed_angles_within_06, near_degenerate=_transformed_photo_near_gimbal_lock,
        title="a photo's exterior orientation under the similarity X' = s R (X - X_r) + X_r + C",
        blocks=[orientation, exterior, exterior_observed, reduction], expression=F,
        count="6 per photo", independent=lambda n: 6, min_points=0,
        doc=("Object space transformed by Eq. (1) about X_r: the camera station moves like a "
             "point, Xc' = s R (Xc - X_r) + X_r + C, and the photo ~ M (X - Xc) needs "
             "M' = M R^T (photolib.rotation conventions), so (omega', phi', kappa') = "
             "opk(M R^T) with phi' = asin(M'31), omega' = atan2(-M'32, M'33), kappa' = "
             "atan2(-M'21, M'11). F = transformed - exterior_observed. At the identity "
             "J['orientation'] is the 6 x 7 block of a photo in the datum matrix G "
             "(singular at phi = +-pi/2)."),
    )


def _exterior_orientation_similarity_increment():
    R0 = sp.Matrix(3, 3, attitude.symbols)
    increment = attitude_matrix() * R_opk(Omega, Phi, Kappa).T * R0.T     # M' = R(dtheta') R0
    observed = exterior_observed.symbols
    F = sp.Matrix(_opk(increment) + list(_similar(exterior_increment.symbols[3:]))) - sp.Matrix(observed)
    return Condition(
        eq="1,26", name="exterior_orientation_similarity_increment", family="datum", kind="sequential",
        well_conditioned=_increments_within_03, near_degenerate=_transformed_photo_near_gimbal_lock,
        title="a photo's attitude increment and camera station under the similarity of Eq. (1)",
        blocks=[orientation, exterior_increment, exterior_observed, reduction, attitude], expression=F,
        count="6 per photo", independent=lambda n: 6, min_points=0,
        doc=("exterior_orientation_similarity in the increment form of collinearity_increment: "
             "the attitude R(dtheta) R0 becomes M' = R(dtheta) R0 R^T = R(dtheta') R0, so the "
             "increment after the similarity is dtheta' = opk(R(dtheta) R0 R^T R0^T); the camera "
             "station moves like a point.  At the identity and dtheta = 0, J['orientation'] is "
             "the 6 x 7 block of a photo in the datum matrix G at any attitude R0."),
    )


def _sphere_similarity():
    a, b, c, d = sphere.symbols
    centre = _similar((a, b, c))
    r2 = s**2 * (a**2 + b**2 + c**2 + d)
    observed = Block("sphere_observed", "observation", sp.symbols("a_o b_o c_o d_o", real=True))
    F = sp.Matrix(list(centre) + [r2 - centre.dot(centre)]) - sp.Matrix(observed.symbols)
    return Condition(
        eq="1,50", name="sphere_similarity", family="datum", kind="sequential",
        near_degenerate=similarity_near_gimbal_lock,
        title="sphere parameters (a, b, c, d) under the similarity of Eq. (1)",
        blocks=[orientation, sphere, observed, reduction], expression=F,
        count="4 per sphere", independent=lambda n: 4, min_points=0,
        doc=("The centre (a, b, c) of Eq. (50) moves like a point, the radius "
             "sqrt(a^2 + b^2 + c^2 + d) is multiplied by s, and d' = s^2 r^2 - |centre'|^2."),
    )


def _circle_similarity():
    X0, Y0, Z0, R = circle.symbols
    observed = Block("circle_observed", "observation", sp.symbols("X_0o Y_0o Z_0o R_o", real=True))
    F = sp.Matrix(list(_similar((X0, Y0, Z0))) + [s * R]) - sp.Matrix(observed.symbols)
    return Condition(
        eq="1,53", name="circle_similarity", family="datum", kind="sequential",
        near_degenerate=similarity_near_gimbal_lock,
        title="circle parameters (X0, Y0, Z0, R) under the similarity of Eq. (1)",
        blocks=[orientation, circle, observed, reduction], expression=F,
        count="4 per circle", independent=lambda n: 4, min_points=0,
        doc="The centre (X0, Y0, Z0) of Eq. (53) moves like a point, the radius R' = s R.",
    )


def _point_similarity():
    observed = Block("point_observed", "observation", sp.symbols("X_o Y_o Z_o", real=True))
    F = _similar(object_point.symbols) - sp.Matrix(observed.symbols)
    return Condition(
        eq="1", name="point_similarity", family="datum", kind="sequential",
        near_degenerate=similarity_near_gimbal_lock,
        title="an object point or camera station under the similarity of Eq. (1) about X_r",
        blocks=[orientation, object_point, observed, reduction], expression=F,
        count="3 per point", independent=lambda n: 3, min_points=1, shared=1,
        doc="X' = s R (X - X_r) + X_r + C, Eq. (1) about the reduction point X_r.",
    )


CONDITIONS = [_point_coordinates(), _observed_exterior(), _observed_exterior_increment(), _observed_exterior_attitude(),
              _point_similarity(),
              _exterior_orientation_similarity(), _exterior_orientation_similarity_increment(),
              _sphere_similarity(), _circle_similarity()]
