"""Points on lines in the simultaneous system, Eq. (39)-(46): constraints."""
import numpy as np
import sympy as sp

from .core import Condition, point
from .instances import TINY, nearly_coincident, spread, unit
from .planes import nearly_level, nearly_on_one_vertical

p1, p2, pi = (point(f"point_{k}", k) for k in ("1", "2", "i"))
X1, Y1, Z1 = p1.symbols
X2, Y2, Z2 = p2.symbols
Xi, Yi, Zi = pi.symbols


# test data (photolib.symbolic.instances)

def _nearly_vertical(a, rng, n):
    a["point_i"] = a["point_1"] + np.column_stack([TINY * rng.normal(size=(n, 2)), rng.uniform(1, 3, n)])


def _nearly_parallel_to_YZ(a, rng, n):      # line nearly parallel to the YZ-plane
    a["point_2"][:, 0] = a["point_1"][:, 0] + TINY * rng.normal(size=n)
    t = rng.uniform(-2, 2, (n, 1))
    a["point_i"] = nearly_coincident(rng, a["point_1"] + t * (a["point_2"] - a["point_1"]))


def on_vertical_line(rng, n):
    base = rng.uniform(-10, 10, 3)
    points = base + np.outer(spread(rng, n), [0, 0, 1])
    return points, None, unit(np.array([1.0, rng.uniform(-1, 1), 0.0]))


def _on_horizontal_line(rng, n):
    beta = rng.uniform(-np.pi, np.pi)
    direction = np.array([np.cos(beta), np.sin(beta), 0.0])
    points = rng.uniform(-10, 10, 3) + np.outer(spread(rng, n), direction)
    # off the line in plan and in height: breaks Eq. (41) and Eq. (42)
    return points, None, unit(np.array([-direction[1], direction[0], 1.0]))


def on_general_line(rng, n, direction=None):
    direction = unit(rng.normal(size=3) if direction is None else np.asarray(direction, float))
    points = rng.uniform(-10, 10, 3) + np.outer(spread(rng, n), direction)
    return points, None, unit(np.cross(direction, rng.normal(size=3)))


# the conditions

def _vertical_line():
    return Condition(
        eq="39-40", name="vertical_line", family="lines", kind="constraint",
        near_degenerate=_nearly_vertical, true_geometry=on_vertical_line,
        title="point i on the vertical through point 1",
        blocks=[p1, pi], expression=sp.Matrix([Xi - X1, Yi - Y1]),
        count="2(n - 1) for n >= 2 points", independent=lambda n: 2 * (n - 1),
        min_points=2, shared=1, repeat=True,
        doc="Eq. (39): Xi - X1 = 0, Yi - Y1 = 0; linearized C_vl Delta.. = G_vl0, Eq. (40).",
    )


def _horizontal_line_level():
    return Condition(
        eq="41", name="horizontal_line_level", family="lines", kind="constraint",
        near_degenerate=nearly_level, true_geometry=_on_horizontal_line,
        title="horizontal line: point i at the height of point 1",
        blocks=[p1, pi], expression=sp.Matrix([Zi - Z1]),
        count="n - 1 for n >= 2 points", independent=lambda n: n - 1,
        min_points=2, shared=1, repeat=True,
        doc=("Eq. (41): Zi - Z1 = 0, i = 2..n. Together with Eq. (42) a horizontal "
             "line gives 2n - 3 conditions, linearized C_hl Delta.. = G_hl0, Eq. (43)."),
    )


def _horizontal_line_plan():
    F = sp.Matrix([(Yi - Y1) * (X2 - X1) - (Y2 - Y1) * (Xi - X1)])
    return Condition(
        eq="42-43", name="horizontal_line_plan", family="lines", kind="constraint",
        near_degenerate=nearly_on_one_vertical, true_geometry=_on_horizontal_line,
        title="horizontal line: plan of point i on the plan of line 1-2",
        blocks=[p1, p2, pi], expression=F,
        count="n - 2 for n >= 3 points", independent=lambda n: n - 2,
        min_points=3, shared=2, repeat=True,
        doc="Eq. (42): (Yi - Y1)(X2 - X1) - (Y2 - Y1)(Xi - X1) = 0, i = 3..n.",
    )


def _general_line():
    a = sp.Matrix([Xi - X1, Yi - Y1, Zi - Z1])
    d = sp.Matrix([X2 - X1, Y2 - Y1, Z2 - Z1])
    F = a.cross(d)
    return Condition(
        eq="44-46", name="general_line", family="lines", kind="constraint",
        near_degenerate=_nearly_parallel_to_YZ, true_geometry=on_general_line,
        title="point i on the line through points 1 and 2",
        blocks=[p1, p2, pi], expression=F,
        count="2(n - 2) for n >= 3 points", independent=lambda n: 2 * (n - 2),
        min_points=3, shared=2, repeat=True, rank_per_instance=2,
        doc=("Eq. (44): (Pi - P1) parallel to (P2 - P1), written as the cross product "
             "(Pi - P1) x (P2 - P1) = 0. Its three rows have rank 2; the engine keeps "
             "the two rows that do not lie along the largest component of P2 - P1 "
             "(photolib.conditions.general_line_rows). Linearized C_L Delta.. = G_L0, Eq. (46)."),
        printed=(r"(X_i-X_1)(Y_2-Y_1)-(X_2-X_1)(Y_i-Y_1)=0,\;"
                 r"(X_i-X_1)(Z_2-Z_1)-(X_2-X_1)(Z_i-Z_1)=0"),
        note=("The two printed Eq. (45) are rows z and -y of the cross product. Both "
              "contain the factor (X_i - X_1) times something and lose rank when the "
              "line is parallel to the YZ-plane (X_2 = X_1): they then say only X_i = X_1 "
              "and let point i slide off the line within that plane. The corrected set "
              "keeps the two cross-product rows orthogonal to the dominant axis of the line."),
    )


CONDITIONS = [_vertical_line(), _horizontal_line_level(), _horizontal_line_plan(), _general_line()]
