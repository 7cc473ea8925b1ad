"""Known shapes without distinct points: sphere and circle, Eq. (50)-(54); the cylinder (not in the paper);
known shapes of distinct points: the rectangle and the square, with and without dimensions."""
import numpy as np
import sympy as sp

from .core import Block, Condition, point
from .instances import TINY, frame, nearly_coincident, on_circle, similarity_near_gimbal_lock, spread, unit, unit_vectors
from .similarity import orientation, reduction, rotated, s, similar

pj = point("point_j", "j")
p1, p2, p3, p4, pi = (point(f"point_{k}", k) for k in ("1", "2", "3", "4", "i"))
a, b, c, d = sp.symbols("a b c d", real=True)
X0, Y0, Z0, R = sp.symbols("X_0 Y_0 Z_0 R", real=True)
sphere = Block("sphere", "shape", (a, b, c, d))
circle = Block("circle", "shape", (X0, Y0, Z0, R))


# test data (photolib.symbolic.instances)

def _small_sphere(a, rng, n):                # radius 1e-3
    a["sphere"][:, 3] = TINY**2 - np.sum(a["sphere"][:, :3] ** 2, axis=1)


def _near_the_centre_of_a_small_sphere(a, rng, n):
    _small_sphere(a, rng, n)
    a["point_j"] = nearly_coincident(rng, a["sphere"][:, :3])


def _points_1_to_4_nearly_coplanar(a, rng, n):
    for k in "1234":
        a[f"point_{k}"][:, 2] = 0.5 + TINY * rng.normal(size=n)


def _near_the_centre_of_a_small_circle(a, rng, n):
    a["circle"][:, 3] = TINY
    a["point_j"] = nearly_coincident(rng, a["circle"][:, :3])


def _points_1_2_and_the_centre_nearly_collinear(a, rng, n):
    t = rng.uniform(-2, 2, (n, 1))
    centre = a["circle"][:, :3]
    a["point_2"] = nearly_coincident(rng, centre + t * (a["point_1"] - centre))


def _known_radius_of_a_small_sphere(a, rng, n):
    _small_sphere(a, rng, n)
    a["radius"] = TINY * rng.uniform(0.5, 1.5, n)


def _known_radius_of_a_small_circle(a, rng, n):
    a["circle"][:, 3] = TINY
    a["radius"] = TINY * rng.uniform(0.5, 1.5, n)


def on_sphere(rng, n):
    centre = rng.uniform(-5, 5, 3)
    radius = rng.uniform(3, 8)
    directions = unit_vectors(rng, n)
    points = centre + radius * directions
    d = radius**2 - centre @ centre
    return points, np.array([*centre, d]), directions[-1]


def on_circle_in_space(rng, n):
    e1, e2, e3 = frame(rng)
    centre = rng.uniform(-5, 5, 3)
    radius = rng.uniform(3, 8)
    radial = on_circle(rng, n, e1, e2)
    points = centre + radius * radial
    # out of the circle's plane and radially: breaks Eq. (53) and Eq. (54)
    return points, np.array([*centre, radius]), unit(radial[-1] + e3)


# the conditions

def _sphere():
    X, Y, Z = pj.symbols
    F = sp.Matrix([X**2 + Y**2 + Z**2 - 2 * a * X - 2 * b * Y - 2 * c * Z - d])
    return Condition(
        eq="50,52", name="sphere", family="shapes", kind="shape",
        near_degenerate=_near_the_centre_of_a_small_sphere, true_geometry=on_sphere,
        title="point j on the sphere (a, b, c, d)",
        blocks=[pj, sphere], expression=F,
        count="n equations with 4 shape parameters: n - 4 net conditions, n >= 5",
        independent=lambda n: n, net=lambda n: n - 4, min_points=5, shared=0, repeat=True,
        doc=("Eq. (50): X^2 + Y^2 + Z^2 - 2aX - 2bY - 2cZ - d = 0, written for every "
             "point, with the centre (a, b, c) and radius sqrt(a^2 + b^2 + c^2 + d) as "
             "extra parameters; linearized C1 Delta + C2 Delta' = G0, Eq. (52)."),
        printed=r"C_1 \Delta + C_2 \Delta' = G^0 \quad (5,15)\,(15,1)\,(5,4)\,(4,1)\,(6,1)",
        note=("The dimensions printed under Eq. (52) end with (6,1); for five points "
              "G0 has five rows, (5,1)."),
    )


def _sphere_five_points():
    rows = [[sum(s**2 for s in p.symbols), *p.symbols, 1] for p in (p1, p2, p3, p4, pi)]
    # Laplace expansion: sympy's default (Bareiss) takes about a minute here
    F = sp.Matrix([sp.Matrix(rows).det(method="laplace")])
    return Condition(
        eq="51", name="sphere_five_points", family="shapes", kind="constraint",
        near_degenerate=_points_1_to_4_nearly_coplanar, true_geometry=on_sphere,
        title="point i on the sphere through points 1-4 (shape parameters eliminated)",
        blocks=[p1, p2, p3, p4, pi], expression=F,
        count="n - 4 for n >= 5 points (1-4 not coplanar)",
        independent=lambda n: n - 4, min_points=5, shared=4, repeat=True,
        doc=("Eq. (51) eliminates a, b, c, d with the inverse of the 4x4 matrix of "
             "points 1-4. Multiplied by that matrix's determinant it is the 5x5 "
             "determinant det[[X^2+Y^2+Z^2, X, Y, Z, 1]] = 0 over points 1-4 and i, "
             "which is generated here: the same condition, polynomial, no inverse."),
        note=("Generated as the equivalent determinant (Eq. (51) times det M, M the 4x4 "
              "matrix of Eq. (51)); the printed form agrees with it wherever M is regular."),
    )


def _circle_point():
    X, Y, Z = pj.symbols
    F = sp.Matrix([(X - X0)**2 + (Y - Y0)**2 + (Z - Z0)**2 - R**2])
    return Condition(
        eq="53", name="circle_point", family="shapes", kind="shape",
        near_degenerate=_near_the_centre_of_a_small_circle, true_geometry=on_circle_in_space,
        title="point j at distance R from the circle's centre (X0, Y0, Z0)",
        blocks=[pj, circle], expression=F,
        count="n equations, one per point (with Eq. (54): 2n - 6 net conditions)",
        independent=lambda n: n, min_points=3, shared=0, repeat=True,
        doc="Eq. (53): (X - X0)^2 + (Y - Y0)^2 + (Z - Z0)^2 - R^2 = 0 for every point.",
    )


def _circle_plane():
    rows = [[s - o for s, o in zip(p.symbols, (X0, Y0, Z0))] for p in (p1, p2, pi)]
    F = sp.Matrix([sp.Matrix(rows).det()])
    return Condition(
        eq="54", name="circle_plane", family="shapes", kind="shape",
        near_degenerate=_points_1_2_and_the_centre_nearly_collinear, true_geometry=on_circle_in_space,
        title="points 1, 2, i and the circle's centre coplanar",
        blocks=[p1, p2, pi, circle], expression=F,
        count="n - 2 for n >= 3 points (i = 3..n); with Eq. (53): 2n - 2 equations, 2n - 6 net",
        independent=lambda n: n - 2, net=lambda n: 2 * n - 6, min_points=3,
        shared=2, repeat=True,
        doc=("Eq. (54): det[[X1-X0, Y1-Y0, Z1-Z0], [X2-X0, Y2-Y0, Z2-Z0], "
             "[Xi-X0, Yi-Y0, Zi-Z0]] = 0, written for i = 3 and for every further point."),
        printed=(r"\begin{vmatrix} \dots \\ (X_3 - Y_0) & (Y_3 - Y_0) & (Z_3 - Z_0)"
                 r"\end{vmatrix} = 0 \text{ for points 1, 2, 3 only}"),
        note=("Two departures. (a) Printed element (3, 1) reads (X_3 - Y_0); it must be "
              "(X_3 - X_0). (b) The paper writes Eq. (54) once, for points 1, 2, 3, and "
              "only Eq. (53) for every further point: that puts the point on a sphere, "
              "not on the circle, so each further point lacks one condition (n - 3 net "
              "instead of 2n - 6). The code writes Eq. (54) for every point i >= 3."),
    )


CONDITIONS = [_sphere(), _sphere_five_points(), _circle_point(), _circle_plane()]


# Known dimensions of a shape (added for the simultaneous system, issue 4).
r_known = Block("radius", "observation", (sp.Symbol("r", positive=True),))


def _sphere_radius():
    r = r_known.symbols[0]
    F = sp.Matrix([a**2 + b**2 + c**2 + d - r**2])
    return Condition(
        eq="50", name="sphere_radius", family="shapes", kind="observed",
        near_degenerate=_known_radius_of_a_small_sphere,
        title="known radius r of the sphere (a, b, c, d)",
        blocks=[sphere, r_known], expression=F,
        count="1 per sphere of known radius", independent=lambda n: 1, min_points=0,
        doc=("From Eq. (50): the radius of X^2 + Y^2 + Z^2 - 2aX - 2bY - 2cZ - d = 0 is "
             "sqrt(a^2 + b^2 + c^2 + d), so a known (observed) radius r gives "
             "F = a^2 + b^2 + c^2 + d - r^2 = 0 on the shape parameters alone. The paper "
             "only says a shape of known dimensions gives the scale; this is that condition."),
    )


def _circle_radius():
    r = r_known.symbols[0]
    return Condition(
        eq="53", name="circle_radius", family="shapes", kind="observed",
        near_degenerate=_known_radius_of_a_small_circle,
        title="known radius r of the circle (X0, Y0, Z0, R)",
        blocks=[circle, r_known], expression=sp.Matrix([R - r]),
        count="1 per circle of known radius", independent=lambda n: 1, min_points=0,
        doc=("Eq. (53) carries the radius R as a shape parameter; a known (observed) "
             "radius r gives F = R - r = 0."),
    )


CONDITIONS += [_sphere_radius(), _circle_radius()]


# A cylinder (not in the paper; a pipe, a mast, a strut of extraterrestrial hardware): a point a of its
# axis, the axis direction d and the radius r, with |d| = 1 and a.d = 0 (a the axis point nearest the
# origin) as internal conditions, so that the seven parameters are regular.
Xa, Ya, Za = sp.symbols("X_a Y_a Z_a", real=True)
dx, dy, dz = sp.symbols("d_x d_y d_z", real=True)
rc = sp.Symbol("r_c", real=True)
cylinder = Block("cylinder", "shape", (Xa, Ya, Za, dx, dy, dz, rc))
_CYLINDER_NOTE = ("Not in the paper: a shape of extraterrestrial hardware (a pipe, a mast), written like the "
                  "sphere of Eq. (50): a condition per point with the shape's parameters as extra unknowns.")


# test data of the cylinder (photolib.symbolic.instances)

def _nearly_on_the_axis_of_a_thin_cylinder(a, rng, n):
    a["cylinder"][:, 6] = TINY
    a["point_j"] = nearly_coincident(rng, a["cylinder"][:, :3] + rng.uniform(-2, 2, (n, 1)) * a["cylinder"][:, 3:6])


def _nearly_zero_direction(a, rng, n):
    a["cylinder"][:, 3:6] = TINY * unit_vectors(rng, n)


def _known_radius_of_a_thin_cylinder(a, rng, n):
    a["cylinder"][:, 6] = TINY
    a["radius"] = TINY * rng.uniform(0.5, 1.5, n)


def _similarity_near_gimbal_lock_and_a_nearly_zero_direction(a, rng, n):
    similarity_near_gimbal_lock(a, rng, n)
    _nearly_zero_direction(a, rng, n)


def on_cylinder(rng, n):
    """Axis point a with a.d = 0, unit direction d, radius r; off radially breaks the condition."""
    e1, e2, d = frame(rng)
    a = rng.uniform(-5, 5, 3)
    a -= (a @ d) * d
    radius = rng.uniform(3, 8)
    radial = on_circle(rng, n, e1, e2)
    points = a + np.outer(spread(rng, n), d) + radius * radial
    return points, np.r_[a, d, radius], radial[-1]


def _cylinder():
    a, d = sp.Matrix([Xa, Ya, Za]), sp.Matrix([dx, dy, dz])
    q = (sp.Matrix(pj.symbols) - a).cross(d)
    return Condition(
        eq="50", name="cylinder", family="shapes", kind="shape",
        near_degenerate=_nearly_on_the_axis_of_a_thin_cylinder, true_geometry=on_cylinder,
        title="point j on the cylinder (axis point a, direction d, radius r)",
        blocks=[pj, cylinder], expression=sp.Matrix([q.dot(q) - rc**2 * d.dot(d)]),
        count="n equations with 7 shape parameters and 2 internal conditions: n - 5 net conditions, n >= 6",
        independent=lambda n: n, net=lambda n: n - 5, min_points=6, shared=0, repeat=True,
        doc=("|(X_j - a) x d|^2 - r^2 |d|^2 = 0 for every point: its distance from the axis through a along d "
             "is r (both sides times |d|^2, polynomial). Five points in general position determine a "
             "cylinder (finitely many); the sixth gives the first condition."),
        note=_CYLINDER_NOTE,
    )


def _cylinder_axis():
    a, d = sp.Matrix([Xa, Ya, Za]), sp.Matrix([dx, dy, dz])
    return Condition(
        eq="50", name="cylinder_axis", family="shapes", kind="constraint",
        near_degenerate=_nearly_zero_direction,
        title="the cylinder's axis: a unit direction d, the axis point a nearest the origin",
        blocks=[cylinder], expression=sp.Matrix([d.dot(d) - 1, a.dot(d)]),
        count="2 per cylinder", independent=lambda n: 2, min_points=0,
        doc=("|d|^2 - 1 = 0 and a.d = 0: an axis has four degrees of freedom, a and d six; these two "
             "conditions on the shape parameters alone make them regular."),
        note=_CYLINDER_NOTE,
    )


def _cylinder_radius():
    return Condition(
        eq="50", name="cylinder_radius", family="shapes", kind="observed",
        near_degenerate=_known_radius_of_a_thin_cylinder,
        title="known radius r of the cylinder (a, d, r_c)",
        blocks=[cylinder, r_known], expression=sp.Matrix([rc - r_known.symbols[0]]),
        count="1 per cylinder of known radius", independent=lambda n: 1, min_points=0,
        doc="The radius r_c is a shape parameter; a known (observed) radius r gives F = r_c - r = 0.",
        note=_CYLINDER_NOTE,
    )


def _cylinder_similarity():
    a, d = sp.Matrix([Xa, Ya, Za]), sp.Matrix([dx, dy, dz])
    moved, turned = similar(a), rotated(d)
    nearest = moved - moved.dot(turned) / turned.dot(turned) * turned      # again the axis point with a.d = 0
    observed = Block("cylinder_observed", "observation",
                     sp.symbols("X_ao Y_ao Z_ao d_xo d_yo d_zo r_co", real=True))
    F = sp.Matrix(list(nearest) + list(turned) + [s * rc]) - sp.Matrix(observed.symbols)
    return Condition(
        eq="1,50", name="cylinder_similarity", family="shapes", kind="sequential",
        near_degenerate=_similarity_near_gimbal_lock_and_a_nearly_zero_direction,
        title="cylinder parameters (a, d, r_c) under the similarity of Eq. (1)",
        blocks=[orientation, cylinder, observed, reduction], expression=F,
        count="7 per cylinder", independent=lambda n: 7, min_points=0,
        doc=("The axis point moves like a point and is taken back to the axis point nearest the origin, "
             "a' - (a'.d') d' / |d'|^2; the direction turns, d' = R d; the radius r' = s r. At the identity "
             "J['orientation'] is the 7 x 7 block of a cylinder in the datum matrix G, tangent to its "
             "internal conditions."),
        note=_CYLINDER_NOTE,
    )


CONDITIONS += [_cylinder(), _cylinder_axis(), _cylinder_radius(), _cylinder_similarity()]


# Discrete shapes (issue 13; the paper names "known shapes" of distinct points without writing their
# conditions): a rectangle A, B, C, D in order has 12 coordinates and 8 degrees of freedom (3 position,
# 3 attitude, 2 sides), so 4 conditions; a square one more. Conditions on object points only, like the planes.
_POLYGON_NOTE = ("Not in the paper as an equation: its 'known shape' of distinct points (a rectangle, a "
                 "square), written on the points alone, squared distances as in Eq. (30).")
sides = Block("sides", "observation", sp.symbols("a_r b_r", positive=True))
side = Block("side", "observation", (sp.Symbol("a_s", positive=True),))


def _corners():
    return [sp.Matrix(p.symbols) for p in (p1, p2, p3, pi)]


def _rectangle_rows():
    A, B, C, D = _corners()
    return list(A - B + C - D) + [(B - A).dot(C - B)]


# test data of the rectangle and the square (photolib.symbolic.instances)

def _corners_nearly_coincident(a, rng, n):            # a rectangle of sides 1e-3
    for k in ("2", "3", "i"):
        if f"point_{k}" in a:
            a[f"point_{k}"] = nearly_coincident(rng, a["point_1"])


def _sides_nearly_zero(a, rng, n):
    _corners_nearly_coincident(a, rng, n)
    block = "sides" if "sides" in a else "side"
    a[block] = TINY * rng.uniform(0.5, 1.5, a[block].shape)


def _on_rectangle(rng, n, square=False):
    """Corners A, B, C of a rectangle (a square) and D = A - B + C for every further point; off: out of its plane."""
    e1, e2, e3 = frame(rng)
    width = rng.uniform(2, 6)
    height = width if square else rng.uniform(1, 1.8) * width
    A = rng.uniform(-5, 5, 3)
    B = A + width * e1
    C = B + height * e2
    return np.vstack([A, B, C] + [A - B + C] * (n - 3)), None, e3


def _on_square(rng, n):
    return _on_rectangle(rng, n, square=True)


def _rectangle():
    return Condition(
        eq="50", name="rectangle", family="shapes", kind="constraint",
        near_degenerate=_corners_nearly_coincident, true_geometry=_on_rectangle,
        title="points 1, 2, 3, i the corners of a rectangle in order (a parallelogram with a right angle at 2)",
        blocks=[p1, p2, p3, pi], expression=sp.Matrix(_rectangle_rows()),
        count="4 for the four corners (8 degrees of freedom of 12 coordinates)",
        independent=lambda n: 3 * (n - 3) + 1, min_points=4, shared=3, repeat=True,
        doc=("P1 - P2 + P3 - Pi = 0 (a parallelogram, 3 rows) and (P2 - P1).(P3 - P2) = 0 (a right angle "
             "at corner 2): a rectangle of unknown size. Invariant under the similarity of Eq. (1), so it "
             "fixes none of the seven parameters."),
        note=_POLYGON_NOTE,
    )


def _square():
    A, B, C, _ = _corners()
    return Condition(
        eq="50", name="square", family="shapes", kind="constraint",
        near_degenerate=_corners_nearly_coincident, true_geometry=_on_square,
        title="points 1, 2, 3, i the corners of a square in order",
        blocks=[p1, p2, p3, pi], expression=sp.Matrix(_rectangle_rows() + [(B - A).dot(B - A) - (C - B).dot(C - B)]),
        count="5 for the four corners (7 degrees of freedom of 12 coordinates)",
        independent=lambda n: 3 * (n - 3) + 2, min_points=4, shared=3, repeat=True,
        doc="The rectangle's four conditions and |P2 - P1|^2 - |P3 - P2|^2 = 0 (equal sides).",
        note=_POLYGON_NOTE,
    )


def _rectangle_sides():
    A, B, C = (sp.Matrix(p.symbols) for p in (p1, p2, p3))
    a_r, b_r = sides.symbols
    return Condition(
        eq="30", name="rectangle_sides", family="shapes", kind="observed",
        near_degenerate=_sides_nearly_zero,
        title="known sides a = |P1 P2| and b = |P2 P3| of a rectangle",
        blocks=[p1, p2, p3, sides], expression=sp.Matrix([a_r**2 - (B - A).dot(B - A), b_r**2 - (C - B).dot(C - B)]),
        count="2 per rectangle of known size", independent=lambda n: 2, min_points=3,
        doc="As Eq. (30) for two sides: F = a^2 - |P2 - P1|^2 = 0, b^2 - |P3 - P2|^2 = 0 (observed a, b).",
        note=_POLYGON_NOTE,
    )


def _square_side():
    A, B = (sp.Matrix(p.symbols) for p in (p1, p2))
    a_s = side.symbols[0]
    return Condition(
        eq="30", name="square_side", family="shapes", kind="observed",
        near_degenerate=_sides_nearly_zero,
        title="known side a = |P1 P2| of a square",
        blocks=[p1, p2, side], expression=sp.Matrix([a_s**2 - (B - A).dot(B - A)]),
        count="1 per square of known size", independent=lambda n: 1, min_points=2,
        doc="As Eq. (30): F = a^2 - |P2 - P1|^2 = 0 (observed a).",
        note=_POLYGON_NOTE,
    )


CONDITIONS += [_rectangle(), _square(), _rectangle_sides(), _square_side()]
