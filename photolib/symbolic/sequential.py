"""Conditions of the sequential system: absolute orientation, Eq. (1)-(25).

Model coordinates (x, y, z) of a relatively oriented model are the
observations here; the unknowns are the absolute-orientation parameters
that each case of the paper solves for.
"""
import numpy as np
import sympy as sp

from photolib.model.rotation import rotation_opk

from .collinearity import attitude
from .core import Block, Condition, point
from .instances import TINY, attitudes_at_gimbal_lock, near_orientation_angle, nearly_coincident
from .rotation import R_increment, R_kappa, R_line, R_omega, R_opk, R_phi

s, omega, phi, kappa = sp.symbols("s omega phi kappa", real=True)
Cx, Cy, Cz = sp.symbols("C_x C_y C_z", real=True)
alpha, beta, tau = sp.symbols("alpha beta tau", real=True)

m1, m2, mi, mr, mt = (point(f"model_{k}", k, role="model_point") for k in ("1", "2", "i", "r", "t"))
model = point("model_point", "m", role="model_point")
d1i = sp.Matrix(mi.symbols) - sp.Matrix(m1.symbols)


# test data (photolib.symbolic.instances)

def _increment_at_gimbal_lock(a, rng, n):
    """R0 exactly at phi = pi/2 (where Eq. (1) in omega, phi, kappa is singular), increments 1e-3."""
    a["attitude"] = attitudes_at_gimbal_lock(rng, n)
    a["orientation"][:, 1:4] = TINY * rng.normal(size=(n, 3))


def _level_increment_at_gimbal_lock(a, rng, n):
    """R0 = R_phi R_omega exactly at phi = pi/2 (omega without effect there), increments 1e-3."""
    a["attitude"] = np.array([rotation_opk(w, np.pi / 2, 0.0).reshape(9) for w in rng.uniform(-np.pi, np.pi, n)])
    a["orientation"] = TINY * rng.normal(size=(n, 2))


def _scale_from_a_short_side(a, rng, n):     # model length d = 1e-3
    a["model_t"] = nearly_coincident(rng, a["model_r"])
    a["known_distance"] = a["orientation"] * TINY


def _trace_near_singular(a, rng, n):         # alpha 1e-3 from pi/2 (beta barely matters) or pi
    a["orientation"] = a["orientation"].copy()
    a["orientation"][:, 0] = np.where(np.arange(n) % 2, np.pi / 2 + TINY, np.pi - TINY)


def _model_i_near_model_1(a, rng, n):
    a["model_i"] = nearly_coincident(rng, a["model_1"])


def _model_2_near_model_1(a, rng, n):
    a["model_2"] = nearly_coincident(rng, a["model_1"])


def _tau_near_0_or_pi(a, rng, n):
    a["orientation"] = np.where(np.arange(n) % 2, TINY, np.pi - TINY)
    _model_i_near_model_1(a, rng, n)


def _azimuth_near_0_or_pi(a, rng, n):        # kappa 1e-3 from 0 and pi, side of length 1e-3
    a["orientation"] = np.where(np.arange(n) % 2, TINY, np.pi - TINY)
    a["leveled_i"] = nearly_coincident(rng, a["leveled_1"])


def _angles(*symbols):
    return Block("orientation", "orientation", tuple(symbols))


def _absolute_control():
    X = Block("control_point", "observation", sp.symbols("X Y Z", real=True))
    F = s * R_opk(omega, phi, kappa) * sp.Matrix(model.symbols) + sp.Matrix([Cx, Cy, Cz]) - sp.Matrix(X.symbols)
    return Condition(
        eq="1", name="absolute_control", family="sequential", kind="sequential",
        near_degenerate=near_orientation_angle(2, np.pi / 2),
        title="similarity transformation X = s R x + C of a model point",
        blocks=[_angles(s, omega, phi, kappa, Cx, Cy, Cz), model, X], expression=F,
        count="3 per full control point, 1 per known coordinate",
        independent=lambda n: 3 * n, min_points=1, shared=1,
        doc=("Eq. (1): F = s R(omega, phi, kappa) x + C - X, R = R_kappa R_phi R_omega. "
             "With X = 0 the value is the transformed point, and the Jacobians give the "
             "chain rule for any condition written in object space."),
    )


def _absolute_control_increment():
    X = Block("control_point", "observation", sp.symbols("X Y Z", real=True))
    d_omega, d_phi, d_kappa = sp.symbols("d_omega d_phi d_kappa", real=True)
    R = R_increment(d_omega, d_phi, d_kappa) * sp.Matrix(3, 3, attitude.symbols)
    F = s * R * sp.Matrix(model.symbols) + sp.Matrix([Cx, Cy, Cz]) - sp.Matrix(X.symbols)
    return Condition(
        eq="1", name="absolute_control_increment", family="sequential", kind="sequential",
        near_degenerate=_increment_at_gimbal_lock,
        title="Eq. (1) with the rotation as a local increment R = R(dtheta) R0 (any attitude)",
        blocks=[_angles(s, d_omega, d_phi, d_kappa, Cx, Cy, Cz), model, X, attitude], expression=F,
        count="3 per full control point, 1 per known coordinate",
        independent=lambda n: 3 * n, min_points=1, shared=1,
        doc=("Eq. (1): F = s R(dtheta) R0 x + C - X, R0 = [r_11 .. r_33] the current rotation "
             "(row by row), dtheta = (d_omega, d_phi, d_kappa) its local increment, linearized at "
             "dtheta = 0. The Jacobian with respect to dtheta has full rank at every attitude, "
             "where the one of absolute_control with respect to (omega, phi, kappa) loses rank at "
             "phi = +-90 degrees; the adjustment steps R <- R(dtheta) R0 and reports omega, phi, kappa."),
    )


def _scale_from_distance():
    D = Block("known_distance", "observation", (sp.Symbol("D", positive=True),))
    diff = sp.Matrix(mr.symbols) - sp.Matrix(mt.symbols)
    F = sp.Matrix([s - D.symbols[0] / sp.sqrt(diff.dot(diff))])
    return Condition(
        eq="2-4", name="scale_from_distance", family="sequential", kind="sequential",
        near_degenerate=_scale_from_a_short_side,
        title="scale s from a known distance D and its model length d",
        blocks=[_angles(s), mr, mt, D], expression=F,
        count="1 per known distance", independent=lambda n: 1, min_points=2, shared=2,
        doc=("Eq. (2): s = (1/n) sum D_i/d_i with d_i from Eq. (3) (base, camera stations) "
             "or Eq. (4) (points r, t). Each distance gives F = s - D/d = 0; equal weights "
             "give the plain mean of Eq. (2), weights 1/sigma^2(D/d) the weighted mean."),
    )


def _vertical_plane_trace():
    R = R_line(sp.cos(beta), sp.sin(beta), 0, alpha)
    xp = R * d1i
    F = sp.Matrix([sp.simplify(xp[1] * sp.cos(beta) - xp[0] * sp.sin(beta))])
    return Condition(
        eq="5-12", name="vertical_plane_trace", family="sequential", kind="sequential",
        near_degenerate=_trace_near_singular,
        title="one vertical plane: rotation alpha about its trace at azimuth beta",
        blocks=[_angles(alpha, beta), m1, mi], expression=F,
        count="n - 1 for n >= 3 points; unknowns alpha, beta",
        independent=lambda n: n - 1, min_points=3, shared=1, repeat=True,
        doc=("Eq. (12): (xi - x1) cos(alpha) sin(beta) - (yi - y1) cos(alpha) cos(beta) "
             "+ (zi - z1) sin(alpha) = 0, from Eq. (8) in Eq. (11), derived here as "
             "(y'i - y'1) cos(beta) - (x'i - x'1) sin(beta) with x' = R(alpha, beta) x."),
        printed=(r"R_{31} = \lambda\gamma(1 - \cos\alpha) + \mu \sin\alpha"),
        note=("Eq. (5) prints element (3, 1) as lambda gamma (1 - cos alpha) + mu sin alpha; "
              "the rotation about a directed line needs - mu sin alpha (the printed matrix "
              "is not orthogonal). Eq. (8) and (12) are consistent with the corrected sign. "
              "The slip is in row 3 only; Eq. (12) uses rows 1 and 2 of Eq. (8) (x', y'), so "
              "this generated Eq. (12) cannot see it. It matters when the printed R is applied "
              "to the model: distances change (chapter 11's example, alpha = -0.39, beta = -0.12: "
              "by up to 5 %, photolib.sequential.paper.printed_eq5_distance_change; the bound "
              "grows with sin(alpha) sin(beta))."),
    )


def _vertical_plane_parallel(eq, name, axis):
    if axis == "XZ":
        R = R_kappa(kappa) * R_omega(omega)
        F, angles, row = sp.Matrix([(R * d1i)[1]]), _angles(omega, kappa), "y'"
    else:
        R = R_kappa(kappa) * R_phi(phi)
        F, angles, row = sp.Matrix([(R * d1i)[0]]), _angles(phi, kappa), "x'"
    return Condition(
        eq=eq, name=name, family="sequential", kind="sequential",
        near_degenerate=near_orientation_angle(0, np.pi / 2),
        title=f"vertical plane parallel to the {axis}-plane: {row} constant",
        blocks=[angles, m1, mi], expression=F,
        count=f"n - 1 for n >= 3 points; unknowns {', '.join(map(str, angles.symbols))}",
        independent=lambda n: n - 1, min_points=3, shared=1, repeat=True,
        doc=(f"Eq. (14): {row}_i - {row}_1 = 0 with x' = R x. "
             + ("R = R_kappa R_omega, Eq. (13): -(xi - x1) sin(kappa) + (yi - y1) cos(omega) "
                "cos(kappa) + (zi - z1) sin(omega) cos(kappa) = 0."
                if axis == "XZ" else
                "The paper leaves this case to the reader ('similar derivation'). The "
                "rotation about the plane's normal (x) is the one the plane cannot fix, "
                "so R = R_kappa R_phi is used, not R_kappa R_omega.")),
        note=("" if axis == "XZ" else
              "Derived, not printed: for the YZ-plane the unknowns are phi and kappa; with "
              "omega and kappa (the XZ recipe) the normal equations are singular."),
    )


def _level(eq, name, title, rows, blocks, count, independent, min_points, shared, doc, near_degenerate):
    """The levelling condition in (omega, phi), R = R_phi R_omega, and its local increment form."""
    R = R_phi(phi) * R_omega(omega)
    d_omega, d_phi = sp.symbols("d_omega d_phi", real=True)
    increment = R_increment(d_omega, d_phi, 0) * sp.Matrix(3, 3, attitude.symbols)
    return [Condition(
        eq=eq, name=name, family="sequential", kind="sequential", title=title,
        blocks=[_angles(omega, phi), *blocks], expression=rows(R),
        count=count, independent=independent, min_points=min_points,
        shared=shared, repeat=True, doc=doc, near_degenerate=near_degenerate), Condition(
        eq=eq, name=f"{name}_increment", family="sequential", kind="sequential",
        title=f"{title}, as a local increment about R0 (any attitude)",
        blocks=[_angles(d_omega, d_phi), *blocks, attitude], expression=rows(increment),
        count=count, independent=independent, min_points=min_points, shared=shared, repeat=True,
        near_degenerate=_level_increment_at_gimbal_lock,
        doc=(f"{name} with R = R_phi(d_phi) R_omega(d_omega) R0, R0 = R_phi(phi) R_omega(omega) the current "
             "levelling (r_11 .. r_33 row by row), linearized at d_omega = d_phi = 0: the rotations about "
             "the object X and Y axes move the vertical at every attitude, where omega has no effect "
             "at phi = +-90 degrees. The conditions do not depend on a rotation about the vertical, so "
             "omega, phi are read back from the third row of R after each step.")),
    ]


def _vertical_planes_level():
    d2i = sp.Matrix(mi.symbols) - sp.Matrix(m2.symbols)

    def rows(R):
        a, b = R * d1i, R * d2i
        return sp.Matrix([b[0] * a[1] - a[0] * b[1]])
    return _level("15-17", "vertical_planes_level", "several vertical planes: omega and phi",
                  rows, [m1, m2, mi], "n_k - 2 per plane with n_k >= 3 points; needs two non-parallel planes",
                  lambda n: n - 2, 3, 2,
                  "Eq. (16): (x'i - x'2)(y'i - y'1) - (x'i - x'1)(y'i - y'2) = 0, "
                  "x', y' by rows r1, r2 of R = R_phi R_omega, Eq. (15), (17).",
                  near_orientation_angle(1, np.pi / 2, _model_2_near_model_1))


def _horizontal_plane_level():
    return _level("18-19", "horizontal_plane_level", "horizontal plane(s): omega and phi",
                  lambda R: sp.Matrix([(R * d1i)[2]]), [m1, mi], "n - 1 per plane, n >= 3 points",
                  lambda n: n - 1, 3, 1,
                  "Eq. (18): z'i - z'1 = 0 with z' = r3 (x, y, z), Eq. (19); point 1 is the "
                  "first point of each plane.",
                  near_orientation_angle(1, np.pi / 2, near_orientation_angle(0, np.pi)))


def _vertical_line_level():
    return _level("20-21", "vertical_line_level", "vertical line(s): omega and phi",
                  lambda R: sp.Matrix([(R * d1i)[0], (R * d1i)[1]]), [m1, mi],
                  "2(n - 1) per line, n >= 2 points", lambda n: 2 * (n - 1), 2, 1,
                  "Eq. (21): x'i - x'1 = 0, y'i - y'1 = 0 with x', y' of Eq. (17).",
                  near_orientation_angle(1, np.pi / 2, _model_i_near_model_1))


def _horizontal_lines_level():
    return _level("22", "horizontal_lines_level", "two or more non-parallel horizontal lines: omega and phi",
                  lambda R: sp.Matrix([(R * d1i)[2]]), [m1, mi],
                  "n - 1 per line, n >= 2 points; needs two non-parallel lines",
                  lambda n: n - 1, 2, 1,
                  "Eq. (22) with R = R_phi R_omega, Eq. (15): z'i - z'1 = 0 for the points of "
                  "each line, each line with its own point 1.",
                  near_orientation_angle(1, np.pi / 2))


def _horizontal_line_single_rotation():
    beta0 = Block("trace_azimuth", "constant", (sp.Symbol("beta_0", real=True),))
    b0 = beta0.symbols[0]
    R = R_line(-sp.sin(b0), sp.cos(b0), 0, tau)
    return Condition(
        eq="22", name="horizontal_line_single_rotation", family="sequential", kind="sequential",
        near_degenerate=_tau_near_0_or_pi,
        title="one horizontal line: single rotation tau about the horizontal normal of its plan",
        blocks=[_angles(tau), m1, mi, beta0], expression=sp.Matrix([(R * d1i)[2]]),
        count="n - 1 for n >= 2 points; unknown tau", independent=lambda n: n - 1,
        min_points=2, shared=1, repeat=True,
        doc=("Eq. (22): z'i - z'1 = 0 with x' = R x, R the rotation by tau about the line "
             "through the origin perpendicular to the plan of the line (azimuth beta_0 of "
             "the plan, Eq. (5) with lambda = -sin(beta_0), mu = cos(beta_0), gamma = 0)."),
    )


def _azimuth(axis):
    leveled1, leveledi = (point(f"leveled_{k}", f"{k}p", role="model_point") for k in ("1", "i"))
    d = sp.Matrix(leveledi.symbols) - sp.Matrix(leveled1.symbols)
    Xp = R_kappa(kappa) * d
    F = sp.Matrix([Xp[0] if axis == "Y" else Xp[1]])
    other = "X" if axis == "Y" else "Y"
    return Condition(
        eq="23-25", name=f"azimuth_side_along_{axis}", family="sequential", kind="sequential",
        near_degenerate=_azimuth_near_0_or_pi,
        title=f"azimuth kappa: one side of a horizontal angle along the {axis}-axis",
        blocks=[_angles(kappa), leveled1, leveledi], expression=F,
        count="n - 1 for n >= 2 points on the side; unknown kappa",
        independent=lambda n: n - 1, min_points=2, shared=1, repeat=True,
        doc=(f"Eq. (24): {other}'i - {other}'1 = 0 with X' = R_kappa x', Eq. (23), x' the "
             "levelled coordinates. Two points give Eq. (25), "
             + ("tan(kappa) = -(x'2 - x'1)/(y'2 - y'1)." if axis == "Y" else
                "tan(kappa) = (y'2 - y'1)/(x'2 - x'1) (derived; the paper prints only the Y case).")
             + " kappa and kappa + pi both satisfy it; the direction of the side decides."),
        note=("Departure from the print: Eq. (25) gives tan(kappa), which has two roots, kappa "
              "and kappa + pi (the side along +" + axis + " or along -" + axis + "); the paper "
              "does not choose. photolib takes the root that turns the side from the apex "
              "(point 1) to point 2 onto the +" + axis + " axis."),
    )


CONDITIONS = [
    _absolute_control(), _absolute_control_increment(), _scale_from_distance(), _vertical_plane_trace(),
    _vertical_plane_parallel("13-14", "vertical_plane_parallel_XZ", "XZ"),
    _vertical_plane_parallel("14", "vertical_plane_parallel_YZ", "YZ"),
    *_vertical_planes_level(), *_horizontal_plane_level(), *_vertical_line_level(),
    _horizontal_line_single_rotation(), *_horizontal_lines_level(),
    _azimuth("Y"), _azimuth("X"),
]
