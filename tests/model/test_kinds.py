"""The table of control kinds (photolib.model.kinds) is complete, and the code reads it."""
from dataclasses import fields
import math

import pytest

from photolib import conditions
from photolib.model import control, kinds
from photolib.model.control import ControlError, ControlItem
from photolib.project import format as project_format
from photolib.simulation.mission import simulate_mission
from photolib.simultaneous.bundle import Bundle

EVERY_KIND = ("distance", "angle", "horizontal_angle", "vertical_angle", "vertical_plane", "horizontal_plane",
              "plane", "vertical_line", "horizontal_line", "line", "sphere", "circle", "control_point")


def test_the_table_holds_every_kind_the_paper_uses():
    assert kinds.KINDS == EVERY_KIND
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
    assert row.simultaneous and row.sequential, f"{name}: no conditions"
    assert isinstance(row.priority, int)
    assert isinstance(row.colour, str) and row.colour
    assert not (row.constraint and row.value != "none"), f"{name}: a constraint takes no value"


@pytest.mark.parametrize("name", EVERY_KIND)
def test_every_kind_maps_to_conditions_of_the_catalogue(name):
    row = kinds.KIND_TABLE[name]
    for condition in row.simultaneous + row.sequential:
        assert condition in conditions.SPECS, f"{name}: condition {condition!r} is not in the catalogue"
    for condition, need in row.patterns:
        assert condition in row.simultaneous and condition in row.sequential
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
    assert set(project_format.LENGTH_VALUED) == {"distance", "sphere", "circle"}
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
