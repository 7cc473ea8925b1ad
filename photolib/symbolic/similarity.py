"""The seven-parameter similarity of Eq. (1) in sympy, for the datum conditions of every kind of unknown.

``orientation`` (s, Omega, Phi, Kappa, Cx, Cy, Cz) and the reduction point
X_r are the blocks; :func:`similar` is X' = s R (X - X_r) + X_r + C.  Used by
photolib.symbolic.datum (points, photos, spheres, circles) and by the shape
models of photolib.symbolic.shapes, each shape's similarity next to its shape.
"""
import sympy as sp

from .core import Block
from .rotation import R_opk

s, Omega, Phi, Kappa = sp.symbols("s Omega Phi Kappa", real=True)
Cx, Cy, Cz = sp.symbols("C_x C_y C_z", real=True)
orientation = Block("orientation", "orientation", (s, Omega, Phi, Kappa, Cx, Cy, Cz))
reduction = Block("reduction_point", "constant", sp.symbols("X_r Y_r Z_r", real=True))


def similar(X):
    """X' = s R (X - X_r) + X_r + C, Eq. (1) about the reduction point X_r."""
    Xr = sp.Matrix(reduction.symbols)
    return s * R_opk(Omega, Phi, Kappa) * (sp.Matrix(X) - Xr) + Xr + sp.Matrix([Cx, Cy, Cz])


def rotated(v):
    """R v: a direction under the similarity (it turns, it does not move or grow)."""
    return R_opk(Omega, Phi, Kappa) * sp.Matrix(v)
