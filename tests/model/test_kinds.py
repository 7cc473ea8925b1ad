"""The table of control kinds (photolib.model.kinds) is complete, and the code reads it."""
from dataclasses import fields
import math
from pathlib import Path

import numpy as np
import pytest

from photolib import conditions
from photolib.leastsquares.terms import SHAPE_UNITS
from photolib.model import control, geometry, kinds
from photolib.model.control import ControlError, ControlItem
from photolib.project import format as project_format
from photolib.simulation.mission import simulate_mission
from photolib.simultaneous import shapes
from photolib.simultaneous.bundle import Bundle

PAPER_KINDS = ("distance", "angle", "horizontal_angle", "vertical_angle", "vertical_plane", "horizontal_plane",
               "plane", "vertical_line", "horizontal_line", "line", "sphere", "circle", "control_point")
#: every row of the table: a new kind is tested here without a change of this file
EVERY_KIND = kinds.KINDS


def test_the_table_holds_every_kind_the_paper_uses():
    assert [k for k in kinds.KINDS if k in PAPER_KINDS] == list(PAPER_KINDS)
    assert control.KINDS == kinds.KINDS


@pytest.mark.parametrize("name", EVERY_KIND)
def test_every_kind_has_every_field(name):
    row = kinds.KIND_TABLE[name]
    assert row.name == name
    for f in fields(row):
        assert hasattr(row, f.name), f"{name}: no field {f.name}"
    assert isinstance(row.min_points, int) and row.min_points >= 1
    assert row.exact_points is None or row.exact_points == row.min_points
    assert row.unit in kinds.UNITS and row.value in kinds.VALUE_RULES
    assert (row.unit is None) == (row.value == "none"), f"{name}: a unit needs a value and back"
    assert isinstance(row.cameras, bool) and isinstance(row.constraint, bool)
    assert all(isinstance(a, str) and a for a in row.axes)
    assert row.simultaneous, f"{name}: no conditions"
    assert row.sequential or name not in PAPER_KINDS, f"{name}: a kind of the paper without sequential conditions"
    assert isinstance(row.priority, int)
    assert isinstance(row.colour, str) and row.colour
    assert not (row.constraint and row.value != "none"), f"{name}: a constraint takes no value"


@pytest.mark.parametrize("name", EVERY_KIND)
def test_every_kind_maps_to_conditions_of_the_catalogue(name):
    row = kinds.KIND_TABLE[name]
    for condition in row.simultaneous + row.sequential:
        assert condition in conditions.SPECS, f"{name}: condition {condition!r} is not in the catalogue"
    for condition, need in row.patterns:
        assert condition in row.simultaneous and (condition in row.sequential or not row.sequential)
        assert need >= row.min_points
        assert len(conditions.instances(condition, need)) >= 1, f"{name}: {condition} has no instance at {need}"


def test_start_priority_orders_every_kind_once():
    assert sorted(kinds.START_PRIORITY) == sorted(kinds.KINDS)
    assert len({row.priority for row in kinds.KIND_TABLE.values()}) == len(kinds.KINDS)
    # the order the start of the bundle has always used (was SEQUENTIAL_PRIORITY in initial_values)
    assert kinds.START_PRIORITY[:5] == ("control_point", "vertical_line", "horizontal_plane", "horizontal_angle",
                                        "distance")


def test_one_colour_map_with_a_distinct_colour_per_kind():
    from photolib.plots import bundle as bundle_plots, mission as mission_plots
    assert len(set(kinds.KIND_COLOURS.values())) == len(kinds.KINDS)
    assert all(bundle_plots.KIND_COLOURS[k] == kinds.KIND_COLOURS[k] for k in kinds.KINDS)
    assert mission_plots.KIND_COLOURS is kinds.KIND_COLOURS
    assert bundle_plots.KIND_COLOURS["photo coordinates"] not in kinds.KIND_COLOURS.values()


def test_the_derived_views_follow_the_table():
    table = kinds.KIND_TABLE
    assert control.MIN_POINTS == {k: r.min_points for k, r in table.items()}
    assert set(control.EXACT_POINTS) == {k for k, r in table.items() if not r.partial}
    assert set(project_format.LENGTH_VALUED) == {k for k, r in table.items() if r.unit == "length"}
    assert {"distance", "sphere", "circle"} <= set(project_format.LENGTH_VALUED)
    assert set(project_format.ANGLE_VALUED) == {"angle", "horizontal_angle", "vertical_angle"}
    assert set(project_format.VALUE_REQUIRED) == {"distance", "angle"}
    assert set(project_format.NO_VALUE) == {k for k, r in table.items() if r.constraint}
    assert set(project_format.CAMERA_KINDS) == {"distance", "control_point"}
    assert project_format.AXES == {"vertical_plane": ("XZ", "YZ"), "horizontal_angle": ("X", "Y")}


@pytest.mark.parametrize("name", [k for k in EVERY_KIND if kinds.KIND_TABLE[k].unit in ("length", "angle")])
def test_validation_follows_the_value_rules(name):
    row = kinds.KIND_TABLE[name]
    ids = [f"p{i}" for i in range(row.min_points)]
    if row.value == "required":
        with pytest.raises(ControlError, match="needs its known value"):
            ControlItem(name, ids)
    else:
        ControlItem(name, ids)
    bad = -1.0 if row.unit == "length" else math.pi + 0.1
    with pytest.raises(ControlError, match="positive" if row.unit == "length" else "between 0 and pi"):
        ControlItem(name, ids, value=bad)


@pytest.fixture(scope="module")
def bundle():
    m = simulate_mission(14, n_photos=4, n_points=10)
    return m, Bundle.from_mission(m, control=[], approximations="truth")


def _item(m, name):
    ids = [q for q in m.point_ids if q.startswith("t")]
    row = kinds.KIND_TABLE[name]
    if name == "distance":
        return ControlItem(name, ids[:2], value=1.0)
    if name == "angle":
        return ControlItem(name, ids[:3], value=1.0)
    if name == "control_point":
        return ControlItem(name, ids[:1], value=(1.0, None, 2.0))
    return ControlItem(name, ids[:row.min_points + (1 if row.partial else 0)])


@pytest.mark.parametrize("name", EVERY_KIND)
def test_the_bundle_builds_only_the_conditions_of_the_kinds_row(bundle, name):
    m, b = bundle
    item = _item(m, name)
    *_, resolve = b._resolver()
    records = b._control_records(item, resolve, [], [], [], [])
    built = {r.name for r in records}
    row = kinds.KIND_TABLE[name]
    assert built and built <= set(row.simultaneous), f"{name}: built {built}, table {row.simultaneous}"
    assert {c for c, need in row.patterns if len(item.points) >= need} <= built


@pytest.mark.parametrize("name", kinds.SHAPE_KINDS)
def test_every_shape_kind_has_a_complete_shape_row(name):
    """The shape parameters of a kind: units the kernel scales, conditions of the catalogue on a shape block of
    that size, internal conditions on the shape alone, a known-radius condition, its similarity, its rules."""
    row = kinds.KIND_TABLE[name]
    shape = row.shape
    assert shape.size >= 4 and set(shape.units) <= set(SHAPE_UNITS)
    assert shape.units[:3] == ("length",) * 3 and shape.position, f"{name}: the first three are its position"
    assert shape.spans in (2, 3)
    assert row.unit == "length" and row.value == "optional" and not row.constraint, f"{name}: an optional radius"
    for condition in shape.conditions + shape.internal + (shape.radius,):
        assert condition in row.simultaneous, f"{name}: {condition} not among its simultaneous conditions"
    for condition in shape.conditions + shape.internal + (shape.radius, shape.similarity):
        blocks = conditions.spec(condition)["blocks"]
        sizes = [size for _, role, size in blocks if role == "shape"]
        assert sizes == [shape.size], f"{name}: {condition} has shape blocks {sizes}, not one of {shape.size}"
    for condition in shape.conditions:
        assert conditions.point_blocks(condition) and len(conditions.instances(condition, row.min_points))
    for condition in shape.internal:
        assert [role for _, role, _ in conditions.spec(condition)["blocks"]] == ["shape"]
    assert [role for _, role, _ in conditions.spec(shape.radius)["blocks"]] == ["shape", "observation"]
    assert shape.fit in shapes.FITS and shape.onto in ("sphere", "circle", "conditions")
    assert shape.radius_of in shape.names or callable(getattr(geometry, shape.radius_of, None))


def test_the_shape_kinds_are_the_rows_with_shape_parameters():
    assert {"sphere", "circle"} <= set(kinds.SHAPE_KINDS)
    assert all((kinds.KIND_TABLE[k].shape is not None) == (k in kinds.SHAPE_KINDS) for k in kinds.KINDS)


def test_a_kind_without_sequential_conditions_is_named_simultaneous_only(monkeypatch):
    """A row with no sequential conditions (a kind the paper does not have) is refused by name by the
    sequential absolute orientation, not crashed on."""
    from dataclasses import replace
    from photolib.sequential.absolute_orientation import absolute_orientation
    monkeypatch.setitem(kinds.KIND_TABLE, "sphere", replace(kinds.KIND_TABLE["sphere"], sequential=()))
    u = np.array([[0.3, 0.4, 0.5], [-0.6, 0.2, 0.1], [0.1, -0.7, 0.3], [0.5, 0.5, -0.4], [-0.2, -0.3, -0.8]])
    points = {f"b{i}": 2.0 * v / np.linalg.norm(v) for i, v in enumerate(u)}

    class Model:
        model_points, camera_stations, sigma = points, {}, None
    with pytest.raises(ControlError, match=r"'boulder' \(sphere\): a sphere is a kind of the simultaneous system only"):
        absolute_orientation(Model, [ControlItem("sphere", tuple(points), name="boulder")])


FORMAT_PAGE = Path(__file__).resolve().parents[2] / "docs" / "project-format.md"
CONTROL_TYPES = "| `type` | `points` | `value` (unit) | sequential | simultaneous |"


def _documented_kinds():
    """{type: [points, value, sequential, simultaneous]} of the table of control types on the format page."""
    text = FORMAT_PAGE.read_text()
    assert CONTROL_TYPES in text, f"{FORMAT_PAGE.name}: the table of control types is gone"
    table = {}
    for row in text[text.index(CONTROL_TYPES):].splitlines()[2:]:
        if not row.startswith("| `"):
            break
        cells = [c.strip() for c in row.strip().strip("|").split(" | ")]
        table[cells[0].strip("`")] = cells[1:]
    return table


def test_the_format_page_documents_every_kind_of_the_table():
    """The user documentation's one row per kind (docs/project-format.md), the one addition of a new kind
    outside the code: no kind of the table undocumented, no documented kind the table lacks."""
    documented = set(_documented_kinds())
    assert documented == set(kinds.KINDS), (f"docs/project-format.md, table of control types: add "
                                            f"{sorted(set(kinds.KINDS) - documented)}, remove "
                                            f"{sorted(documented - set(kinds.KINDS))}")


@pytest.mark.parametrize("name", EVERY_KIND)
def test_the_format_page_row_agrees_with_the_kinds_row(name):
    """Its points, its value rule and whether the sequential system uses it are those of the kinds row."""
    points, value, sequential, _ = _documented_kinds()[name]
    row = kinds.KIND_TABLE[name]
    assert points.startswith(f"exactly {row.exact_points}" if row.exact_points else f">= {row.min_points}"), points
    assert (value == "none") == (row.value == "none"), value
    assert value.startswith("optional") == (row.value == "optional"), value
    assert ("simultaneous only" in sequential) == (not row.sequential), sequential

