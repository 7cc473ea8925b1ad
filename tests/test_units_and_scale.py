"""Any units and any size (issue 8, section 3): rank and conflict decisions are unit-free.

examples/surface.json is adjusted as written, scaled in object space by a
factor, relabelled in other length units and with tiny photo-coordinate
sigmas: the same s0 and redundancy, coordinates scaled accordingly.  A true
conflict is still reported and names its items (and only those); X, Y held
exactly on a point of a plane and a full control point seen on one photo
(the documented case) converge.
"""
import copy
import re
from functools import lru_cache

import numpy as np
import pytest

from photolib.project import convert
from photolib.project import files
from photolib.project import format as project_format
from photolib.project import validate
from photolib.leastsquares.errors import ConstraintConflictError
from photolib.model.rotation import rotation_opk

EXAMPLE = files.load_json("examples/surface.json")
LENGTH_KINDS = ("distance", "sphere", "circle", "control_point")   # the kinds whose value is a length


def _scale(value, factor):
    if isinstance(value, list):
        return [None if v is None else v * factor for v in value]
    if isinstance(value, dict):
        return {k: None if v is None else v * factor for k, v in value.items()}
    return None if value is None else value * factor


def scaled(data, factor):
    """The project with its object space scaled by ``factor``: every object-space length (control
    values and their sigmas, approximations, camera stations); photo coordinates and focal
    lengths are photo lengths and stay, angles stay."""
    data = copy.deepcopy(data)
    for item in data["control"]:
        if item["type"] in LENGTH_KINDS:
            for key in ("value", "sigma"):
                if key in item:
                    item[key] = _scale(item[key], factor)
    for point in data["points"]:
        if "approximate" in point:
            point["approximate"] = _scale(point["approximate"], factor)
        if "control" in point:
            point["control"] = {k: _scale(v, factor) for k, v in point["control"].items()}
    for photo in data["photos"]:
        if "exterior" in photo:
            photo["exterior"].update({k: photo["exterior"][k] * factor for k in "XYZ"})
    return data


def adjust(data):
    project = validate.validate_project(data, source="test")
    bundle = convert.to_bundle(project)
    return bundle.adjust(datum=convert.bundle_datum(project.options["datum"]), max_iterations=20,
                         tolerance=project.options["tolerance"], statistics=False)


@lru_cache(maxsize=None)
def reference():
    return adjust(copy.deepcopy(EXAMPLE))


def assert_same_network(result, factor, sigma_factor=1.0):
    """Same s0 (times the sigma factor), redundancy and coordinates (over the scale factor)."""
    ref = reference()
    assert result.redundancy == ref.redundancy
    assert result.sigma0 * sigma_factor == pytest.approx(ref.sigma0, rel=1e-9)
    points = np.array([result.points[q] for q in ref.points]) / factor
    expected = np.array(list(ref.points.values()))
    size = np.sqrt(np.mean(np.sum((expected - expected.mean(axis=0)) ** 2, axis=1)))
    assert np.max(np.abs(points - expected)) <= 1e-9 * size


@pytest.mark.parametrize("factor", [1e-3, 1e-2, 0.03, 0.1, 10.0, 1e2, 1e3])
def test_a_scaled_network_gives_the_same_s0_and_scaled_coordinates(factor):
    result = adjust(scaled(EXAMPLE, factor))
    assert_same_network(result, factor)
    # the condition tested against CONDITION_LIMIT is unit-free: the same at every size up to the basis that
    # the inner constraints choose in the free space (round-off decides it: within a factor 3 here); the
    # old estimate went from 5e5 to 3e13 over 10 to 0.03
    ratio = result.iteration.solution.condition / reference().iteration.solution.condition
    assert 1 / 3 < ratio < 3


@pytest.mark.parametrize("factor", [1e-2, 1e2])
def test_the_dense_reference_solver_is_unit_free_too(factor):
    project = validate.validate_project(scaled(EXAMPLE, factor), source="test")
    result = convert.to_bundle(project).adjust(tolerance=1e-8, dense=True, statistics=False)
    assert_same_network(result, factor)


@pytest.mark.parametrize("unit", ["mm", "cm", "km", "um", "ft", "in"])
def test_a_network_relabelled_in_other_units_is_the_same_network(unit):
    data = copy.deepcopy(EXAMPLE)
    data["units"]["length"] = unit
    assert_same_network(adjust(data), project_format.LENGTH_UNITS[unit])


@pytest.mark.parametrize("sigma", [2e-5, 1e-5])
def test_tiny_photo_coordinate_sigma_is_no_false_conflict(sigma):
    data = copy.deepcopy(EXAMPLE)
    for observation in data["photo_coordinates"]:
        observation["sigma"] = sigma
    result = adjust(data)
    assert result.converged and result.redundancy == reference().redundancy


@pytest.mark.parametrize("factor", [4e-3, 1e-4, 1e-6])
def test_a_uniform_change_of_the_sigmas_scales_s0_only(factor):
    data = copy.deepcopy(EXAMPLE)
    for observation in data["photo_coordinates"]:
        observation["sigma"] *= factor
    for item in data["control"]:
        if "sigma" in item:
            item["sigma"] = _scale(item["sigma"], factor)
    assert_same_network(adjust(data), 1.0, sigma_factor=factor)


def _conflict_message(data):
    with pytest.raises(ConstraintConflictError) as info:
        adjust(data)
    message = str(info.value)
    smallest = re.search(r"(smallest singular value|condition) ([0-9.e+-]+)", message)
    assert smallest, message
    # the number reported agrees with the decision: a dependency, not a value of order one
    value = float(smallest.group(2))
    assert value < 1e-6 if smallest.group(1).startswith("smallest") else value > 1e12
    return message


@pytest.mark.parametrize("factor", [1.0, 0.03])
def test_contradicting_exact_distances_are_a_conflict_naming_both_and_only_them(factor):
    data = scaled(EXAMPLE, factor)
    data["control"] += [{"type": "distance", "points": ["rock_1", "boom_2"], "value": 2.0 * factor, "name": "tape A"},
                        {"type": "distance", "points": ["rock_1", "boom_2"], "value": 2.1 * factor, "name": "tape B"}]
    message = _conflict_message(data)
    assert "'tape A', 'tape B'" in message
    for other in ("rock face", "antenna boom", "rock face angle"):   # in the same group, not in the conflict
        assert repr(other) not in message


def test_contradicting_exact_camera_distances_are_a_conflict_naming_both():
    data = copy.deepcopy(EXAMPLE)
    data["control"] += [{"type": "distance", "points": ["P1", "P3"], "value": 2.0, "name": "base A"},
                        {"type": "distance", "points": ["P1", "P3"], "value": 2.1, "name": "base B"}]
    message = _conflict_message(data)
    assert "'base A', 'base B'" in message and "base P1-P2" not in message


def test_a_conflict_of_constraints_on_photos_and_points_names_all_three():
    """A camera station and a point held exactly, and an exact distance between them: the distance's row
    is a combination of the holds' rows, one of them local to the point's group (eliminated first)."""
    station, point = reference().photos["P1"][3:], reference().points["rock_3"]
    data = copy.deepcopy(EXAMPLE)
    data["control"] += [
        {"type": "control_point", "points": ["P1"], "value": list(station), "name": "station P1"},
        {"type": "control_point", "points": ["rock_3"], "value": list(point), "name": "survey rock_3"},
        {"type": "distance", "points": ["P1", "rock_3"], "value": float(np.linalg.norm(station - point)) + 0.01,
         "name": "tape P1"}]
    message = _conflict_message(data)
    assert "'station P1', 'survey rock_3', 'tape P1'" in message


@pytest.mark.parametrize("factor", [1.0, 0.03])
def test_x_y_held_exactly_on_a_point_of_a_plane_converges(factor):
    slab = reference().points["slab_1"] * factor
    data = scaled(EXAMPLE, factor)
    data["control"].append({"type": "control_point", "points": ["slab_1"], "value": [slab[0], slab[1], None],
                            "name": "slab XY"})
    result = adjust(data)
    assert result.redundancy == reference().redundancy
    assert result.sigma0 == pytest.approx(reference().sigma0, rel=1e-9)
    np.testing.assert_allclose(result.points["slab_1"][:2], slab[:2], rtol=0, atol=1e-12 * factor)


def _photo_coordinates(photo, X):
    """(x, y) of object point X on a photo of the reference adjustment (file units)."""
    exterior = reference().photos[photo["id"]]
    u = rotation_opk(*exterior[:3]) @ (X - exterior[3:])
    f, (x0, y0) = photo["focal_length"], photo["principal_point"]
    return x0 - f * u[0] / u[2], y0 - f * u[1] / u[2]


@pytest.mark.parametrize("factor, sigma, shift", [(1.0, None, 0.0), (0.01, None, 0.0), (1.0, 0.01, 0.0),
                                                  (1.0, None, 0.5)])
def test_a_full_control_point_seen_on_one_photo_works(factor, sigma, shift):
    """docs/project-format.md: 'one [photo] is enough for a point whose three coordinates are all known'."""
    X = reference().points["rock_3"] + np.array([0.3, -0.2, 0.1])
    x, y = _photo_coordinates(EXAMPLE["photos"][0], X)
    known = (X + shift) * factor              # shift: the known value away from the approximations' frame
    data = scaled(EXAMPLE, factor)
    control = {"X": known[0], "Y": known[1], "Z": known[2]}
    if sigma is not None:
        control["sigma"] = sigma * factor
    data["points"].append({"id": "survey", "control": control})
    data["photo_coordinates"].append({"photo": "P1", "point": "survey", "x": x, "y": y, "sigma": 0.005})
    result = adjust(data)
    # its ray fixes two translations that were free: nothing else changes
    assert result.redundancy == reference().redundancy
    assert result.sigma0 == pytest.approx(reference().sigma0, rel=1e-9)
    np.testing.assert_allclose(result.points["survey"], known, rtol=0, atol=1e-9 * factor)


def test_the_sensitivity_of_a_condition_to_its_observations_is_judged_unit_free():
    """A Q A^T of a control point with tiny sigmas (det 1e-330) is regular; dF/dl = 0 is still caught."""
    from photolib.leastsquares import layout as adjust_layout
    from photolib.leastsquares import terms
    from photolib.leastsquares.terms import _insensitive
    params = terms.Parameters(np.zeros((0, 6)), np.array([[1.0, 2.0, 3.0]]), np.zeros((0, 4)), [], ["q"])
    term = terms.Term("point_coordinates", [terms.Unknown("point", [0]), terms.Observed([[1.0, 2.0, 3.0]], 1e-110)],
                    ["tiny sigma"], "control point")
    layout = adjust_layout.Layout(params, [term])
    lin = terms.linearize(params, layout, terms.zero_residuals(layout.terms))
    assert np.isfinite(lin.terms[0].W).all()
    AQA = np.array([[[1e-30, 0.0], [0.0, 0.0]], [[2.0, 2.0], [2.0, 2.0]], [[1e-200, 0.0], [0.0, 1e-200]]])
    assert list(_insensitive(AQA)) == [True, True, False]


# ---------------------------------------------------------------------------- the sequential system

MODEL = files.load_json("examples/model_surface.json")


@lru_cache(maxsize=None)
def _orient(factor=1.0, unit="m"):
    from photolib.commands.orient import orient
    data = copy.deepcopy(MODEL)
    data["units"]["length"] = unit
    for item in data["control"]:                  # object-space lengths; the model coordinates stay
        if item["type"] in LENGTH_KINDS:
            for key in ("value", "sigma"):
                if key in item:
                    item[key] = _scale(item[key], factor)
    return orient(validate.validate_model(data, source="test"))


@pytest.mark.parametrize("factor, unit", [(1e-3, "m"), (0.03, "m"), (1e3, "m"), (1.0, "mm"), (1.0, "km"),
                                          (1.0, "um")])
def test_the_absolute_orientation_of_a_scaled_model_is_the_same(factor, unit):
    """Eq. (1) with all its relative control: the same s0, redundancy and status; the scale s scaled
    with the object space (a unit relabels the model coordinates too: s stays)."""
    ref, result = _orient(), _orient(factor, unit)
    assert result.redundancy == ref.redundancy and result.status == ref.status
    assert result.sigma0 == pytest.approx(ref.sigma0, rel=1e-9)
    assert result.parameters["s"] == pytest.approx(ref.parameters["s"] * factor, rel=1e-9)


def _model_scaled_with_its_sigma(sigma):
    """examples/model_surface.json with every length -- model and object coordinates, control values
    and all sigmas -- scaled so that the model sigma becomes ``sigma``: the same network in other units."""
    data = copy.deepcopy(MODEL)
    factor = sigma / data["sigma"]
    data["sigma"] = sigma
    for point in data["model_points"] + data["camera_stations"]:
        point.update({k: point[k] * factor for k in "xyz"})
    for item in data["control"]:                  # (the file's control has no sigmas of its own)
        if item["type"] in LENGTH_KINDS and "value" in item:
            item["value"] = _scale(item["value"], factor)
    return data, factor


@pytest.mark.parametrize("sigma", [1e-11, 1e-9, 1e-6, 1e-3, 1.0, 1e3])
def test_the_absolute_orientation_works_for_every_model_sigma_scaled_with_its_data(sigma):
    """Model sigmas 1e-11 .. 1e3 (the valid range is 1e-12 .. 1e12): the same s0, redundancy and scale s.
    The parameters' normal diagonals differ by factor^2 between s, the angles and the translations:
    the old absolute dead-column test (1e-14 of the largest) called s and the angles undetermined."""
    from photolib.commands.orient import orient
    data, factor = _model_scaled_with_its_sigma(sigma)
    ref, result = _orient(), orient(validate.validate_model(data, source="test"))
    assert result.redundancy == ref.redundancy and result.status == ref.status
    assert result.sigma0 == pytest.approx(ref.sigma0, rel=1e-9)
    assert result.parameters["s"] == pytest.approx(ref.parameters["s"], rel=1e-9)


def test_a_model_sigma_larger_than_a_line_says_so_naming_the_line():
    from photolib.commands.orient import orient
    from photolib.model.control import ControlError
    data = copy.deepcopy(MODEL)
    data["sigma"] = 1.0                 # larger than the gnomon: its points cannot define its direction
    with pytest.raises(ControlError, match=r"'gnomon'.*spread less than 3 standard deviations"):
        orient(validate.validate_model(data, source="test"))


@lru_cache(maxsize=None)
def _adjust_with_photo_sigma(sigma):
    data = copy.deepcopy(EXAMPLE)
    for observation in data["photo_coordinates"]:
        observation["sigma"] = sigma
    result = adjust(data)
    assert result.converged, sigma
    return result


@pytest.mark.parametrize("sigma", [5e-6, 2e-6, 1e-6])
def test_a_photo_sigma_far_below_the_noise_converges_with_the_right_s0_trend(sigma):
    """sigma0 about 1000 to 5000: the noise is far larger than the stated sigma (hostile but legal).
    The approach's shapes, refitted, left their points off them: the exact shape conditions then felt
    the scale in proportion to their misclosure, and with the photo coordinates far stiffer than the
    observed distances the first solve shrank the network (corrections shrinking by 0.65 per
    iteration, then 'not determined').  Now it converges in a few iterations, and as the photo
    coordinates dominate, s0 * sigma tends to their rms misfit and the estimates to a limit."""
    result, coarse = _adjust_with_photo_sigma(sigma), _adjust_with_photo_sigma(2e-5)
    assert result.redundancy == reference().redundancy
    assert len(result.iteration.history) <= 8
    assert result.approach["ran"] and result.approach["error"] is None
    # the control weighs less and less against the photo coordinates: their rms misfit s0 * sigma
    # decreases towards its limit (4.867602e-3 mm), and the estimates move by about 1e-7 m
    assert result.sigma0 * sigma == pytest.approx(coarse.sigma0 * 2e-5, rel=1e-5)
    assert result.sigma0 * sigma < coarse.sigma0 * 2e-5
    points = np.array([result.points[q] for q in coarse.points])
    expected = np.array([coarse.points[q] for q in coarse.points])
    assert np.max(np.abs(points - expected)) < 1e-6
