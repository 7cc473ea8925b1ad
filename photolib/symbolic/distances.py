"""Known distances in the simultaneous system, Eq. (27)-(32)."""
import sympy as sp

from .core import Block, Condition, point
from .instances import TINY, nearly_coincident


def _nearly_coincident(first, second, observation):
    """near_degenerate: the two ends 1e-3 apart, the observed length 1e-3."""
    def modify(a, rng, n):
        a[second] = nearly_coincident(rng, a[first])
        a[observation] = TINY * rng.uniform(0.5, 1.5, n)
    return modify


def _distance(eq, name, title, first, second, observed, symbol, doc):
    a = sp.Matrix(first.symbols)
    b = sp.Matrix(second.symbols)
    L = observed.symbols[0]
    F = sp.Matrix([L**2 - (a - b).dot(a - b)])
    return Condition(
        eq=eq, name=name, family="distances", kind="observed", title=title,
        blocks=[first, second, observed], expression=F,
        count="1 per known distance", independent=lambda n: 1, min_points=2,
        shared=2, doc=doc, near_degenerate=_nearly_coincident(first.name, second.name, observed.name),
    )


camera_i = point("camera_i", "ci", role="camera_station")
camera_r = point("camera_r", "cr", role="camera_station")
point_j = point("point_j", "j")
point_s = point("point_s", "s")

CONDITIONS = [
    _distance("27-29", "camera_camera_distance", "distance between two camera stations",
              camera_i, camera_r, Block("L_ir", "observation", (sp.Symbol("L_ir", positive=True),)), "L_ir",
              "Eq. (27): F = L_ir^2 - (Xci - Xcr)^2 - (Yci - Ycr)^2 - (Zci - Zcr)^2 = 0; "
              "linearized Eq. (28)-(29): V_L + B_L Delta = F_L0. Eq. (28) is dF = 2L dL - "
              "2 sum(dX ...) divided by 2L, which the derivation confirms; the code keeps "
              "F of Eq. (27) with its exact Jacobians, the residual being on L_ir."),
    _distance("30-31", "point_point_distance", "distance between two object points",
              point_j, point_s, Block("S_js", "observation", (sp.Symbol("S_js", positive=True),)), "S_js",
              "Eq. (30): F = S_js^2 - (Xj - Xs)^2 - (Yj - Ys)^2 - (Zj - Zs)^2 = 0; "
              "linearized Eq. (31): V_S + B_S Delta = F_S0."),
    _distance("32", "camera_point_distance", "distance between a camera station and an object point",
              camera_i, point_j, Block("D_ij", "observation", (sp.Symbol("D_ij", positive=True),)), "D_ij",
              "Eq. (32): F = D_ij^2 - (Xci - Xj)^2 - (Yci - Yj)^2 - (Zci - Zj)^2 = 0; "
              "linearized V_D + B_D Delta_i + B.._D Delta.._j = F_D0."),
]
