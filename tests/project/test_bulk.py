"""The common, valid photo coordinates checked as columns (photolib.project.bulk) and the nesting depth
read from the text: the same answers as the field-by-field checks, which still name every problem."""
import gc
import json
from pathlib import Path

import pytest

from photolib.project import bulk, files
from photolib.project.checks import ProjectError
from photolib.project.files import MAX_NESTING, _nesting_depth, _text_depth
from photolib.project.validate import validate_project

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

# ---------------------------------------------------------------------------- the photo coordinates as columns


def test_the_photo_coordinates_checked_as_columns_equal_the_field_by_field_checks(monkeypatch):
    data = json.loads((EXAMPLES / "surface.json").read_text())
    data["photo_coordinates"][3]["sigma"] = [0.004, 0.006]          # a pair of sigmas
    data["photo_coordinates"][4]["comment"] = "re-measured"
    fast = validate_project(json.loads(json.dumps(data)))
    assert bulk.photo_coordinates(data["photo_coordinates"], fast.units.photo_to_m,
                                  {p.id: i for i, p in enumerate(fast.photos)},
                                  {q.id: i for i, q in enumerate(fast.points)}) is not None
    monkeypatch.setattr(bulk, "photo_coordinates", lambda *args: None)
    slow = validate_project(json.loads(json.dumps(data)))
    assert fast.photo_coordinates == slow.photo_coordinates and len(fast.photo_coordinates) > 100


@pytest.mark.parametrize("change", [
    lambda o: o.update(x=True), lambda o: o.update(y="1.0"), lambda o: o.update(sigma=-0.005),
    lambda o: o.update(sigma=[0.005]), lambda o: o.update(sigma=None), lambda o: o.update(photo=["P1"]),
    lambda o: o.update(point="nowhere"), lambda o: o.update(x=float("nan")), lambda o: o.update(x=10 ** 400),
    lambda o: o.update(sigam=0.005), lambda o: o.pop("y"), lambda o: o.update(sigma=1e-20)])
def test_any_unusual_photo_coordinate_goes_to_the_field_by_field_checks(change):
    data = json.loads((EXAMPLES / "surface.json").read_text())
    change(data["photo_coordinates"][7])
    project_ids = {p["id"]: i for i, p in enumerate(data["photos"])}
    point_ids = {q["id"]: i for i, q in enumerate(data["points"])}
    assert bulk.photo_coordinates(data["photo_coordinates"], 1e-3, project_ids, point_ids) is None


def test_a_repeated_measurement_goes_to_the_field_by_field_checks():
    data = json.loads((EXAMPLES / "surface.json").read_text())
    data["photo_coordinates"].append(dict(data["photo_coordinates"][0]))
    ids = ({p["id"]: i for i, p in enumerate(data["photos"])}, {q["id"]: i for i, q in enumerate(data["points"])})
    assert bulk.photo_coordinates(data["photo_coordinates"], 1e-3, *ids) is None
    with pytest.raises(ProjectError, match="duplicate measurement"):
        validate_project(data)


@pytest.mark.parametrize("text", ['{}', '[]', '1', '"[[["', '{"a": [[1], {"b": "]]]{{{"}]}', '[[[[[[]]]]]]',
                                  '{"x": "a\\"["}', '[' * 70 + ']' * 70])
def test_the_nesting_depth_from_the_text_is_that_of_the_parsed_json(text):
    value = json.loads(text)
    deepest = min(_nesting_depth(value), MAX_NESTING + 1)        # the walk stops past MAX_NESTING
    assert min(_nesting_depth(value, text), MAX_NESTING + 1) == deepest
    if "\\" not in text:
        assert min(_text_depth(text.encode(), block=3), MAX_NESTING + 1) == deepest


def test_the_points_checked_as_columns_equal_the_field_by_field_checks(monkeypatch):
    data = json.loads((EXAMPLES / "surface_control_points.json").read_text())
    data["points"][2].pop("approximate", None)                      # one point without an approximation
    assert any(q.get("control") for q in data["points"])            # control points stay field by field
    assert bulk.points(data["points"], 1.0) is not None
    fast = validate_project(json.loads(json.dumps(data)))
    monkeypatch.setattr(bulk, "points", lambda *args: None)
    slow = validate_project(json.loads(json.dumps(data)))
    assert (fast.points, fast.control, fast.control_origin) == (slow.points, slow.control, slow.control_origin)


@pytest.mark.parametrize("change", [
    lambda q: q.update(id=7), lambda q: q.update(id=""), lambda q: q.update(id="tab\there"),
    lambda q: q.update(id="x" * 201), lambda q: q.update(approximate=[1.0, 2.0]),
    lambda q: q.update(approximate=[1.0, 2.0, True]), lambda q: q.update(approximate={"X": 1.0}),
    lambda q: q.update(colour="red"), lambda q: q.pop("id")])
def test_any_unusual_point_goes_to_the_field_by_field_checks(change):
    data = json.loads((EXAMPLES / "surface.json").read_text())
    change(data["points"][5])
    assert bulk.points(data["points"], 1.0) is None


def test_a_repeated_point_id_goes_to_the_field_by_field_checks():
    data = json.loads((EXAMPLES / "surface.json").read_text())
    data["points"].append(dict(data["points"][0]))
    assert bulk.points(data["points"], 1.0) is None
    with pytest.raises(ProjectError, match="duplicate id"):
        validate_project(data)


def test_reading_pauses_garbage_collection_and_restores_it(monkeypatch):
    states = []
    original = validate_project

    def watching(*args, **kwargs):
        states.append(gc.isenabled())
        return original(*args, **kwargs)

    monkeypatch.setattr(files, "validate_project", watching)
    assert gc.isenabled()
    project = files.read_project(EXAMPLES / "surface.json")
    assert states == [False] and gc.isenabled() and project.photo_coordinates
    gc.disable()
    try:
        with files.collection_paused():
            pass
        assert not gc.isenabled()                    # a caller's own choice is kept
    finally:
        gc.enable()
