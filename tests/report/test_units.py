"""The report's units of observed values come from the kinds table (photolib.model.kinds: unit)."""
from types import SimpleNamespace

import pytest

from photolib.model.kinds import KIND_TABLE
from photolib.report.bundle import observation_unit, value_unit


@pytest.mark.parametrize("kind", sorted(KIND_TABLE))
def test_every_kind_reports_its_value_in_the_unit_of_its_row(kind):
    expected = "angle" if KIND_TABLE[kind].unit == "angle" else "length"
    assert value_unit(kind) == expected
    for condition in KIND_TABLE[kind].simultaneous:          # whatever the condition is called
        if condition not in ("collinearity", "observed_exterior"):
            assert observation_unit(SimpleNamespace(condition=condition, kind=kind), "value") == expected


def test_photo_coordinates_and_observed_exterior_orientations():
    assert observation_unit(SimpleNamespace(condition="collinearity", kind="photo coordinates"), "x") == "photo"
    exterior = SimpleNamespace(condition="observed_exterior", kind="control_point")
    assert [observation_unit(exterior, f"observed_exterior[{k}]") for k in range(6)] == ["angle"] * 3 + ["length"] * 3


def test_a_kind_is_read_from_the_table_not_from_its_condition_name():
    """An angle-valued kind whose observed condition is not called "angle" still reports in angles."""
    assert observation_unit(SimpleNamespace(condition="horizontal_plane", kind="horizontal_angle"), "value") == "angle"
    assert observation_unit(SimpleNamespace(condition="sphere_radius", kind="sphere"), "value") == "length"
