"""The Python API and the installed command: photolib.adjust reproduces `photolib adjust` exactly."""
import json
import os
from pathlib import Path
import re
import subprocess
import sys

import numpy as np
import pytest

import photolib
from photolib.cli import main

ROOT = Path(__file__).resolve().parent.parent


def readme_script():
    text = (ROOT / "README.md").read_text()
    match = re.search(r"<!-- api-script -->\s*```python\n(.*?)```", text, re.S)
    assert match, "README.md lost its API script (the block after <!-- api-script -->)"
    return match.group(1)


def command_result(example, tmp_path):
    out = tmp_path / "result.json"
    assert main(["adjust", str(ROOT / "examples" / example), "--out", str(out), "--quiet"]) == 0
    return json.loads(out.read_text())


def test_the_readme_script_equals_the_command(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(ROOT)
    scope = {}
    exec(compile(readme_script(), "README.md", "exec"), scope)
    printed = capsys.readouterr().out
    assert printed.startswith("Bundle adjustment of") and "test of s0 = 1" in printed   # the report, as text
    expected = command_result("surface_held.json", tmp_path)
    rows = expected["points"]
    assert scope["points"]["id"] == [r["id"] for r in rows]
    xyz = np.array([[r["X"], r["Y"], r["Z"]] for r in rows])
    assert np.max(np.abs(scope["points"]["xyz"] - xyz)) <= 1e-12 * max(1.0, np.max(np.abs(xyz)))
    sigma = np.array([r["sigma"] for r in rows])
    assert np.max(np.abs(scope["points"]["sigma"] - sigma)) <= 1e-12 * np.max(sigma)
    exterior = np.array([[p["exterior"][n] for n in ("omega", "phi", "kappa", "X", "Y", "Z")]
                         for p in expected["photos"]])
    assert np.max(np.abs(scope["photos"]["exterior"] - exterior)) <= 1e-12 * np.max(np.abs(exterior))
    covariance = np.array([r["covariance"] for r in rows])
    assert np.max(np.abs(scope["points"]["covariance"] - covariance)) <= 1e-12 * np.max(np.abs(covariance))
    assert np.allclose(np.sqrt(np.diagonal(scope["points"]["covariance"], axis1=1, axis2=2)), sigma, rtol=1e-9)
    assert scope["photos"]["covariance"].shape == (len(expected["photos"]), 6, 6)
    v = np.array([[r["vx"], r["vy"]] for r in expected["photo_coordinates"]])
    assert np.max(np.abs(scope["residuals"]["v"] - v)) <= 1e-12 * np.max(np.abs(v))
    assert scope["adjustment"].to_dict()["statistics"] == expected["statistics"]


def test_adjust_honours_the_files_datum_and_options():
    """surface_held.json holds P1's position and P6's Y: minimal constraints, not inner constraints."""
    project = photolib.read_project(ROOT / "examples" / "surface_held.json")
    adjustment = photolib.adjust(project)
    result = adjustment.to_dict()
    assert result["datum"]["method"] != "inner"
    assert result["statistics"]["datum_rows"] == 4
    sigma = dict(zip(adjustment.photos["id"], adjustment.photos["sigma"]))
    assert np.all(sigma["P1"][3:] < 1e-12) and sigma["P6"][4] < 1e-12      # held: no standard deviation
    assert np.all(sigma["P2"][3:] > 1e-6)                                 # adjusted
    assert adjustment.result.iterations <= project.options["max_iterations"]


def test_the_api_names_are_exported_and_unknown_ones_refused():
    assert {"read_project", "adjust", "Adjustment", "__version__"} <= set(dir(photolib))
    with pytest.raises(AttributeError, match="no attribute 'adjustt'"):
        photolib.adjustt


def test_version_matches_the_package_metadata(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.strip() == f"photolib {photolib.__version__}"
    pyproject = (ROOT / "pyproject.toml").read_text()
    assert f'version = "{photolib.__version__}"' in pyproject


def test_help_documents_the_exit_codes(capsys):
    with pytest.raises(SystemExit):
        main(["adjust", "--help"])
    text = capsys.readouterr().out
    for code in ("0 ", "1 ", "2 ", "130"):
        assert re.search(rf"^\s+{code}", text, re.M), code


def test_verbose_prints_each_step_and_quiet_prints_nothing(tmp_path, capsys):
    example = str(ROOT / "examples" / "surface.json")
    assert main(["adjust", example, "-v", "--out", str(tmp_path / "a.json")]) == 0
    err = capsys.readouterr().err
    assert re.search(r"\[\s*\d+\.\d\d s\] finding the approximations", err)
    assert re.search(r"\[\s*\d+\.\d\d s\] adjusting 6 photos", err)
    assert main(["adjust", example, "-q", "--out", str(tmp_path / "b.json")]) == 0
    captured = capsys.readouterr()
    assert captured.err == "" and captured.out == ""


def test_pip_install_gives_a_working_photolib_command(tmp_path):
    """`pip install .` (here into a prefix, without dependencies: numpy is this venv's) installs `photolib`."""
    build = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-build-isolation",
                            "--ignore-installed",
                            "--prefix", str(tmp_path / "prefix"), str(ROOT)], capture_output=True, text=True,
                           cwd=tmp_path)
    assert build.returncode == 0, build.stderr
    kept = subprocess.run([sys.executable, "-m", "pip", "show", "--quiet", "photolib"], capture_output=True)
    assert kept.returncode == 0, "installing into the prefix must leave this environment's photolib installed"
    command = tmp_path / "prefix" / "bin" / "photolib"
    assert command.exists()
    site = next((tmp_path / "prefix").glob("lib/python*/site-packages"))
    env = {**os.environ, "PYTHONPATH": str(site)}
    done = subprocess.run([str(command), "--version"], capture_output=True, text=True, env=env, cwd=tmp_path)
    assert done.returncode == 0 and done.stdout.strip() == f"photolib {photolib.__version__}", done.stderr
    usage = subprocess.run([str(command), "adjust"], capture_output=True, text=True, env=env, cwd=tmp_path)
    assert usage.returncode == 2 and usage.stderr.startswith("usage: photolib adjust")
