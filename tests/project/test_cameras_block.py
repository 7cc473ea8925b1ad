"""The cameras block: the pixel convention, known distortion removed, clear errors."""
import json
from pathlib import Path
import re

import numpy as np
import pytest

from photolib.generated.cameras import brown_collinearity, opencv_collinearity
from photolib.project.cameras import expand_cameras, pixels_to_photo, undistort
from photolib.project.checks import Errors
from photolib.project.validate import validate_project

PITCH = 0.0039                              # mm per pixel, 6000 x 4000 pixels


def test_worked_conversion_of_docs():
    """docs/project-format.md: pixel (4000, 1000) of a 6000 x 4000 image at 3.9 um."""
    np.testing.assert_allclose(pixels_to_photo([4000.0, 1000.0], 6000, 4000, PITCH), [3.90195, 3.89805], atol=1e-12)
    # the centre of the first pixel is (0, 0): the image centre lies between pixels 2999 and 3000
    np.testing.assert_allclose(pixels_to_photo([2999.5, 1999.5], 6000, 4000, PITCH), [0.0, 0.0], atol=0)
    np.testing.assert_allclose(pixels_to_photo([0.0, 0.0], 6000, 4000, PITCH), [-2999.5 * PITCH, 1999.5 * PITCH])


def camera_rays(rng, n=40, f=24.0):
    """Ideal photo coordinates (pinhole, mm) of points in front of a camera at the identity attitude."""
    frame = np.column_stack([rng.uniform(-3, 3, (n, 2)), rng.uniform(-12, -8, n)])
    ideal = -f * frame[:, :2] / frame[:, 2:]
    return frame, ideal


def test_undistort_inverts_brown(rng):
    f, pp = 24.0, np.array([0.04, -0.02])
    brown = np.array([-2e-4, 3e-7, -1e-10, 2e-5, -1e-5])
    frame, ideal = camera_rays(rng, f=f)
    n = len(frame)
    F, _ = brown_collinearity(np.zeros((n, 6)), frame, np.zeros(2), np.r_[f, pp, brown], np.eye(3).ravel())
    measured = -F                                           # computed photo coordinates, distorted
    assert np.max(np.abs(measured - pp - ideal)) > 1e-3     # the distortion matters (> 1 um)
    corrected, converged = undistort(measured, f, pp, brown)
    assert converged.all()
    np.testing.assert_allclose(corrected, ideal + pp, atol=1e-12)


def project_file(photo_coordinates, camera):
    return {"photos": [{"id": "S1", "camera": "C1"}], "cameras": [camera],
            "photo_coordinates": [{"photo": "S1", "point": f"P{k}", "x": u, "y": v, "sigma": 0.5}
                                  for k, (u, v) in enumerate(photo_coordinates)]}


def test_opencv_camera_in_pixels_gives_ideal_photo_coordinates(rng):
    fx, cx, cy = 6150.0, 3010.2, 1995.1
    k1, k2, p1, p2, k3 = -0.12, 0.08, 4e-4, -3e-4, -0.01
    frame, _ = camera_rays(rng)
    n = len(frame)
    F, _ = opencv_collinearity(np.zeros((n, 6)), frame, np.zeros(2), [fx, fx, cx, cy, k1, k2, p1, p2, k3],
                               np.eye(3).ravel())
    camera = {"id": "C1", "model": "opencv", "unit": "px", "width": 6000, "height": 4000, "pixel_pitch": PITCH,
              "principal_distance": fx, "principal_point": [cx, cy],
              "distortion": {"k1": k1, "k2": k2, "p1": p1, "p2": p2, "k3": k3}}
    errors = Errors("test")
    out = expand_cameras(errors, project_file(-F, camera))
    assert not errors.count, errors.messages
    f = fx * PITCH
    x0, y0 = pixels_to_photo([cx, cy], 6000, 4000, PITCH)
    assert out["photos"] == [{"id": "S1", "focal_length": f, "principal_point": [x0, y0]}]
    xy = np.array([[o["x"], o["y"]] for o in out["photo_coordinates"]])
    # Eq. (26) of a pinhole camera: x = x0 - f U/W, y = y0 - f V/W
    np.testing.assert_allclose(xy, [x0, y0] - f * frame[:, :2] / frame[:, 2:], atol=1e-9)
    assert out["photo_coordinates"][0]["sigma"] == pytest.approx(0.5 * PITCH)
    # the distortion of this lens moves points by up to tens of pixels: removing it is not vacuous
    plain = expand_cameras(Errors("test"), project_file(-F, camera | {"distortion": {}}))
    moved = np.array([[o["x"], o["y"]] for o in plain["photo_coordinates"]]) - xy
    assert np.max(np.abs(moved)) > 10 * PITCH


BAD_CAMERAS = {
    "free and a sigma": ({"principal_distance": {"value": 24.0, "free": True, "sigma": 0.1}},
                         "must be a number, .*\"free\": true.* or"),
    "a negative sigma on k1": ({"model": "brown", "distortion": {"k1": {"value": 0.0, "sigma": -1e-5}}},
                               "field 'k1' sigma"),
    "free without a value": ({"principal_distance": {"free": True}}, "field 'principal_distance' value"),
    "unknown model": ({"model": "fisheye"}, "unknown model \"fisheye\""),
    "pinhole with distortion": ({"distortion": {"k1": 1e-4}}, "unknown field|has no distortion"),
    "pixels without a pitch": ({"unit": "px", "width": 6000, "height": 4000},
                               "exactly one of 'pixel_pitch'"),
    "non-square pixels": ({"unit": "px", "width": 6000, "height": 4000, "sensor_size": [23.4, 17.0]},
                          "non-square pixels"),
    "bad unit": ({"unit": "inch"}, "field 'unit' must be"),
}


@pytest.mark.parametrize("case", sorted(BAD_CAMERAS))
def test_bad_cameras_are_named(case):
    change, message = BAD_CAMERAS[case]
    camera = {"id": "C1", "principal_distance": 24.0} | change
    errors = Errors("test")
    expand_cameras(errors, project_file([(1.0, 2.0)], camera))
    text = "\n".join(errors.messages)
    assert errors.count and "cameras[0] (id 'C1')" in text, text
    assert any(re.search(message, m) for m in errors.messages), text


def test_photo_errors():
    errors = Errors("test")
    data = project_file([(1.0, 2.0)], {"id": "C1", "principal_distance": 24.0})
    data["photos"] = [{"id": "S1", "camera": "C2"}, {"id": "S2", "camera": "C1", "focal_length": 24.0}]
    expand_cameras(errors, data)
    text = "\n".join(errors.messages)
    assert "unknown camera \"C2\" (known: 'C1')" in text
    assert "give either 'camera' or 'focal_length'" in text
    errors = Errors("test")
    expand_cameras(errors, {"photos": [{"id": "S1", "camera": "C1"}]})
    assert "no 'cameras' section" in "\n".join(errors.messages)


def test_a_project_in_pixels_with_a_shared_distorted_camera_validates_to_the_mm_project():
    """examples/surface.json measured by one Brown camera in pixels: the same validated project."""
    original = json.loads((Path(__file__).resolve().parents[2] / "examples" / "surface.json").read_text())
    pitch, width, height, f, pp = 0.006, 6000, 4000, 35.0, np.array([0.1, -0.15])
    brown = np.array([-1e-4, 2e-8, 0.0, 1e-5, -2e-5])
    ideal = np.array([[o["x"], o["y"]] for o in original["photo_coordinates"]]) - pp
    n = len(ideal)
    F, _ = brown_collinearity(np.zeros((n, 6)), np.column_stack([ideal, np.full(n, -f)]), np.zeros(2),
                              np.r_[f, pp, brown], np.eye(3).ravel())
    distorted = -F
    assert np.max(np.abs(distorted - pp - ideal)) / pitch > 20       # tens of pixels of distortion
    pixels = np.column_stack([distorted[:, 0] / pitch + (width - 1) / 2, (height - 1) / 2 - distorted[:, 1] / pitch])
    data = json.loads(json.dumps(original))
    data["cameras"] = [{"id": "C1", "model": "brown", "unit": "px", "width": width, "height": height,
                        "sensor_size": [width * pitch, height * pitch], "principal_distance": f / pitch,
                        "principal_point": list(pp / [pitch, -pitch] + [(width - 1) / 2, (height - 1) / 2]),
                        "distortion": dict(zip(("k1", "k2", "k3", "p1", "p2"), brown.tolist()))}]
    for photo in data["photos"]:
        del photo["focal_length"], photo["principal_point"]
        photo["camera"] = "C1"
    for o, (u, v) in zip(data["photo_coordinates"], pixels):
        o["x"], o["y"], o["sigma"] = float(u), float(v), o["sigma"] / pitch
    in_mm, in_px = validate_project(original, "mm"), validate_project(data, "px")
    for a, b in zip(in_mm.photos, in_px.photos):
        assert b.focal_length == pytest.approx(a.focal_length, rel=1e-14)
        np.testing.assert_allclose(b.principal_point, a.principal_point, rtol=0, atol=1e-15)
    np.testing.assert_allclose([o.xy for o in in_px.photo_coordinates], [o.xy for o in in_mm.photo_coordinates],
                               rtol=0, atol=1e-14)                    # metres: 1e-11 mm
    np.testing.assert_allclose([o.sigma for o in in_px.photo_coordinates],
                               [o.sigma for o in in_mm.photo_coordinates], rtol=1e-12)


def test_the_documented_pixel_project_is_the_documented_mm_project():
    text = (Path(__file__).resolve().parents[2] / "docs" / "project-format.md").read_text()
    blocks = [json.loads(b.split("```", 1)[0]) for b in text.split("```json\n")[1:]
              if b.lstrip().startswith("{") and '"photolib-project"' in b[:80] and "..." not in b.split("```", 1)[0]]
    in_px = validate_project(next(b for b in blocks if "cameras" in b), "px")
    in_mm = validate_project(next(b for b in blocks if "cameras" not in b), "mm")
    assert [p.focal_length for p in in_px.photos] == pytest.approx([p.focal_length for p in in_mm.photos], rel=1e-8)
    # the pixels are printed to 0.001 px (6 nm) and the mm to 0.1 um
    np.testing.assert_allclose([o.xy for o in in_px.photo_coordinates], [o.xy for o in in_mm.photo_coordinates],
                               rtol=0, atol=6e-8)


def test_a_project_in_pixels_with_free_camera_parameters_is_self_calibrated():
    """The simulated convergent network as a project file in pixels, one shared Brown camera whose f, principal
    point and distortion are free: noise-free, the result's calibration section gives the true camera in mm."""
    from photolib.project.adjustment import adjust_project
    from photolib.report.bundle import bundle_report, bundle_result_dict
    from photolib.simulation.calibration import TRUE_CAMERA, calibration_project_dict
    from photolib.simultaneous.calibration import PARAMETERS

    data = calibration_project_dict(seed=1, sigma=0.0)
    assert data["cameras"][0]["unit"] == "px" and data["photo_coordinates"][0]["x"] > 100       # pixels
    mm = TRUE_CAMERA * 1e3 ** np.array([1, 1, 1, -2, -4, -6, -1, -1])   # metres of the photo -> mm
    project = validate_project(data, "px")
    assert project.cameras["C1"]["free"] == list(PARAMETERS)
    result, _ = adjust_project(project)
    out = bundle_result_dict(project, result)["calibration"]
    estimate = np.array([out["cameras"]["C1"][p]["value"] for p in PARAMETERS])
    np.testing.assert_allclose(estimate, mm, rtol=1e-5)         # the pixel coordinates are written to 1e-6 px
    assert out["units"]["k2"] == "mm^-4" and out["standard_deviations"] == "a priori"
    assert np.array(out["correlation"]).shape == (8, 8)
    assert all(out["cameras"]["C1"][p]["sigma"] > 0 for p in PARAMETERS)
    assert "Camera calibration" in bundle_report(project, result).to_text()
