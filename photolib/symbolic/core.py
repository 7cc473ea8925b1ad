"""The symbolic model of one condition equation of the paper.

A :class:`Condition` holds the misclosure F (a sympy column vector) of one
*instance* of a condition (for example the points 1, 2 and i of a vertical
plane, Eq. (33)), the blocks of symbols it depends on, and what the paper
says about it.  The generator (:mod:`photolib.symbolic.codegen`) turns each
Condition into a vectorized numpy function that returns F and its Jacobian
blocks for many instances at once.

Instance pattern: the first ``shared`` point blocks are the item's first
points (1, 2, ...); when ``repeat`` is true one instance is written for
every further point i, so n points give ``n - shared`` instances.

Each entry also carries its test data (:mod:`photolib.symbolic.instances`):
``near_degenerate`` instances for every entry, ``well_conditioned`` ones where
the block defaults do not fit, and a ``true_geometry`` for every constraint on
object points.  The catalogue-wide tests read them here, so a new entry brings
its own.
"""
from dataclasses import dataclass, field

import sympy as sp

KINDS = {
    "observed": "observed, with a residual",
    "constraint": "constraint without observational error",
    "shape": "constraint that brings extra shape parameters",
    "sequential": "absolute-orientation condition of the sequential system",
}

ROLES = ("exterior_orientation", "camera_station", "object_point", "shape",
         "orientation", "model_point", "observation", "constant",
         "camera")                 # a camera's interior orientation and distortion (cameras.py)


@dataclass(frozen=True)
class Block:
    """A named group of symbols: one argument of the generated function."""
    name: str
    role: str
    symbols: tuple

    def __post_init__(self):
        if self.role not in ROLES:
            raise ValueError(f"block {self.name}: unknown role {self.role}")

    @property
    def size(self):
        return len(self.symbols)


def point(name, suffix, role="object_point"):
    """A 3-vector block of symbols X_suffix, Y_suffix, Z_suffix."""
    return Block(name, role, sp.symbols(f"X_{suffix} Y_{suffix} Z_{suffix}", real=True))


@dataclass
class Condition:
    eq: str                       # equation number(s) of the paper, e.g. "33-34"
    name: str                     # name of the generated function
    family: str                   # module under symbolic/ and generated/
    kind: str                     # a key of KINDS
    title: str
    blocks: list                  # Block list: parameters, observations, constants
    expression: sp.Matrix         # misclosure F of one instance (m x 1)
    count: str                    # independent conditions supplied by n points, in words
    independent: object           # n -> number of independent conditions
    min_points: int               # fewest points for which a condition exists
    shared: int = 0               # instance pattern, see module docstring
    repeat: bool = False
    rank_per_instance: int = 0    # 0 means: every row is independent
    doc: str = ""
    printed: str = ""             # the printed form, LaTeX, where it differs
    note: str = ""                # why the code departs from the print
    net: object = None            # n -> net conditions on the points (shapes)
    # test data (photolib.symbolic.instances): (args, rng, n) -> None, changing the instances in place
    near_degenerate: object = None    # nearly coincident points, angles 1e-3 from singular, ...
    well_conditioned: object = None   # where the block defaults are no generic instance
    true_geometry: object = None      # (rng, n) -> (points, shape or None, off direction): constraints
    extra: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"{self.name}: unknown kind {self.kind}")
        self.expression = sp.Matrix(self.expression)
        if not self.rank_per_instance:
            self.rank_per_instance = self.rows

    @property
    def rows(self):
        return self.expression.shape[0]

    @property
    def generated(self):
        return f"photolib.generated.{self.family}.{self.name}"

    def block(self, name):
        return next(b for b in self.blocks if b.name == name)

    @property
    def differentiated(self):
        """Blocks with a Jacobian: every block that is not a constant."""
        return [b for b in self.blocks if b.role != "constant"]

    def jacobian(self, block_name):
        return self.expression.jacobian(self.block(block_name).symbols)

    def spec(self):
        """Plain-data description written next to the generated function."""
        return {
            "eq": self.eq, "name": self.name, "kind": self.kind,
            "title": self.title, "rows": self.rows,
            "rank_per_instance": self.rank_per_instance,
            "blocks": [(b.name, b.role, b.size) for b in self.blocks],
            "shared": self.shared, "repeat": self.repeat,
            "min_points": self.min_points, "count": self.count,
            "generated": self.generated, "note": self.note, "printed": self.printed,
        }
