"""Collinearity, Eq. (26): the backbone of the simultaneous system."""
import sympy as sp

from .core import Block, Condition, point
from .rotation import R_opk

omega, phi, kappa = sp.symbols("omega phi kappa", real=True)
Xc, Yc, Zc = sp.symbols("X_c Y_c Z_c", real=True)
x, y = sp.symbols("x y", real=True)
f, x0, y0 = sp.symbols("f x_0 y_0", real=True)

exterior = Block("exterior_orientation", "exterior_orientation", (omega, phi, kappa, Xc, Yc, Zc))
obj = point("object_point", "j")
photo = Block("photo_coordinates", "observation", (x, y))
interior = Block("interior_orientation", "constant", (f, x0, y0))


def _collinearity():
    M = R_opk(omega, phi, kappa)
    U, V, W = M * (sp.Matrix(obj.symbols) - sp.Matrix([Xc, Yc, Zc]))
    F = sp.Matrix([x - x0 + f * U / W, y - y0 + f * V / W])
    return Condition(
        eq="26", name="collinearity", family="collinearity", kind="observed",
        title="collinearity of camera station, object point and image point",
        blocks=[exterior, obj, photo, interior], expression=F,
        count="2 per observed image point", independent=lambda n: 2 * n,
        min_points=1, shared=1, repeat=False,
        doc=("Eq. (26): x - x0 = -f U/W, y - y0 = -f V/W with [U V W] = M (X - Xc), "
             "M = R_kappa R_phi R_omega.  F is observed minus computed photo "
             "coordinates; linearized it is v + B Delta + B.. Delta.. = F0."),
    )


CONDITIONS = [_collinearity()]
