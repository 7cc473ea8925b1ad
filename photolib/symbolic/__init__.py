"""sympy models of every condition equation of the paper (needs sympy).

``CATALOGUE`` lists every :class:`~photolib.symbolic.core.Condition`, in the
paper's order: the simultaneous system (Eq. (26)-(54)) then the sequential
system (Eq. (1)-(25)).
"""
from . import angles, cameras, collinearity, datum, distances, lines, planes, sequential, shapes
from .core import KINDS, Block, Condition

FAMILIES = {
    "collinearity": collinearity, "cameras": cameras, "distances": distances, "planes": planes,
    "lines": lines, "angles": angles, "shapes": shapes, "sequential": sequential,
    "datum": datum,
}

CATALOGUE = [c for module in FAMILIES.values() for c in module.CONDITIONS]


def entry(name):
    """The catalogue entry called ``name``."""
    for condition in CATALOGUE:
        if condition.name == name:
            return condition
    raise KeyError(f"no catalogue entry named {name!r}")


__all__ = ["CATALOGUE", "FAMILIES", "KINDS", "Block", "Condition", "entry"]
