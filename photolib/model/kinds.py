"""The table of control kinds: the one home of every per-kind fact.

Each row (:class:`Kind`) says, for one kind of relative control
(photolib.model.control):

- ``min_points`` / ``exact_points``: how many point ids it takes;
- ``unit``: the unit of its value ("length", "angle", "coordinates", or
  None for a kind that takes no value) and ``value``: whether the value is
  "required", "optional" or "none";
- ``cameras``: whether its ids may name camera stations (photo ids);
- ``axes``: the refinements ``axis`` may take (sequential system, Eq. (13)-(14), (23)-(25));
- ``constraint``: True where the simultaneous system holds it exactly
  (no sigma allowed), False where it is observed (exact without a sigma);
- ``patterns``: the conditions laid out over its points by
  ``conditions.instances`` (the instance pattern), each with the number of
  points it needs, the same in both systems;
- ``simultaneous`` / ``sequential``: every catalogue condition (photolib.conditions)
  the bundle (Eq. (26)-(54)) and the sequential object terms (Eq. (1)-(25)) may build for it;
- ``priority``: the order in which the start of the bundle tries the items
  in the sequential absolute orientation (smaller first);
- ``colour``: its colour in every plot;
- ``shape``: for a kind with shape parameters (sphere, circle, ...), its
  :class:`Shape` (the parameters, their units and the rules that handle
  them); None for every other kind;
- ``values``: how many numbers its value has (a rectangle's sides [a, b]: 2;
  a control point's coordinates are its own rule).

A new kind is one row here; the completeness test (tests/model/test_kinds.py)
fails when a row misses a field or names a condition the catalogue lacks.
This module imports nothing from photolib.
"""
from dataclasses import dataclass

__all__ = ["Kind", "Shape", "SHAPE_KINDS", "KIND_TABLE", "KINDS", "kind", "valued_condition", "START_PRIORITY", "KIND_COLOURS", "UNITS", "VALUE_RULES"]

UNITS = ("length", "angle", "coordinates", None)
VALUE_RULES = ("required", "optional", "none")


@dataclass(frozen=True)
class Shape:
    """The shape parameters of a kind and the rules that handle them (simultaneous system).

    - ``parameters``: ((name, unit), ...) in the order of the generated shape
      block; the first three are a point of the shape (its centre, a point
      of its axis) in lengths, named ``position`` in words.  The unit
      ("length", "length^2" or "1": photolib.leastsquares.terms.SHAPE_UNITS) scales the
      unit-free size of a correction in the iterations (photolib.leastsquares.iterate);
    - ``spans``: the dimensions its points must span: 2 (not on a line), 3
      (not on a plane);
    - ``conditions``: the conditions written for every instance over its
      points, each with the shape's block last (photolib.conditions.instances);
    - ``internal``: exact conditions on the shape parameters alone that make
      the parameterization regular (a unit axis direction, ...);
    - ``radius``: the condition of a known radius (observed, or exact
      without a sigma), and ``radius_of``: the parameter that is the radius,
      or a function of photolib.model.geometry giving it from the parameters;
    - ``similarity``: the condition of the shape parameters under the
      similarity of Eq. (1) (the datum matrix, photolib.simultaneous.datum);
    - ``fit``: where the start values come from: a fit of photolib.simultaneous.shapes
      ("fit_sphere", "fit_circle"), or "conditions": its generic rule (least
      squares of ``conditions`` and ``internal`` over the shape parameters,
      the points held);
    - ``onto``: how points are moved onto the shape: "sphere", "circle", or
      "conditions" (the generic rule: the nearest point on the conditions).
    """
    parameters: tuple
    position: str
    spans: int
    conditions: tuple
    internal: tuple
    radius: str
    radius_of: str
    similarity: str
    fit: str
    onto: str

    @property
    def names(self):
        return tuple(name for name, _ in self.parameters)

    @property
    def units(self):
        return tuple(unit for _, unit in self.parameters)

    @property
    def size(self):
        return len(self.parameters)


@dataclass(frozen=True)
class Kind:
    name: str
    min_points: int
    exact_points: object            # int, or None where any number >= min_points is allowed
    unit: object                    # one of UNITS
    value: str                      # one of VALUE_RULES
    cameras: bool
    axes: tuple
    constraint: bool
    patterns: tuple                 # ((condition, points it needs), ...)
    simultaneous: tuple
    sequential: tuple
    priority: int
    colour: str
    shape: Shape = None
    values: int = 1

    @property
    def partial(self):
        """True where the item's points that a model holds are still an item of this kind."""
        return self.exact_points is None


_ROWS = (
    # name, min_points, exact_points, unit, value, cameras, axes, constraint, patterns, simultaneous,
    # sequential, priority, colour
    Kind("distance", 2, 2, "length", "required", True, (), False, (),
         ("camera_camera_distance", "point_point_distance", "camera_point_distance"),
         ("camera_camera_distance", "point_point_distance", "camera_point_distance"), 4, "tab:red"),
    Kind("angle", 3, 3, "angle", "required", False, (), False, (),
         ("angle",), ("angle",), 9, "tab:green"),
    Kind("horizontal_angle", 3, 3, "angle", "optional", False, ("X", "Y"), False,
         (("horizontal_plane", 3),), ("angle", "horizontal_plane"), ("angle", "horizontal_plane", "vertical_line"),
         3, "mediumseagreen"),
    Kind("vertical_angle", 3, 3, "angle", "optional", False, (), False,
         (("vertical_plane", 3),), ("angle", "vertical_plane"), ("angle", "vertical_plane"), 8, "darkgreen"),
    Kind("vertical_plane", 3, None, None, "none", False, ("XZ", "YZ"), True,
         (("vertical_plane", 3),), ("vertical_plane",), ("vertical_plane", "vertical_line"), 7, "tab:cyan"),
    Kind("horizontal_plane", 3, None, None, "none", False, (), True,
         (("horizontal_plane", 3),), ("horizontal_plane",), ("horizontal_plane",), 2, "lightseagreen"),
    Kind("plane", 4, None, None, "none", False, (), True,
         (("general_plane", 4),), ("general_plane",), ("general_plane",), 11, "steelblue"),
    Kind("vertical_line", 2, None, None, "none", False, (), True,
         (("vertical_line", 2),), ("vertical_line",), ("vertical_line",), 1, "tab:pink"),
    Kind("horizontal_line", 2, None, None, "none", False, (), True,
         (("horizontal_line_level", 2), ("horizontal_line_plan", 3)),
         ("horizontal_line_level", "horizontal_line_plan"), ("horizontal_line_level", "horizontal_line_plan"),
         6, "hotpink"),
    Kind("line", 3, None, None, "none", False, (), True,
         (("general_line", 3),), ("general_line",), ("general_line",), 12, "palevioletred"),
    Kind("sphere", 5, None, "length", "optional", False, (), False, (),
         ("sphere", "sphere_radius"), ("sphere", "circle_point"), 5, "tab:purple",
         Shape((("a", "length"), ("b", "length"), ("c", "length"), ("d", "length^2")), "a, b, c", 3,
               ("sphere",), (), "sphere_radius", "sphere_radius", "sphere_similarity", "fit_sphere", "sphere")),
    Kind("circle", 4, None, "length", "optional", False, (), False, (),
         ("circle_point", "circle_plane", "circle_radius"), ("circle_point", "circle_plane"), 10, "tab:brown",
         Shape((("X_0", "length"), ("Y_0", "length"), ("Z_0", "length"), ("R", "length")), "centre", 2,
               ("circle_point", "circle_plane"), (), "circle_radius", "R", "circle_similarity", "fit_circle",
               "circle")),
    Kind("cylinder", 6, None, "length", "optional", False, (), False, (),
         ("cylinder", "cylinder_axis", "cylinder_radius"), (), 13, "tab:olive",
         Shape((("X_a", "length"), ("Y_a", "length"), ("Z_a", "length"), ("d_x", "1"), ("d_y", "1"), ("d_z", "1"),
                ("r_c", "length")), "axis point", 3, ("cylinder",), ("cylinder_axis",), "cylinder_radius", "r_c",
               "cylinder_similarity", "conditions", "conditions")),
    Kind("rectangle", 4, 4, "length", "optional", False, (), False, (("rectangle", 4),),
         ("rectangle", "rectangle_sides"), (), 14, "goldenrod", values=2),
    Kind("square", 4, 4, "length", "optional", False, (), False, (("square", 4),),
         ("square", "square_side"), (), 15, "darkgoldenrod"),
    Kind("control_point", 1, 1, "coordinates", "required", True, (), False, (),
         ("point_coordinates", "observed_exterior"), ("absolute_control",), 0, "tab:orange"),
)

#: the table, by kind name, in the order of the paper
KIND_TABLE = {row.name: row for row in _ROWS}
KINDS = tuple(KIND_TABLE)
#: the kinds in the order the start of the bundle tries them (every kind, by construction)
START_PRIORITY = tuple(sorted(KINDS, key=lambda name: KIND_TABLE[name].priority))
#: the colour of each kind, the one colour map of the plots
KIND_COLOURS = {name: row.colour for name, row in KIND_TABLE.items()}
#: the kinds with shape parameters
SHAPE_KINDS = tuple(name for name, row in KIND_TABLE.items() if row.shape is not None)


def kind(name):
    """The row of the kind ``name``; KeyError naming the known kinds otherwise."""
    try:
        return KIND_TABLE[name]
    except KeyError:
        raise KeyError(f"unknown control kind {name!r}; known kinds: {', '.join(KINDS)}") from None


def valued_condition(name):
    """The condition of an observed value of a kind of distinct points without shape parameters (a
    rectangle's sides): its one simultaneous condition beyond its patterns."""
    row = kind(name)
    laid_out = {condition for condition, _ in row.patterns}
    (condition,) = [c for c in row.simultaneous if c not in laid_out]
    return condition
