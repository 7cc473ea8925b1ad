"""Project files: reading, unit conversion and every validation error.

Each validation test writes a small project with one defect and asserts
that the error names the file, the item (position and id) and the problem.
"""
import copy
import json
import math

import pytest

from photolib.project.checks import ProjectError
from photolib.project.files import (load_json, read_any, read_model, read_project, write_json_atomic,
                                    write_text_atomic)
from photolib.project.validate import validate_project
from photolib.project.format import ModelProject, Project


def small_project():
    """Two photos, four points on both, a measured base and a horizontal plane."""
    points = ["a", "b", "c", "d"]
    return {
        "format": "photolib-project", "version": 1, "title": "test",
        "units": {"length": "m", "photo_length": "mm", "angle": "deg"},
        "photos": [
            {"id": "P1", "focal_length": 50.0, "principal_point": [0.01, -0.02],
             "exterior": {"omega": 90.0, "phi": 0.0, "kappa": 0.0, "X": 0.0, "Y": 0.0, "Z": 1.5}},
            {"id": "P2", "focal_length": 50.0},
        ],
        "points": [{"id": "a", "approximate": [1.0, 5.0, 0.0]},
                   {"id": "b", "control": {"X": None, "Y": None, "Z": 0.0, "sigma": 0.01}},
                   {"id": "c"}, {"id": "d"}],
        "photo_coordinates": [{"photo": p, "point": q, "x": 1.0 + k, "y": -2.0 + k, "sigma": 0.005}
                              for p in ("P1", "P2") for k, q in enumerate(points)],
        "control": [
            {"type": "distance", "points": ["P1", "P2"], "value": 1.2, "sigma": 0.002, "name": "base"},
            {"type": "horizontal_plane", "points": ["a", "b", "c"], "name": "platform"},
            {"type": "angle", "points": ["a", "b", "c"], "value": 90.0, "sigma": 0.1},
        ],
        "options": {"datum": "inner", "max_iterations": 10, "tolerance": 1e-9},
    }


def small_model():
    return {
        "format": "photolib-model", "version": 1,
        "units": {"length": "m", "angle": "deg"}, "sigma": 0.001,
        "model_points": [{"id": q, "x": float(k), "y": float(k * k), "z": 0.1 * k} for k, q in enumerate("abcd")],
        "camera_stations": [{"id": "L", "x": 0.0, "y": 0.0, "z": 1.0}, {"id": "R", "x": 1.0, "y": 0.0, "z": 1.0}],
        "control": [{"type": "distance", "points": ["L", "R"], "value": 0.5, "sigma": 0.001},
                    {"type": "horizontal_plane", "points": ["a", "b", "c"]}],
    }


def write(tmp_path, data, name="project.json"):
    path = tmp_path / name
    path.write_text(json.dumps(data, indent=1))
    return path


def errors_of(tmp_path, data, reader=read_project):
    path = write(tmp_path, data)
    with pytest.raises(ProjectError) as info:
        reader(path)
    return path, info.value.errors


def assert_one_error(path, errors, item, problem):
    """Exactly one error, naming the file, the item and the problem."""
    assert len(errors) == 1, "\n".join(errors)
    error = errors[0]
    assert error.startswith(f"{path}: "), error
    assert item in error, error
    assert problem in error, error


# --- valid files -----------------------------------------------------------

def test_a_valid_project_is_read_in_si_units(tmp_path):
    project = read_project(write(tmp_path, small_project()))
    assert isinstance(project, Project)
    p1 = project.photos[0]
    assert p1.focal_length == pytest.approx(0.050)
    assert p1.principal_point == pytest.approx((1e-5, -2e-5))
    assert p1.exterior["omega"] == pytest.approx(math.pi / 2)
    assert project.photos[1].exterior is None
    assert project.photo_coordinates[1].xy == pytest.approx((2e-3, -1e-3))
    assert project.photo_coordinates[1].sigma == pytest.approx((5e-6, 5e-6))
    kinds = [c.kind for c in project.control]
    assert kinds == ["control_point", "distance", "horizontal_plane", "angle"]
    assert project.control[0].value == (None, None, 0.0)
    assert project.control[3].value == pytest.approx(math.pi / 2)
    assert project.control[3].sigma == pytest.approx(math.radians(0.1))
    assert project.control_origin[0] == "points[1].control"
    assert project.options["max_iterations"] == 10


def test_other_units_are_converted(tmp_path):
    data = small_project()
    data["units"] = {"length": "km", "photo_length": "um", "angle": "gon"}
    project = read_project(write(tmp_path, data))
    assert project.control[1].value == pytest.approx(1200.0)
    assert project.control[3].value == pytest.approx(math.pi * 90.0 / 200.0)
    assert project.photos[0].focal_length == pytest.approx(50e-6)


def test_photo_length_defaults_to_length(tmp_path):
    data = small_project()
    data["units"] = {"length": "mm", "angle": "rad"}
    data["control"][2]["value"] = 1.0
    data["control"][2]["sigma"] = 0.01
    project = read_project(write(tmp_path, data))
    assert project.units.photo_length == "mm"
    assert project.photos[0].focal_length == pytest.approx(0.05)


def test_default_photo_coordinate_sigma(tmp_path):
    data = small_project()
    for o in data["photo_coordinates"]:
        del o["sigma"]
    data["options"]["photo_coordinate_sigma"] = [0.004, 0.006]
    project = read_project(write(tmp_path, data))
    assert project.photo_coordinates[0].sigma == pytest.approx((4e-6, 6e-6))


def test_read_any_dispatches_on_format(tmp_path):
    assert isinstance(read_any(write(tmp_path, small_project(), "p.json")), Project)
    model = read_any(write(tmp_path, small_model(), "m.json"))
    assert isinstance(model, ModelProject)
    assert [p.id for p in model.model_points if p.camera_station] == ["L", "R"]


# --- the file itself -------------------------------------------------------

def test_not_json(tmp_path):
    path = tmp_path / "broken.json"
    path.write_text('{"format": "photolib-project",\n "version": 1,,}')
    with pytest.raises(ProjectError) as info:
        read_project(path)
    assert_one_error(path, info.value.errors, str(path), "not valid JSON")
    assert "line 2" in info.value.errors[0]


def test_file_not_found(tmp_path):
    path = tmp_path / "missing.json"
    with pytest.raises(ProjectError, match="file not found"):
        read_project(path)


def test_duplicate_key_in_an_object(tmp_path):
    path = tmp_path / "dup.json"
    path.write_text('{"format": "photolib-project", "version": 1, "version": 1}')
    with pytest.raises(ProjectError, match="'version' appears twice"):
        load_json(path)


def test_wrong_format_names_the_right_command(tmp_path):
    path, errors = errors_of(tmp_path, small_model())
    assert any("format" in e and "photolib-model" in e and "orient" in e for e in errors), errors


def test_unsupported_version(tmp_path):
    data = small_project()
    data["version"] = 7
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "version", "unsupported version 7")


# --- each validation error -------------------------------------------------

def test_unknown_length_unit(tmp_path):
    data = small_project()
    data["units"]["length"] = "furlong"
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "units", 'unknown length unit "furlong"')


def test_unknown_angle_unit(tmp_path):
    data = small_project()
    data["units"]["angle"] = "grad"
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "units", 'unknown angle unit "grad"')


def test_missing_units(tmp_path):
    data = small_project()
    del data["units"]
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "units", "missing section 'units'")


def test_missing_field_of_a_photo(tmp_path):
    data = small_project()
    del data["photos"][1]["focal_length"]
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "photos[1] (id 'P2')", "missing field 'focal_length'")


def test_missing_field_of_a_photo_coordinate(tmp_path):
    data = small_project()
    del data["photo_coordinates"][5]["y"]
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "photo_coordinates[5] (photo 'P2', point 'b')", "missing field 'y'")


def test_missing_sigma_of_a_photo_coordinate(tmp_path):
    data = small_project()
    del data["photo_coordinates"][0]["sigma"]
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "photo_coordinates[0] (photo 'P1', point 'a')", "missing field 'sigma'")


def test_missing_type_of_a_control_item(tmp_path):
    data = small_project()
    del data["control"][1]["type"]
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "control[1] (name 'platform')", "missing field 'type'")


def test_missing_exterior_element(tmp_path):
    data = small_project()
    del data["photos"][0]["exterior"]["kappa"]
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "photos[0] (id 'P1')", "missing field 'kappa'")


def test_wrong_type_of_a_number(tmp_path):
    data = small_project()
    data["photos"][0]["focal_length"] = "50 mm"
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "photos[0] (id 'P1')", "field 'focal_length' must be a number, got a string")


def test_wrong_type_of_a_section(tmp_path):
    data = small_project()
    data["control"] = {"type": "distance"}
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "control", "must be a list, got an object")


def test_wrong_type_of_a_list_entry(tmp_path):
    data = small_project()
    data["points"].append("e")
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "points[4]", "must be an object, got a string")


def test_wrong_type_true_is_not_a_number(tmp_path):
    data = small_project()
    data["photo_coordinates"][2]["x"] = True
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "photo_coordinates[2] (photo 'P1', point 'c')", "field 'x' must be a number")


def test_wrong_length_of_approximate_coordinates(tmp_path):
    data = small_project()
    data["points"][0]["approximate"] = [1.0, 2.0]
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "points[0] (id 'a')", "'approximate' must be a list of 3 numbers")


def test_unknown_field_catches_a_typo(tmp_path):
    data = small_project()
    data["photo_coordinates"][3]["sigam"] = 0.005
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "photo_coordinates[3] (photo 'P1', point 'd')", "unknown field 'sigam'")


def test_unknown_photo_id(tmp_path):
    data = small_project()
    data["photo_coordinates"].append({"photo": "P9", "point": "a", "x": 0.0, "y": 0.0, "sigma": 0.005})
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "photo_coordinates[8] (photo 'P9', point 'a')", "unknown photo id 'P9'")


def test_unknown_point_id_in_photo_coordinates(tmp_path):
    data = small_project()
    data["photo_coordinates"][6]["point"] = "rock_2"
    data["photo_coordinates"].append({"photo": "P2", "point": "c", "x": 0.0, "y": 0.0, "sigma": 0.005})
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "photo_coordinates[6] (photo 'P2', point 'rock_2')", "unknown point id 'rock_2'")


def test_unknown_point_id_in_control(tmp_path):
    data = small_project()
    data["control"][1]["points"] = ["a", "b", "zz"]
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "control[1] (name 'platform', type 'horizontal_plane')", "unknown point id 'zz'")


def test_unknown_control_type(tmp_path):
    data = small_project()
    data["control"][1]["type"] = "ellipsoid"
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "control[1] (name 'platform', type 'ellipsoid')", 'unknown control type "ellipsoid"')


def test_non_positive_sigma_of_a_photo_coordinate(tmp_path):
    data = small_project()
    data["photo_coordinates"][4]["sigma"] = 0.0
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "photo_coordinates[4] (photo 'P2', point 'a')",
                     "a standard deviation must be positive, got 0")


def test_non_positive_sigma_of_a_control_item(tmp_path):
    data = small_project()
    data["control"][0]["sigma"] = -0.002
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "control[0] (name 'base', type 'distance')",
                     "a standard deviation must be positive, got -0.002")


def test_non_positive_sigma_of_a_control_point(tmp_path):
    data = small_project()
    data["points"][1]["control"]["sigma"] = [0.01, 0.01, 0.0]
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "points[1] (id 'b')", "a standard deviation must be positive, got 0")


def test_too_few_points_for_a_plane(tmp_path):
    data = small_project()
    data["control"][1]["points"] = ["a", "b"]
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "control[1] (name 'platform', type 'horizontal_plane')",
                     "too few points for a horizontal_plane: needs at least 3, got 2")


def test_too_few_points_for_a_sphere(tmp_path):
    data = small_project()
    data["control"].append({"type": "sphere", "points": ["a", "b", "c", "d"], "name": "boulder"})
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "control[3] (name 'boulder', type 'sphere')", "needs at least 5, got 4")


def test_wrong_number_of_points_for_a_distance(tmp_path):
    data = small_project()
    data["control"][0]["points"] = ["P1", "P2", "a"]
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "control[0] (name 'base', type 'distance')", "takes exactly 2 points, got 3")


def test_duplicate_photo_id(tmp_path):
    data = small_project()
    data["photos"][1]["id"] = "P1"
    for o in data["photo_coordinates"]:
        o["photo"] = "P1"
    data["photo_coordinates"] = data["photo_coordinates"][:4]
    data["control"][0]["points"] = ["P1", "a"]
    path, errors = errors_of(tmp_path, data)
    assert any("photos[1] (id 'P1')" in e and "duplicate id 'P1' (also photos[0])" in e for e in errors), errors
    assert all(e.startswith(f"{path}: ") for e in errors)


def test_duplicate_point_id(tmp_path):
    data = small_project()
    data["points"].append({"id": "c"})
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "points[4] (id 'c')", "duplicate id 'c' (also points[2])")


def test_a_point_id_equal_to_a_photo_id(tmp_path):
    data = small_project()
    data["points"][3]["id"] = "P2"
    for o in data["photo_coordinates"]:
        if o["point"] == "d":
            o["point"] = "P2"
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "points[3] (id 'P2')", "duplicate id 'P2': it is also the id of photos[1]")


def test_duplicate_measurement(tmp_path):
    data = small_project()
    data["photo_coordinates"].append(dict(data["photo_coordinates"][0]))
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "photo_coordinates[8] (photo 'P1', point 'a')",
                     "already photo_coordinates[0]")


def test_a_point_on_no_photo(tmp_path):
    data = small_project()
    data["points"].append({"id": "rock_2"})
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "points[4] (id 'rock_2')", "a point on no photo")


def test_a_point_on_one_photo(tmp_path):
    data = small_project()
    data["photo_coordinates"] = [o for o in data["photo_coordinates"] if not (o["point"] == "d" and o["photo"] == "P2")]
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "points[3] (id 'd')", "observed on one photo only ('P1')")


def test_a_photo_with_too_few_points(tmp_path):
    data = small_project()
    data["photos"].append({"id": "P3", "focal_length": 50.0})
    data["photo_coordinates"] += [{"photo": "P3", "point": q, "x": 0.0, "y": 0.0, "sigma": 0.005} for q in "ab"]
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "photos[2] (id 'P3')", "has 2 photo coordinates; at least 3")


def test_nan_in_a_photo_coordinate(tmp_path):
    data = small_project()
    data["photo_coordinates"][7]["x"] = float("nan")
    path, errors = errors_of(tmp_path, data)       # json.dumps writes the literal NaN
    assert_one_error(path, errors, "photo_coordinates[7] (photo 'P2', point 'd')", "field 'x' is NaN")


def test_infinity_in_a_control_value(tmp_path):
    data = small_project()
    data["control"][0]["value"] = float("inf")
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "control[0] (name 'base', type 'distance')", "field 'value' is not finite")


def test_nan_in_a_control_coordinate(tmp_path):
    data = small_project()
    data["points"][1]["control"]["Z"] = float("nan")
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "points[1] (id 'b')", "control coordinate Z is NaN")


def test_a_distance_without_its_value(tmp_path):
    data = small_project()
    del data["control"][0]["value"]
    del data["control"][0]["sigma"]
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "control[0] (name 'base', type 'distance')", "missing field 'value'")


def test_a_negative_distance(tmp_path):
    data = small_project()
    data["control"][0]["value"] = -1.2
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "control[0] (name 'base', type 'distance')", "field 'value' must be positive")


def test_an_angle_of_180_degrees(tmp_path):
    data = small_project()
    data["control"][2]["value"] = 180.0
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "control[2] (type 'angle')", "strictly between 0 and 180 deg, got 180.0 deg")


def test_a_plane_takes_no_value(tmp_path):
    data = small_project()
    data["control"][1]["value"] = 3.0
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "control[1] (name 'platform', type 'horizontal_plane')", "takes no 'value'")


def test_a_camera_station_on_a_plane(tmp_path):
    data = small_project()
    data["control"][1]["points"] = ["a", "b", "P1"]
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "control[1] (name 'platform', type 'horizontal_plane')",
                     "'P1' is a camera station")


def test_an_axis_the_kind_does_not_take(tmp_path):
    data = small_project()
    data["control"][1]["axis"] = "XZ"
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "control[1] (name 'platform', type 'horizontal_plane')", 'axis "XZ" is not allowed')


def test_a_control_point_without_any_coordinate(tmp_path):
    data = small_project()
    data["points"][1]["control"] = {"X": None, "Y": None, "Z": None}
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "points[1] (id 'b')", "no known coordinate")


def test_bad_options(tmp_path):
    data = small_project()
    data["options"] = {"datum": "outer", "max_iterations": 2.5, "tolerance": 0}
    path, errors = errors_of(tmp_path, data)
    assert len(errors) == 3
    assert all(e.startswith(f"{path}: options") for e in errors)
    assert "options.datum: unknown datum 'outer'" in errors[0]
    assert "whole number" in errors[1] and "must be positive" in errors[2]


def test_minimal_constraints_are_read(tmp_path):
    data = small_project()
    data["options"]["datum"] = {"hold": [{"photo": "P1"}, {"point": "a", "coordinates": "Z"},
                                         {"distance": ["P1", "P2"]}]}
    datum = read_project(write(tmp_path, data)).options["datum"]
    assert datum.method == "minimal"
    assert datum.holds == (("photo", ("P1",), ("omega", "phi", "kappa", "X", "Y", "Z")),
                           ("point", ("a",), ("Z",)), ("distance", ("P1", "P2"), ()))
    assert datum.as_dict()["hold"][1] == {"point": "a", "coordinates": "Z"}


def test_inner_constraints_on_selected_points(tmp_path):
    data = small_project()
    data["options"]["datum"] = {"inner": ["a", "b", "c"]}
    datum = read_project(write(tmp_path, data)).options["datum"]
    assert (datum.method, datum.points) == ("inner", ("a", "b", "c"))


def test_a_hold_on_an_unknown_id(tmp_path):
    data = small_project()
    data["options"]["datum"] = {"hold": [{"photo": "P1"}, {"point": "rock_9"}]}
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "options.datum.hold[1]", "unknown point id 'rock_9'")


def test_a_hold_of_a_bad_coordinate(tmp_path):
    data = small_project()
    data["options"]["datum"] = {"hold": [{"point": "a", "coordinates": "XW"}]}
    path, errors = errors_of(tmp_path, data)
    assert_one_error(path, errors, "options.datum.hold[0]", 'coordinates must be letters of "XYZ"')


def test_all_errors_are_reported_together(tmp_path):
    data = small_project()
    data["units"]["angle"] = "grad"
    data["photos"][0]["focal_length"] = -50
    data["photo_coordinates"][3]["sigma"] = -1
    data["control"][1]["points"] = ["a"]
    data["points"].append({"id": "e"})
    path, errors = errors_of(tmp_path, data)
    assert len(errors) == 5, errors
    message = str(ProjectError(path, errors))
    assert message.startswith(f"{path}: 5 errors")
    for expected in ("units", "photos[0] (id 'P1')", "photo_coordinates[3]", "control[1]", "points[4] (id 'e')"):
        assert expected in message


def test_validation_does_not_modify_the_data():
    data = small_project()
    before = copy.deepcopy(data)
    validate_project(data, "memory")
    assert data == before


# --- the model form --------------------------------------------------------

def test_a_valid_model(tmp_path):
    data = small_model()
    data["units"]["length"] = "cm"
    data["model_points"][0]["control"] = {"X": 1.0, "Y": 2.0, "Z": None, "sigma": 0.05}
    data["options"] = {"up": [0.0, 0.0, 1.0]}
    model = read_model(write(tmp_path, data))
    assert [c.kind for c in model.control] == ["control_point", "distance", "horizontal_plane"]
    assert model.sigma == pytest.approx(1e-5)
    assert model.model_points[2].xyz == pytest.approx((0.02, 0.04, 0.002))
    assert model.control[0].value == pytest.approx((0.01, 0.02, None))
    assert model.options["up"] == (0.0, 0.0, 1.0)


def test_model_without_sigma(tmp_path):
    data = small_model()
    del data["sigma"]
    path, errors = errors_of(tmp_path, data, read_model)
    assert_one_error(path, errors, "sigma", "missing field 'sigma'")


def test_model_point_with_a_bad_coordinate_does_not_cascade(tmp_path):
    data = small_model()
    data["model_points"][1]["x"] = "0.5"
    path, errors = errors_of(tmp_path, data, read_model)
    assert_one_error(path, errors, "model_points[1] (id 'b')", "field 'x' must be a number, got a string")


def test_model_unknown_id_in_control(tmp_path):
    data = small_model()
    data["control"][1]["points"] = ["a", "b", "q"]
    path, errors = errors_of(tmp_path, data, read_model)
    assert_one_error(path, errors, "control[1] (type 'horizontal_plane')", "unknown point id 'q'")


def test_model_duplicate_id_across_points_and_cameras(tmp_path):
    data = small_model()
    data["camera_stations"][0]["id"] = "a"
    data["control"][0]["points"] = ["a", "R"]
    path, errors = errors_of(tmp_path, data, read_model)
    assert_one_error(path, errors, "camera_stations[0] (id 'a')", "duplicate id 'a' (also model_points[0])")


def test_model_up_must_not_be_zero(tmp_path):
    data = small_model()
    data["options"] = {"up": [0, 0, 0]}
    path, errors = errors_of(tmp_path, data, read_model)
    assert_one_error(path, errors, "options", "'up' must not be the zero vector")


def test_model_camera_station_in_a_plane(tmp_path):
    data = small_model()
    data["control"][1]["points"] = ["a", "b", "L"]
    path, errors = errors_of(tmp_path, data, read_model)
    assert_one_error(path, errors, "control[1] (type 'horizontal_plane')", "'L' is a camera station")


def test_model_without_control(tmp_path):
    data = small_model()
    data["control"] = []
    path, errors = errors_of(tmp_path, data, read_model)
    assert_one_error(path, errors, "control", "no relative control")


# --- writing ---------------------------------------------------------------

def test_atomic_json_writes_completely_or_not_at_all(tmp_path):
    target = tmp_path / "out.json"
    write_json_atomic(target, {"a": 1.5})
    assert json.loads(target.read_text()) == {"a": 1.5}
    with pytest.raises(ValueError):
        write_json_atomic(target, {"a": float("nan")})
    assert json.loads(target.read_text()) == {"a": 1.5}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.json"]


def test_atomic_text_leaves_no_temporary_file(tmp_path):
    write_text_atomic(tmp_path / "sub" / "r.md", "# report\n")
    assert [p.name for p in (tmp_path / "sub").iterdir()] == ["r.md"]


def test_a_camera_station_of_known_height(tmp_path):
    data = small_project()
    data["control"].append({"type": "control_point", "points": ["P2"], "value": [None, None, 1.5], "sigma": 0.01})
    item = read_project(write(tmp_path, data)).control[-1]
    assert (item.kind, item.points, item.value, item.sigma) == ("control_point", ("P2",), (None, None, 1.5),
                                                                (0.01, 0.01, 0.01))
