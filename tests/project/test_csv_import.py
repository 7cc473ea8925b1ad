"""import csv: measurements (photo, point, x, y, unit, sigma) and a camera block as a project."""
import csv
import json

import numpy as np
import pytest

from photolib.cli import main
from photolib.project.cameras import pixels_to_photo
from photolib.project.csv_import import CsvFileError, project_from_csv
from photolib.project.files import read_project

EXAMPLE = "examples/surface.json"
WIDTH, HEIGHT, PITCH = 7000, 5000, 0.005        # a camera in mm that also gives its pixels


def write_csv(path, header, rows):
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(header)
        writer.writerows(rows)


def cameras_of_example(example):
    return {"units": example["units"],
            "cameras": [{"id": "C1", "principal_distance": 35.0, "principal_point": [0.1, -0.15],
                         "pixel_pitch": PITCH, "width": WIDTH, "height": HEIGHT}],
            "control": example["control"], "options": example["options"]}


def test_the_example_as_csv_gives_the_same_project_and_adjustment(tmp_path):
    """The measurements of examples/surface.json as CSV, every third row in pixels (u right, v down)."""
    example = json.loads(open(EXAMPLE).read())
    rows = []
    for k, pc in enumerate(example["photo_coordinates"]):
        if k % 3:
            rows.append([pc["photo"], pc["point"], repr(pc["x"]), repr(pc["y"]), "mm", repr(pc["sigma"])])
        else:   # the inverse of the pixel convention: x = (u - (w - 1)/2) pitch, y = -(v - (h - 1)/2) pitch
            u, v = pc["x"] / PITCH + (WIDTH - 1) / 2, -pc["y"] / PITCH + (HEIGHT - 1) / 2
            rows.append([pc["photo"], pc["point"], repr(u), repr(v), "px", repr(pc["sigma"] / PITCH)])
    write_csv(tmp_path / "m.csv", ["Photo", "Point", "X", "Y", "unit", "sigma"], rows)
    (tmp_path / "cameras.json").write_text(json.dumps(cameras_of_example(example)))
    out = tmp_path / "project.json"
    assert main(["import", "csv", str(tmp_path / "m.csv"), "--cameras", str(tmp_path / "cameras.json"),
                 "--out", str(out)]) == 0
    imported, original = read_project(out), read_project(EXAMPLE)
    assert [p.id for p in imported.photos] == [p.id for p in original.photos]
    for a, b in zip(imported.photos, original.photos):
        assert abs(a.focal_length - b.focal_length) < 1e-15
        np.testing.assert_allclose(a.principal_point, b.principal_point, atol=1e-15)
    xy = np.array([m.xy for m in imported.photo_coordinates])
    np.testing.assert_allclose(xy, [m.xy for m in original.photo_coordinates], atol=1e-15)   # metres
    np.testing.assert_allclose([m.sigma for m in imported.photo_coordinates],
                               [m.sigma for m in original.photo_coordinates], rtol=1e-12)
    for path in (out, EXAMPLE):
        assert main(["adjust", str(path), "--out", str(tmp_path / f"r_{path == out}.json"), "-q"]) == 0
    a, b = (json.loads((tmp_path / f"r_{k}.json").read_text()) for k in (True, False))
    xyz = {q["id"]: [q["X"], q["Y"], q["Z"]] for q in b["points"]}
    assert sorted(xyz) == sorted(p["id"] for p in a["points"])
    for p in a["points"]:
        np.testing.assert_allclose([p["X"], p["Y"], p["Z"]], xyz[p["id"]], atol=1e-9)


def test_pixels_on_a_pixel_camera_stay_pixels_and_sigma_defaults_to_one_pixel(tmp_path):
    write_csv(tmp_path / "m.csv", ["photo", "point", "x", "y"], [["S1", "a", "10.5", "20.25"]])
    camera = {"id": "C1", "model": "opencv", "unit": "px", "width": 4000, "height": 3000, "pixel_pitch": 0.004,
              "principal_distance": 3000.0}
    data = project_from_csv(tmp_path / "m.csv", {"cameras": [camera]})
    assert data["photo_coordinates"] == [{"photo": "S1", "point": "a", "x": 10.5, "y": 20.25, "sigma": 1.0}]
    assert data["photos"] == [{"id": "S1", "camera": "C1"}] and data["points"] == [{"id": "a"}]
    # a row in mm on that pixel camera is converted back to pixels exactly
    x, y = pixels_to_photo([10.5, 20.25], 4000, 3000, 0.004)
    write_csv(tmp_path / "mm.csv", ["photo", "point", "x", "y", "unit", "sigma"],
              [["S1", "a", repr(float(x)), repr(float(y)), "mm", "0.004"]])
    pc = project_from_csv(tmp_path / "mm.csv", {"cameras": [camera]})["photo_coordinates"][0]
    assert abs(pc["x"] - 10.5) < 1e-9 and abs(pc["y"] - 20.25) < 1e-9 and abs(pc["sigma"] - 1.0) < 1e-12


@pytest.mark.parametrize("header, row, cameras, message", [
    (["photo", "point", "x"], ["S1", "a", "1"], None, "line 1: missing column 'y'"),
    (["photo", "point", "x", "y", "colour"], ["S1", "a", "1", "2", "red"], None, "line 1: unknown column 'colour'"),
    (["photo", "point", "x", "y"], ["S1", "a", "1", "two"], None, "line 2: y: 'two' is not a finite number"),
    (["photo", "point", "x", "y", "unit"], ["S1", "a", "1", "2", "inch"], None, "line 2: unit 'inch'"),
    (["photo", "point", "x", "y", "unit"], ["S1", "a", "1", "2", "mm"], None, "line 2: no sigma for a row in mm"),
    (["photo", "point", "x", "y"], ["S1", "a", "1", "2"], 2, "line 2: photo 'S1' is not in the 'photos'"),
])
def test_bad_measurements_exit_2_naming_the_line(tmp_path, capsys, header, row, cameras, message):
    write_csv(tmp_path / "m.csv", header, [row])
    blocks = [{"id": f"C{k}", "principal_distance": 35.0} for k in range(cameras or 1)]
    (tmp_path / "c.json").write_text(json.dumps({"cameras": blocks}))
    assert main(["import", "csv", str(tmp_path / "m.csv"), "--cameras", str(tmp_path / "c.json"),
                 "--out", str(tmp_path / "p.json")]) == 2
    err = capsys.readouterr().err
    assert "m.csv" in err and message in err, err
    assert not (tmp_path / "p.json").exists()


def test_a_pixel_row_on_a_camera_without_pixels_is_refused(tmp_path):
    write_csv(tmp_path / "m.csv", ["photo", "point", "x", "y", "unit"], [["S1", "a", "1", "2", "px"]])
    with pytest.raises(CsvFileError, match="converting needs its pixel_pitch"):
        project_from_csv(tmp_path / "m.csv", {"cameras": [{"id": "C1", "principal_distance": 35.0}]})
