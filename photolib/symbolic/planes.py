"""Points on planes in the simultaneous system, Eq. (33)-(38): constraints."""
import numpy as np
import sympy as sp

from .core import Condition, point
from .instances import TINY, frame, nearly_coincident, spread, unit_vectors

p1, p2, p3, pi = (point(f"point_{k}", k) for k in ("1", "2", "3", "i"))
X1, Y1, Z1 = p1.symbols
X2, Y2, Z2 = p2.symbols
X3, Y3, Z3 = p3.symbols
Xi, Yi, Zi = pi.symbols


# test data (photolib.symbolic.instances)

def nearly_on_one_vertical(a, rng, n):
    """Points 1, 2 nearly on one vertical."""
    a["point_2"] = a["point_1"] + np.column_stack([TINY * unit_vectors(rng, n)[:, :2], rng.uniform(1, 3, n)])


def nearly_level(a, rng, n):
    """Point i 1e-3 from the height of point 1."""
    a["point_i"][:, 2] = a["point_1"][:, 2] + TINY * rng.normal(size=n)


def _nearly_collinear(a, rng, n):            # points 1, 2, 3 nearly collinear
    t = rng.uniform(-2, 2, (n, 1))
    a["point_3"] = nearly_coincident(rng, a["point_1"] + t * (a["point_2"] - a["point_1"]))


def _on_vertical_plane(rng, n):
    beta = rng.uniform(-np.pi, np.pi)
    trace = np.array([np.cos(beta), np.sin(beta), 0.0])
    base = rng.uniform(-10, 10, 3)
    points = base + np.outer(spread(rng, n), trace) + np.outer(rng.uniform(-5, 5, n), [0, 0, 1])
    return points, None, np.array([-trace[1], trace[0], 0.0])


def _on_horizontal_plane(rng, n):
    points = np.column_stack([rng.uniform(-10, 10, (n, 2)), np.full(n, rng.uniform(-5, 5))])
    return points, None, np.array([0.0, 0.0, 1.0])


def _on_general_plane(rng, n):
    e1, e2, e3 = frame(rng)
    base = rng.uniform(-10, 10, 3)
    points = base + np.outer(spread(rng, n), e1) + np.outer(rng.uniform(-5, 5, n), e2)
    return points, None, e3


# the conditions

def _vertical_plane():
    F = sp.Matrix([(Yi - Y1) * (X2 - X1) - (Xi - X1) * (Y2 - Y1)])
    return Condition(
        eq="33-34", name="vertical_plane", family="planes", kind="constraint",
        near_degenerate=nearly_on_one_vertical, true_geometry=_on_vertical_plane,
        title="point i on the vertical plane through points 1 and 2",
        blocks=[p1, p2, pi], expression=F,
        count="n - 2 for n >= 3 points (points 1, 2 not on one vertical)",
        independent=lambda n: n - 2, min_points=3, shared=2, repeat=True,
        doc=("Eq. (33): (Yi - Y1)(X2 - X1) - (Xi - X1)(Y2 - Y1) = 0, the plan "
             "projections of 1, 2, i are collinear (same as Eq. (16)). Linearized "
             "C_vp Delta.. = G_vp0, Eq. (34)."),
    )


def _horizontal_plane():
    F = sp.Matrix([Zi - Z1])
    return Condition(
        eq="35-36", name="horizontal_plane", family="planes", kind="constraint",
        near_degenerate=nearly_level, true_geometry=_on_horizontal_plane,
        title="point i at the height of point 1",
        blocks=[p1, pi], expression=F,
        count="n - 1 for n >= 2 points", independent=lambda n: n - 1,
        min_points=2, shared=1, repeat=True,
        doc="Eq. (35): Zi - Z1 = 0; linearized C_hp Delta.. = G_hp0, Eq. (36).",
    )


def _general_plane():
    F = sp.Matrix([sp.Matrix([[Xi - X1, Yi - Y1, Zi - Z1],
                              [X2 - X1, Y2 - Y1, Z2 - Z1],
                              [X3 - X1, Y3 - Y1, Z3 - Z1]]).det()])
    return Condition(
        eq="37-38", name="general_plane", family="planes", kind="constraint",
        near_degenerate=_nearly_collinear, true_geometry=_on_general_plane,
        title="point i on the plane through points 1, 2, 3",
        blocks=[p1, p2, p3, pi], expression=F,
        count="n - 3 for n >= 4 points (1, 2, 3 not collinear)",
        independent=lambda n: n - 3, min_points=4, shared=3, repeat=True,
        doc=("Eq. (37): det[[Xi-X1, Yi-Y1, Zi-Z1], [X2-X1, Y2-Y1, Z2-Z1], "
             "[X3-X1, Y3-Y1, Z3-Z1]] = 0; linearized C_p Delta.. = G_p0, Eq. (38)."),
        printed=r"\begin{vmatrix} (X_i - X_1) & (X_i - Y_1) & (Z_i - Z_1) \\ \dots \end{vmatrix} = 0",
        note=("Printed element (1, 2) reads (X_i - Y_1); the plane through 1, 2, 3 "
              "needs (Y_i - Y_1). With the printed element the condition is not "
              "translation invariant and true coplanar points violate it."),
    )


CONDITIONS = [_vertical_plane(), _horizontal_plane(), _general_plane()]
