"""A known (observed) angle in space, Eq. (47)-(49)."""
import numpy as np
import sympy as sp

from .core import Block, Condition, point
from .instances import TINY, perpendicular_units, unit_vectors

p1, p2, p3 = (point(f"point_{k}", k) for k in ("1", "2", "3"))
theta = Block("theta", "observation", (sp.Symbol("theta", real=True),))


def _nearly_zero_or_straight(a, rng, n):    # theta 1e-3 from 0 and from pi
    theta = np.where(np.arange(n) % 2, TINY, np.pi - TINY)
    u = unit_vectors(rng, n)
    v = perpendicular_units(rng, u)
    a["point_2"] = a["point_1"] + rng.uniform(1, 4, (n, 1)) * u
    a["point_3"] = a["point_1"] + rng.uniform(1, 4, (n, 1)) * (np.cos(theta)[:, None] * u
                                                              + np.sin(theta)[:, None] * v)
    a["theta"] = theta


def _angle():
    P1, P2, P3 = (sp.Matrix(b.symbols) for b in (p1, p2, p3))
    L12_sq = (P1 - P2).dot(P1 - P2)
    L13_sq = (P1 - P3).dot(P1 - P3)
    L23_sq = (P2 - P3).dot(P2 - P3)
    t = theta.symbols[0]
    F = sp.Matrix([L23_sq - L12_sq - L13_sq + 2 * sp.sqrt(L12_sq) * sp.sqrt(L13_sq) * sp.cos(t)])
    return Condition(
        eq="47-49", name="angle", family="angles", kind="observed",
        near_degenerate=_nearly_zero_or_straight,
        title="angle theta at point 1 between points 2 and 3 (cosine law)",
        blocks=[p1, p2, p3, theta], expression=F,
        count="1 per known angle", independent=lambda n: 1, min_points=3, shared=3,
        doc=("Eq. (47): L23^2 - L12^2 - L13^2 + 2 L12 L13 cos(theta) = 0 with the "
             "lengths of Eq. (48); linearized V_theta + B_theta Delta.. = F_theta0, Eq. (49). "
             "dF/dtheta = -2 L12 L13 sin(theta) vanishes at theta = 0 and pi, where the "
             "cosine law cannot carry an angle's residual."),
    )


CONDITIONS = [_angle()]
