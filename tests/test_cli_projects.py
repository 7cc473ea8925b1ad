"""The command line on project files: simulate -> adjust / orient, outputs, exit codes.

The round trips check that a scene written by ``simulate`` and adjusted by
``adjust`` (or ``orient``) gives the same numbers as calling the systems
directly on the simulated mission (or stereo model) in memory.
"""
import hashlib
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from photolib.cli import main
from photolib.commands import simulate as simulate_command
from photolib.project.files import read_model, read_project

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"


def digest(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def simulate(tmp_path, scene, seed=0):
    path = tmp_path / f"{scene}.json"
    assert main(["simulate", scene, "--out", str(path), "--seed", str(seed)]) == 0
    return path


@pytest.fixture(scope="module")
def surface(tmp_path_factory):
    """The 'surface' scene adjusted once with every output: (project file, outputs folder, stdout)."""
    folder = tmp_path_factory.mktemp("surface")
    project = folder / "surface.json"
    assert main(["simulate", "surface", "--out", str(project)]) == 0
    before = digest(project)
    code = main(["adjust", str(project), "--report", str(folder / "report.md"), "--out",
                 str(folder / "result.json"), "--figures", str(folder / "figures"), "--quiet"])
    assert code == 0
    assert digest(project) == before            # the input file is never modified
    return project, folder


# --- simulate ----------------------------------------------------------------

def test_simulate_list(capsys):
    assert main(["simulate", "--list"]) == 0
    out = capsys.readouterr().out
    for name in ("surface", "surface_blunder", "model_surface", "model_one_vertical_plane"):
        assert name in out


def test_simulate_unknown_scene_is_exit_code_2(tmp_path, capsys):
    assert main(["simulate", "moon_base", "--out", str(tmp_path / "x.json")]) == 2
    assert "unknown scene 'moon_base'" in capsys.readouterr().err
    assert not (tmp_path / "x.json").exists()


def test_simulate_is_reproducible(tmp_path):
    for folder in "abc":
        (tmp_path / folder).mkdir()
    a = simulate(tmp_path / "a", "surface_planes", seed=3)
    b = simulate(tmp_path / "b", "surface_planes", seed=3)
    c = simulate(tmp_path / "c", "surface_planes", seed=4)
    assert a.read_bytes() == b.read_bytes()
    assert a.read_bytes() != c.read_bytes()


# --- adjust: the round trip ----------------------------------------------------

def test_adjust_round_trip_reproduces_the_bundle_in_memory(surface):
    """simulate -> file -> adjust gives the numbers of Bundle.from_mission(...).adjust()."""
    from photolib.simultaneous.bundle import Bundle
    project, folder = surface
    result = json.loads((folder / "result.json").read_text())
    mission, control = simulate_command.bundle_mission("surface", 0)
    bundle = Bundle.from_mission(mission, control=control)      # initial values the paper's way, in memory
    memory = bundle.adjust(datum="inner", max_iterations=20, tolerance=1e-8)

    assert result["converged"] and result["iterations"] == memory.iterations
    assert result["statistics"]["redundancy"] == memory.redundancy
    assert result["statistics"]["sigma0"] == pytest.approx(memory.sigma0, rel=1e-9)
    assert [p["id"] for p in result["points"]] == list(memory.points)
    file_points = np.array([[p["X"], p["Y"], p["Z"]] for p in result["points"]])
    np.testing.assert_allclose(file_points, np.array(list(memory.points.values())), rtol=0, atol=1e-9)
    deg = math.pi / 180.0
    for photo in result["photos"]:
        e = photo["exterior"]
        file_exterior = [e["omega"] * deg, e["phi"] * deg, e["kappa"] * deg, e["X"], e["Y"], e["Z"]]
        np.testing.assert_allclose(file_exterior, memory.photos[photo["id"]], rtol=0, atol=1e-9)
    sigma = np.sqrt(np.diagonal(memory.point_covariances(), axis1=1, axis2=2))
    np.testing.assert_allclose([p["sigma"] for p in result["points"]], sigma, rtol=1e-6)
    flagged = [(f["label"], f["component"]) for f in result["flagged"]]
    assert flagged == [(label, component) for _, label, component, _ in memory.statistics.flagged()]


def test_adjust_outputs_keep_the_ids_of_the_input(surface):
    project, folder = surface
    source = read_project(project)
    result = json.loads((folder / "result.json").read_text())
    assert result["format"] == "photolib-result" and result["units"] == source.units.as_dict()
    assert [p["id"] for p in result["photos"]] == source.photo_ids()
    assert [p["id"] for p in result["points"]] == source.point_ids()
    pairs = {(o["photo"], o["point"]) for o in result["photo_coordinates"]}
    assert pairs == {(o.photo, o.point) for o in source.photo_coordinates}
    names = {c.name for c in source.control}
    assert {c["name"] for c in result["control"]} <= names
    assert result["datum"]["defect"] + len(result["datum"]["free"]) > 0


def test_adjust_report_has_every_section(surface):
    _, folder = surface
    report = (folder / "report.md").read_text()
    for heading in ("## Datum: what the relative control determines", "## Iterations",
                    "## Redundancy and the variance factor", "## Relative control after the adjustment",
                    "## Largest residuals and data snooping", "## Exterior orientation of the photos",
                    "## Object points"):
        assert heading in report
    assert "| rotation about Z | free |" in report       # no control fixes the azimuth in this scene
    assert "| scale | fixed |" in report
    assert "test of s0 = 1" in report


def test_adjust_writes_the_figures(surface):
    _, folder = surface
    names = sorted(p.name for p in (folder / "figures").iterdir())
    assert names == ["photo_residuals.png", "plan.png", "residuals.png"]
    assert all((folder / "figures" / n).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for n in names)


def test_the_residual_figures_show_every_photo_coordinate_and_split_many_photos(monkeypatch):
    """Each photo's panel holds all its photo coordinates with their residuals; > 12 photos: several files."""
    from photolib import api
    from photolib.report import figures
    project = api.read_project(ROOT / "examples" / "surface.json")
    result = api.adjust(project).result
    by_photo = figures._residuals_by_photo(project, result)
    assert sorted(by_photo) == sorted(p.id for p in project.photos)
    assert sum(len(xy) for xy, _ in by_photo.values()) == len(project.photo_coordinates)
    first = [o for o in project.photo_coordinates if o.photo == "P1"]
    assert np.allclose(by_photo["P1"][0], [o.xy for o in first])
    monkeypatch.setattr(figures, "PHOTOS_PER_FIGURE", 4)
    assert sorted(figures.photo_residual_figures(project, result)) == ["photo_residuals_1.png",
                                                                       "photo_residuals_2.png"]
    assert [figures._round_scale(v) for v in (0.0013, 0.0042, 0.0077, 0.3)] == [0.001, 0.005, 0.01, 0.2]


def test_adjust_prints_the_report_and_progress(tmp_path, capsys):
    project = simulate(tmp_path, "surface_planes")
    capsys.readouterr()
    assert main(["adjust", str(project)]) == 0
    captured = capsys.readouterr()
    assert captured.out.startswith(f"Bundle adjustment of {project}")
    assert "variance factor" in captured.out
    assert f"adjusting {project}" in captured.err and "converged in" in captured.err


def test_a_planted_blunder_is_flagged(tmp_path):
    project = simulate(tmp_path, "surface_blunder")
    out = tmp_path / "result.json"
    assert main(["adjust", str(project), "--out", str(out), "--quiet"]) == 0
    mission, _ = simulate_command.bundle_mission("surface_blunder", 0)
    index, dx, dy = mission.blunders[0]
    photo, point = mission.photo_ids[mission.photo_index[index]], mission.point_ids[mission.point_index[index]]
    worst = json.loads(out.read_text())["flagged"][0]
    assert worst["label"] == f"{point} on {photo}"
    assert worst["component"] == ("x" if abs(dx) > abs(dy) else "y")


# --- orient: the round trip ------------------------------------------------------

ORIENT_SCENE = "model_horizontal_angle_side_along_Y_apex_origin"


def test_orient_round_trip_reproduces_absolute_orientation_in_memory(tmp_path):
    from photolib.sequential.absolute_orientation import absolute_orientation
    model_file = simulate(tmp_path, ORIENT_SCENE)
    before = digest(model_file)
    out = tmp_path / "result.json"
    assert main(["orient", str(model_file), "--out", str(out), "--report", str(tmp_path / "r.md"), "--quiet"]) == 0
    assert digest(model_file) == before
    _, stereo = simulate_command.model_project(ORIENT_SCENE, 0)
    memory = absolute_orientation(stereo, stereo.items)
    result = json.loads(out.read_text())
    deg = math.pi / 180.0
    for name, entry in result["parameters"].items():
        factor = deg if name in ("omega", "phi", "kappa") else 1.0
        assert entry["value"] * factor == pytest.approx(memory.parameters[name], rel=1e-9, abs=1e-12)
        assert entry["status"] == memory.status[name]
    assert result["determinability"]["rank"] == memory.determinability.rank
    model = read_model(model_file)
    assert [p["id"] for p in result["points"]] == model.ids()
    report = (tmp_path / "r.md").read_text()
    assert "## What the relative control determines" in report and "## Redundancy and the variance factor" in report


# --- exit codes, failures, no partial outputs -----------------------------------

def test_an_invalid_project_is_exit_code_2_and_writes_nothing(tmp_path, capsys):
    project = simulate(tmp_path, "surface_planes")
    data = json.loads(project.read_text())
    data["photo_coordinates"][17]["point"] = "rock_99"
    data["units"]["angle"] = "grad"
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    before = digest(bad)
    capsys.readouterr()
    code = main(["adjust", str(bad), "--out", str(tmp_path / "o.json"), "--report", str(tmp_path / "r.md")])
    err = capsys.readouterr().err
    assert code == 2
    assert f"{bad}: 2 errors" in err
    photo = data["photo_coordinates"][17]["photo"]
    assert f"{bad}: photo_coordinates[17] (photo '{photo}', point 'rock_99'): unknown point id 'rock_99'" in err
    assert 'unknown angle unit "grad"' in err
    assert not (tmp_path / "o.json").exists() and not (tmp_path / "r.md").exists()
    assert digest(bad) == before


def test_a_failed_computation_is_exit_code_1_and_writes_nothing(tmp_path, capsys):
    project = simulate(tmp_path, "surface_planes")
    data = json.loads(project.read_text())
    data["options"]["max_iterations"] = 1                 # cannot converge in one iteration
    data["options"]["tolerance"] = 1e-15
    failing = tmp_path / "failing.json"
    failing.write_text(json.dumps(data))
    old = tmp_path / "result.json"
    old.write_text("previous result\n")
    capsys.readouterr()
    code = main(["adjust", str(failing), "--out", str(old), "--report", str(tmp_path / "r.md"),
                 "--figures", str(tmp_path / "figs")])
    err = capsys.readouterr().err
    assert code == 1
    assert f"{failing}: the adjustment failed" in err and "Traceback" not in err
    assert old.read_text() == "previous result\n"          # an earlier output is left as it was
    assert not (tmp_path / "r.md").exists() and not (tmp_path / "figs").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["failing.json", "result.json", "surface_planes.json"]


def test_an_output_over_the_input_is_refused(tmp_path, capsys):
    project = simulate(tmp_path, "surface_lines")
    before = digest(project)
    capsys.readouterr()
    assert main(["adjust", str(project), "--out", str(project), "--quiet"]) == 2     # a usage error
    assert "refusing to overwrite the input file" in capsys.readouterr().err
    assert digest(project) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["surface_lines.json"]


def test_an_invalid_model_is_exit_code_2(tmp_path, capsys):
    model = simulate(tmp_path, "model_one_vertical_line")
    data = json.loads(model.read_text())
    data["control"][0]["points"] = data["control"][0]["points"][:1]
    bad = tmp_path / "bad_model.json"
    bad.write_text(json.dumps(data))
    capsys.readouterr()
    assert main(["orient", str(bad), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert f"{bad}: control[0] (name 'gnomon', type 'vertical_line'): too few points" in err


def test_a_project_given_to_orient_names_the_right_command(tmp_path, capsys):
    project = simulate(tmp_path, "surface_lines")
    capsys.readouterr()
    assert main(["orient", str(project), "--quiet"]) == 2
    assert "python -m photolib adjust" in capsys.readouterr().err


def test_python_dash_m_photolib_exit_codes(tmp_path):
    """The real command line, in a subprocess: a missing file is exit code 2."""
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    done = subprocess.run([sys.executable, "-m", "photolib", "adjust", str(tmp_path / "none.json")],
                          capture_output=True, text=True, env=env, cwd=tmp_path, timeout=60)
    assert done.returncode == 2
    assert f"{tmp_path / 'none.json'}: file not found" in done.stderr


# --- the shipped examples ---------------------------------------------------------

EXAMPLE_FILES = sorted(EXAMPLES.glob("*.json")) if EXAMPLES.exists() else []


def assert_same_json(a, b, where="file"):
    """Equal JSON values, numbers to round-off (the simulation may move in the last digit)."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and list(a) == list(b), f"{where}: fields {list(a)} != {list(b)}"
        for key in a:
            assert_same_json(a[key], b[key], f"{where}.{key}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), f"{where}: lengths differ"
        for k, (x, y) in enumerate(zip(a, b)):
            assert_same_json(x, y, f"{where}[{k}]")
    elif isinstance(a, float) and isinstance(b, float):
        assert b == pytest.approx(a, rel=1e-9, abs=1e-12), f"{where}: {a} != {b}"
    else:
        assert a == b, f"{where}: {a!r} != {b!r}"


@pytest.mark.parametrize("path", EXAMPLE_FILES, ids=[p.stem for p in EXAMPLE_FILES])
def test_examples_are_valid_small_and_reproducible(path, tmp_path):
    """Each example is what ``simulate`` writes today (regenerate with the command in examples/README.md)."""
    assert path.stat().st_size < 200_000
    data = json.loads(path.read_text())
    (read_model if data["format"] == "photolib-model" else read_project)(path)
    again = tmp_path / path.name
    assert main(["simulate", path.stem, "--out", str(again)]) == 0
    assert_same_json(json.loads(again.read_text()), data, path.name)


# --- the format page ------------------------------------------------------------

def _documented_files():
    text = (ROOT / "docs" / "project-format.md").read_text()
    blocks = [b.split("```", 1)[0] for b in text.split("```json\n")[1:]]
    complete = [b for b in blocks if b.lstrip().startswith("{") and '"format"' in b[:60] and "..." not in b]
    return [json.loads(b) for b in complete]


def test_the_complete_examples_of_the_format_page_are_valid(tmp_path):
    from photolib.project.validate import validate_model, validate_project
    documented = _documented_files()
    assert {d["format"] for d in documented} == {"photolib-project", "photolib-model"}
    for data in documented:
        (validate_model if data["format"] == "photolib-model" else validate_project)(data, "docs")
    project = next(d for d in documented if d["format"] == "photolib-project")
    path = tmp_path / "small.json"
    path.write_text(json.dumps(project))
    assert main(["adjust", str(path), "--quiet"]) == 0


def test_snoop_removes_exactly_the_planted_blunder(tmp_path, capsys):
    out, html = tmp_path / "r.json", tmp_path / "r.html"
    assert main(["adjust", str(EXAMPLES / "surface_blunder.json"), "--snoop", "--out", str(out),
                 "--report", str(tmp_path / "r.md")]) == 0
    assert "data snooping removed rock_1 on P4 (x, w = -17.88" in capsys.readouterr().err
    result = json.loads(out.read_text())
    assert [r["observation"] for r in result["snooping"]["removed"]] == ["rock_1 on P4"]
    assert len(result["photo_coordinates"]) == 621          # the blunder is out of the final adjustment
    report = (tmp_path / "r.md").read_text()
    assert "## Data snooping: observations removed" in report and "| 1 | rock_1 on P4 |" in report


def test_snoop_removes_nothing_on_a_clean_example(tmp_path):
    out = tmp_path / "r.json"
    assert main(["adjust", str(EXAMPLES / "surface.json"), "--snoop", "--out", str(out), "--quiet"]) == 0
    assert json.loads(out.read_text())["snooping"]["removed"] == []


@pytest.mark.parametrize("command, example", [("adjust", "surface.json"), ("orient", "model_surface.json")])
def test_html_report_is_self_contained(tmp_path, command, example):
    page = tmp_path / "r.html"
    assert main([command, str(EXAMPLES / example), "--html", str(page), "--quiet"]) == 0
    text = page.read_text()
    assert text.startswith("<!DOCTYPE html>") and "data:image/png;base64," in text
    assert "<img" in text and 'src="http' not in text and "<table>" in text
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.html"]     # no figure files beside it
