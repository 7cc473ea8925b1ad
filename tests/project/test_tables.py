"""export csv: points.csv, points.ply, photos.csv, residuals.csv hold the result's numbers bit for bit."""
import csv
import json

import pytest

from photolib.cli import main

EXAMPLE = "examples/surface.json"


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    folder = tmp_path_factory.mktemp("tables")
    assert main(["adjust", EXAMPLE, "--out", str(folder / "result.json"), "-q"]) == 0
    assert main(["export", "csv", str(folder / "result.json"), str(folder / "tables")]) == 0
    return json.loads((folder / "result.json").read_text()), folder / "tables"


def rows(path):
    with open(path, newline="") as f:
        return list(csv.reader(f))


def test_points_csv_and_ply(exported):
    result, folder = exported
    table = rows(folder / "points.csv")
    assert table[0] == ["id", "X", "Y", "Z", "sX", "sY", "sZ"] and len(table) == len(result["points"]) + 1
    for row, p in zip(table[1:], result["points"]):
        assert row[0] == p["id"] and [float(v) for v in row[1:]] == [p["X"], p["Y"], p["Z"], *p["sigma"]]
    ply = (folder / "points.ply").read_text().splitlines()
    end = ply.index("end_header")
    assert ply[:2] == ["ply", "format ascii 1.0"] and f"element vertex {len(result['points'])}" in ply
    assert [line.split()[-1] for line in ply[3:end] if line.startswith("property")] == ["x", "y", "z", "sx", "sy", "sz"]
    vertices = [[float(v) for v in line.split()] for line in ply[end + 1:]]
    assert vertices == [[p["X"], p["Y"], p["Z"], *p["sigma"]] for p in result["points"]]


def test_photos_and_residuals_csv(exported):
    result, folder = exported
    table = rows(folder / "photos.csv")
    names = ["omega", "phi", "kappa", "X", "Y", "Z"]
    assert table[0] == ["id", *names, *(f"s{n}" for n in names)]
    for row, p in zip(table[1:], result["photos"]):
        assert row[0] == p["id"]
        assert [float(v) for v in row[1:]] == [p["exterior"][n] for n in names] + [p["sigma"][n] for n in names]
    table = rows(folder / "residuals.csv")
    assert table[0] == ["photo", "point", "vx", "vy", "rx", "ry", "wx", "wy"]
    assert len(table) == len(result["photo_coordinates"]) + 1
    for row, r in zip(table[1:], result["photo_coordinates"]):
        assert row[:2] == [r["photo"], r["point"]]
        assert [float(v) for v in row[2:]] == [r["vx"], r["vy"], *r["redundancy_number"], *r["w"]]


def test_a_project_is_not_a_result(tmp_path, capsys):
    assert main(["export", "csv", EXAMPLE, str(tmp_path / "t")]) == 2
    assert "expected the photolib-result of a bundle adjustment" in capsys.readouterr().err
    assert not (tmp_path / "t").exists()
