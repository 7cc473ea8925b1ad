"""Relative-control items: the data model shared by both systems.

A :class:`ControlItem` says *what is known* in object space about some
points (or camera stations), independent of how a system uses it:

============== ======================= =========================================
kind           points                  value (observed) / meaning
============== ======================= =========================================
distance       2 ids (points/cameras)  known length, Eq. (2)-(4), (27)-(32)
angle          3 ids, apex first       known angle theta (rad), Eq. (47)-(49)
horizontal_angle 3 ids, apex first     angle in a horizontal plane (value optional)
vertical_angle 3 ids, apex first       angle in a vertical plane (value optional)
vertical_plane >= 3 ids                Eq. (5)-(17), (33)-(34)
horizontal_plane >= 3 ids              Eq. (18)-(19), (35)-(36)
plane          >= 4 ids                inclined / general plane, Eq. (37)-(38)
vertical_line  >= 2 ids                Eq. (20)-(21), (39)-(40)
horizontal_line >= 2 ids               Eq. (22), (41)-(43)
line           >= 3 ids                inclined / general line, Eq. (44)-(46)
sphere         >= 5 ids                value: radius if known, Eq. (50)-(52)
circle         >= 4 ids                value: radius if known, Eq. (53)-(54)
rectangle      4 ids, corners in order value: sides [a, b] if known
square         4 ids, corners in order value: side a if known
control_point  1 id                    coordinates (X, Y, Z), None where unknown
============== ======================= =========================================

Every per-kind fact (points, unit and value rules, constraint or observed,
conditions, start priority, colour) is one row of the table of control
kinds, photolib.model.kinds; ``MIN_POINTS`` and ``EXACT_POINTS`` are views of it.

``sigma`` is the standard deviation of an observed value (None: exact).
``axis`` refines some kinds for the sequential system, e.g. a vertical plane
known parallel to "XZ" or "YZ", or the side of a horizontal angle known
along "X" or "Y".
"""
from dataclasses import dataclass, field
import math

from .kinds import KIND_TABLE, KINDS

MIN_POINTS = {name: row.min_points for name, row in KIND_TABLE.items()}
EXACT_POINTS = {name: row.exact_points for name, row in KIND_TABLE.items() if row.exact_points is not None}


class ControlError(ValueError):
    """Bad relative-control input; the message names the item and what is wrong."""


@dataclass(frozen=True)
class ControlItem:
    kind: str
    points: tuple
    value: object = None          # float, or (X, Y, Z) with None entries for control_point
    sigma: object = None          # float, or (sX, sY, sZ)
    name: str = ""
    axis: str = ""                # "XZ"/"YZ" for vertical planes, "X"/"Y" for an angle's side
    extra: dict = field(default_factory=dict, compare=False)

    def __post_init__(self):
        object.__setattr__(self, "points", tuple(self.points))
        if not self.name:
            object.__setattr__(self, "name", f"{self.kind}({', '.join(map(str, self.points))})")
        self.validate()

    @property
    def label(self):
        return f"control item {self.name!r} ({self.kind})"

    def validate(self):
        if self.kind not in MIN_POINTS:
            raise ControlError(f"{self.label}: unknown kind; known kinds: {', '.join(KINDS)}")
        n = len(self.points)
        if self.kind in EXACT_POINTS and n != EXACT_POINTS[self.kind]:
            raise ControlError(f"{self.label}: needs exactly {EXACT_POINTS[self.kind]} point ids, got {n}")
        if n < MIN_POINTS[self.kind]:
            raise ControlError(f"{self.label}: too few points: needs at least {MIN_POINTS[self.kind]}, got {n}")
        if len(set(self.points)) != n:
            raise ControlError(f"{self.label}: a point id appears twice in {self.points}")
        self._validate_value()

    def _validate_value(self):
        if self.kind == "control_point":
            coords = tuple(self.value) if self.value is not None else ()
            if len(coords) != 3 or all(c is None for c in coords):
                raise ControlError(f"{self.label}: needs (X, Y, Z) with at least one known coordinate")
            for c in coords:
                if c is not None and not math.isfinite(c):
                    raise ControlError(f"{self.label}: coordinate {c} is not finite")
            sigmas = self.sigma if isinstance(self.sigma, (tuple, list)) else (self.sigma,) * 3
            for s in sigmas:
                if s is not None and not (math.isfinite(s) and s > 0):
                    raise ControlError(f"{self.label}: standard deviation {s} must be positive and finite")
            return
        if self.value is not None:
            values = self._numbers(self.value, "value")      # a rectangle's sides [a, b]: each a length
            for v in values:
                if not math.isfinite(v):
                    raise ControlError(f"{self.label}: value {self.value} is not finite")
                if KIND_TABLE[self.kind].unit == "length" and v <= 0:
                    raise ControlError(f"{self.label}: a known length must be positive, got {v}")
                if KIND_TABLE[self.kind].unit == "angle" and not (0.0 < v < math.pi):
                    raise ControlError(f"{self.label}: an angle must lie strictly between 0 and pi, got {v}")
            count = KIND_TABLE[self.kind].values
            if len(values) != count or (count == 1 and isinstance(self.value, (tuple, list))):
                raise ControlError(f"{self.label}: needs {'one number' if count == 1 else f'{count} numbers'} "
                                   f"as its value, got {self.value!r}")
        elif KIND_TABLE[self.kind].value == "required":
            raise ControlError(f"{self.label}: needs its known value")
        if self.sigma is not None:
            if isinstance(self.sigma, (tuple, list)) and len(self.sigma) != KIND_TABLE[self.kind].values:
                raise ControlError(f"{self.label}: needs one standard deviation or one per value, got {self.sigma!r}")
            for s in self._numbers(self.sigma, "standard deviation"):
                if not (math.isfinite(s) and s > 0):
                    raise ControlError(f"{self.label}: standard deviation {self.sigma} must be positive and finite")

    def _numbers(self, value, what):
        """A number or a list of numbers as floats; ControlError naming the item otherwise."""
        values = value if isinstance(value, (tuple, list)) else (value,)
        try:
            return [float(v) for v in values]
        except (TypeError, ValueError):
            raise ControlError(f"{self.label}: {what} {value!r} is not a number or a list of numbers") from None
