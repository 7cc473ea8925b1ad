"""Hostile files and outputs (issue 8, section 6): every class is exit 2 with the item named, or as stated.

The classes are about the process (exit code, what stderr says, files left
behind), so most tests run ``python -m photolib`` in a subprocess on a small
project (the complete example of docs/project-format.md) written to tmp_path.
"""
import json
import os
import signal
import stat
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from photolib.project.checks import ProjectError
from photolib.project.files import read_model, read_project
from photolib.project.validate import validate_model, validate_project

ROOT = Path(__file__).resolve().parent.parent


def documented(form):
    """The complete example of ``form`` on the format page (a small valid file)."""
    text = (ROOT / "docs" / "project-format.md").read_text()
    for block in text.split("```json\n")[1:]:
        block = block.split("```", 1)[0]
        if block.lstrip().startswith("{") and f'"format": "{form}"' in block[:80] and "..." not in block:
            return json.loads(block)
    raise AssertionError(f"no complete {form} example on the format page")


def write(tmp_path, data, name="project.json"):
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else json.dumps(data), encoding="utf-8", errors="surrogatepass")
    return path


def env(**extra):
    return dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=os.pathsep.join(
        [str(ROOT)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]), **extra)


def photolib(*args, stdin=None, stdout=subprocess.PIPE, timeout=60, **extra):
    return subprocess.run([sys.executable, "-m", "photolib", *map(str, args)], cwd=ROOT, env=env(**extra),
                          stdin=stdin, stdout=stdout, stderr=subprocess.PIPE, timeout=timeout,
                          text=True, errors="backslashreplace")


def problems(data, form="photolib-project"):
    """The error lines of validating ``data`` (which must be invalid)."""
    with pytest.raises(ProjectError) as info:
        (validate_model if form == "photolib-model" else validate_project)(data, "f.json")
    return info.value.errors


def assert_exit_2(done, *expected):
    """Exit code 2, no traceback, and each expected text on stderr."""
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr, done.stderr
    for text in expected:
        assert text in done.stderr, done.stderr


def assert_only(folder, *names):
    assert sorted(p.name for p in Path(folder).iterdir()) == sorted(names)


# --- types and ranges of every field ---------------------------------------------------------

@pytest.mark.parametrize("field, value, item", [
    ("format", ["photolib-project"], "format"), ("format", {"a": 1}, "format"),
    ("version", True, "version"), ("version", 1.0000001, "version"), ("version", "1", "version"),
    ("title", 42, "title"), ("title", {"a": 1}, "title"),
    ("units", ["m"], "units"), ("options", [], "options"),
    ("photos", {"id": "S1"}, "photos"), ("points", "a", "points"), ("control", 3, "control"),
])
def test_every_top_level_field_is_type_checked(field, value, item):
    data = documented("photolib-project")
    data[field] = value
    errors = problems(data)
    assert any(f"f.json: {item}" in e for e in errors), errors


@pytest.mark.parametrize("unit_field, value", [("length", ["m"]), ("length", {"m": 1}), ("angle", 1),
                                               ("photo_length", [])])
def test_a_unit_that_is_not_a_string_is_named(unit_field, value):
    data = documented("photolib-project")
    data["units"][unit_field] = value
    errors = problems(data)
    assert len(errors) == 1 and f"f.json: units: field '{unit_field}' must be a unit name" in errors[0], errors


def test_a_list_as_format_or_unit_is_exit_2_not_a_traceback(tmp_path):
    data = documented("photolib-project")
    data["format"], data["units"]["length"] = ["photolib-project"], {"m": 1}
    assert_exit_2(photolib("adjust", write(tmp_path, data), "--quiet"), "2 errors", "format: must be",
                  "units: field 'length' must be a unit name")


@pytest.mark.parametrize("where, value, expected", [
    (("control", 3, "axis"), {}, "field 'axis' must be a string"),
    (("control", 0, "name"), 7, "field 'name' must be a string"),
    (("control", 0, "type"), ["distance"], "unknown control type"),
    (("options", "tolerance"), 1e308, "field 'tolerance' is too large"),
    (("options", "tolerance"), 0.5, "field 'tolerance' must lie between"),
    (("options", "tolerance"), 1e-300, "field 'tolerance' must lie between"),
    (("options", "tolerance"), True, "field 'tolerance' must be a number, got true/false"),
    (("options", "max_iterations"), 1e9, "field 'max_iterations' must lie between"),
    (("options", "max_iterations"), True, "field 'max_iterations' must be a number"),
    (("photos", 0, "focal_length"), True, "field 'focal_length' must be a number, got true/false"),
    (("photo_coordinates", 0, "sigma"), 1e-300, "outside the usable range"),
    (("points", 2, "control", "sigma"), 1e-300, "outside the usable range"),
    (("control", 0, "sigma"), 1e-300, "outside the usable range"),
    (("photo_coordinates", 0, "x"), 10 ** 120, "is too large"),
])
def test_field_types_and_ranges(where, value, expected):
    data = documented("photolib-project")
    if where[:2] == ("control", 3):
        data["control"].append({"type": "vertical_line", "points": ["rock_1", "rock_2"]})
    target = data
    for key in where[:-1]:
        target = target[key]
    target[where[-1]] = value
    errors = problems(data)
    assert len(errors) == 1 and expected in errors[0], errors


def test_a_model_sigma_of_1e_300_is_a_validation_error(tmp_path):
    data = documented("photolib-model")
    data["sigma"] = 1e-300
    done = photolib("orient", write(tmp_path, data, "model.json"), "--quiet")
    assert_exit_2(done, "sigma: field 'sigma': a standard deviation of 1e-300 is outside the usable range")


# --- numbers and nesting beyond the parser's limits --------------------------------------------

@pytest.mark.parametrize("digits", [400, 5000])
def test_huge_integers_are_named(tmp_path, digits):
    """400 digits overflowed a float, 5000 are beyond Python's int_max_str_digits."""
    text = json.dumps(documented("photolib-project")).replace('"x": -6.6937', '"x": ' + "7" * digits, 1)
    with pytest.raises(ProjectError) as info:
        read_project(write(tmp_path, text))
    assert info.value.errors == [f"{tmp_path / 'project.json'}: photo_coordinates[0] (photo 'S1', point 'rock_1'): "
                                 "field 'x' is not finite (inf: infinity, or a number beyond 1e308)"]
    assert_exit_2(photolib("adjust", tmp_path / "project.json", "--quiet"), "field 'x' is not finite")


def test_deep_nesting_even_in_a_comment_is_refused(tmp_path):
    data = documented("photolib-project")
    data["comment"] = "@"
    text = json.dumps(data).replace('"@"', "[" * 100_000 + "]" * 100_000)
    done = photolib("adjust", write(tmp_path, text), "--quiet")
    assert_exit_2(done, "nested deeper than 64 levels")
    assert len(done.stderr.splitlines()) == 2           # the count and the one problem


# --- ids: printable text, not markup -------------------------------------------------------------

@pytest.mark.parametrize("bad_id, problem", [("S\udc801", "unprintable character '\\udc80'"),
                                             ("S\n1", "unprintable character '\\n'"),
                                             ("S" * 201, "at most 200"), ("", "non-empty")])
def test_ids_are_printable_strings(tmp_path, bad_id, problem):
    data = documented("photolib-project")
    data["points"][0]["id"] = bad_id
    path = tmp_path / "project.json"
    path.write_bytes(json.dumps(data).encode("ascii"))     # \udc80 stays a JSON escape: valid JSON
    with pytest.raises(ProjectError) as info:
        read_project(path)
    assert any("points[0]: field 'id'" in e and problem in e for e in info.value.errors), info.value.errors


def test_a_lone_surrogate_id_is_exit_2_not_a_crash_when_printing(tmp_path):
    data = documented("photolib-project")
    data["points"][0]["id"] = "rock\udc80"
    path = tmp_path / "project.json"
    path.write_bytes(json.dumps(data).encode("ascii"))
    assert_exit_2(photolib("adjust", path), "points[0]: field 'id' contains the unprintable character '\\udc80'")


def test_a_lone_surrogate_in_the_source_path_does_not_crash_the_report(tmp_path):
    source = write(tmp_path, documented("photolib-project"))
    odd = Path(os.fsdecode(bytes(tmp_path) + b"/\xff.json"))   # a file name that is not UTF-8
    os.rename(source, odd)
    done = photolib("adjust", odd, "--report", tmp_path / "r.md")
    assert done.returncode == 0, done.stderr
    assert "Bundle adjustment of" in done.stdout and (tmp_path / "r.md").exists()


def test_ids_are_drawn_as_plain_text_not_mathtext(tmp_path):
    text = json.dumps(documented("photolib-project")).replace('"S1"', '"$P_{3$"')
    done = photolib("adjust", write(tmp_path, text), "--figures", tmp_path / "figures", "--quiet")
    assert done.returncode == 0, done.stderr
    assert_only(tmp_path / "figures", "photo_residuals.png", "plan.png", "residuals.png")


# --- null: the documented default, or an error ---------------------------------------------------

def test_a_null_photo_coordinate_sigma_is_the_default_or_an_error():
    data = documented("photolib-project")
    data["photo_coordinates"][0]["sigma"] = None
    errors = problems(data)                         # no default given: the observation is not dropped
    assert len(errors) == 1 and "photo_coordinates[0]" in errors[0] and "missing field 'sigma'" in errors[0]
    data["options"]["photo_coordinate_sigma"] = 0.004
    project = validate_project(data)
    assert len(project.photo_coordinates) == len(data["photo_coordinates"])
    assert project.photo_coordinates[0].sigma == pytest.approx((4e-6, 4e-6))


def test_a_null_principal_point_is_the_default(tmp_path):
    data = documented("photolib-project")
    data["photos"][0]["principal_point"] = None
    project = validate_project(data)
    assert len(project.photos) == 2 and project.photos[0].principal_point == (0.0, 0.0)
    done = photolib("adjust", write(tmp_path, data), "--quiet")
    assert done.returncode == 0, done.stderr


def test_a_model_without_control_is_exit_2(tmp_path):
    data = documented("photolib-model")
    del data["control"]
    for point in data["model_points"]:
        point.pop("control", None)
    done = photolib("orient", write(tmp_path, data, "model.json"), "--quiet")
    assert_exit_2(done, "control: no relative control")


# --- what is read ------------------------------------------------------------------------------

def test_only_a_regular_file_is_read(tmp_path):
    done = photolib("adjust", "/dev/zero", timeout=20)
    assert_exit_2(done, "/dev/zero: is a device, pipe or socket, not a regular file")
    assert_exit_2(photolib("adjust", tmp_path), "is a folder")


def test_the_input_size_limit(tmp_path):
    path = write(tmp_path, documented("photolib-project"))
    done = photolib("adjust", path, "--quiet", PHOTOLIB_MAX_INPUT_MB="0.001")
    assert_exit_2(done, "larger than the input limit of 0.001 MB", "PHOTOLIB_MAX_INPUT_MB")
    assert photolib("adjust", path, "--quiet", PHOTOLIB_MAX_INPUT_MB="1").returncode == 0


# --- bounded error output --------------------------------------------------------------------------

def test_one_typo_used_many_times_is_one_line():
    data = documented("photolib-project")
    data["photos"][0]["id"] = "S1x"                         # 6 photo coordinates and a distance name S1
    errors = problems(data)
    unknown = [e for e in errors if "unknown photo id 'S1'" in e]
    assert len(unknown) == 1 and "and 3 more" in unknown[0], errors


def test_many_unseen_points_give_a_short_message(tmp_path):
    data = documented("photolib-project")
    data["points"] += [{"id": f"u{k}"} for k in range(50_000)]
    start = time.perf_counter()
    done = photolib("adjust", write(tmp_path, data))
    assert_exit_2(done, "50000 errors", "points[6] (id 'u0'), points[7] (id 'u1'), points[8] (id 'u2') "
                                         "and 49997 more: a point on no photo")
    assert len(done.stderr.splitlines()) == 2 and len(done.stderr) < 400
    assert time.perf_counter() - start < 20


def test_many_distinct_problems_are_cut_after_20():
    data = documented("photolib-project")
    data["photo_coordinates"] += [{"photo": "S1", "point": f"nowhere_{k}", "x": 0.0, "y": 0.0, "sigma": 0.005}
                                  for k in range(40)]
    data["points"] += [{"id": f"extra_{k}", "approximate": "bad"} for k in range(30)]
    with pytest.raises(ProjectError) as info:
        validate_project(data, "f.json")
    assert len(info.value.errors) == 20 and info.value.hidden > 0
    assert f"and {info.value.hidden} more distinct problems" in str(info.value)


# --- outputs: checked first, all or none ---------------------------------------------------------

def test_an_output_that_is_a_folder_leaves_nothing(tmp_path):
    source = write(tmp_path, documented("photolib-project"))
    (tmp_path / "existing").mkdir()
    done = photolib("adjust", source, "--report", tmp_path / "R.md", "--out", tmp_path / "existing",
                    "--figures", tmp_path / "new" / "figures")
    assert_exit_2(done, "--out", "is a folder")
    assert_only(tmp_path, "project.json", "existing")


def test_colliding_outputs_are_refused(tmp_path):
    source = write(tmp_path, documented("photolib-project"))
    same = tmp_path / "X"
    assert_exit_2(photolib("adjust", source, "--report", same, "--out", same), "name the same file")
    assert_exit_2(photolib("adjust", source, "--report", tmp_path / "f" / "r.md", "--figures", tmp_path / "f"),
                  "lies in the --figures folder")
    assert_exit_2(photolib("adjust", source, "--out", tmp_path / "." / "project.json"),
                  "refusing to overwrite the input file")
    assert_only(tmp_path, "project.json")


def test_special_files_are_refused_symlinks_followed_and_dash_is_stdout(tmp_path):
    source = write(tmp_path, documented("photolib-project"))
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    assert_exit_2(photolib("adjust", source, "--out", fifo), "is a device, FIFO or socket")
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    for device in ("/dev/null", "/dev/stdout"):       # /dev/stdout was replaced by a regular file
        assert_exit_2(photolib("adjust", source, "--out", device), "names a device or a file descriptor")
    target = tmp_path / "target.json"
    target.write_text("old")
    link = tmp_path / "link.json"
    link.symlink_to(target)
    done = photolib("adjust", source, "--out", link, "--quiet")
    assert done.returncode == 0, done.stderr
    assert link.is_symlink() and json.loads(target.read_text())["format"] == "photolib-result"
    done = photolib("adjust", source, "--out", "-")
    assert done.returncode == 0 and json.loads(done.stdout)["format"] == "photolib-result"


def test_a_failed_write_leaves_no_folders_and_restores_replaced_files(tmp_path):
    """The second file cannot be renamed into place: the first is put back, created folders removed."""
    source = write(tmp_path, documented("photolib-project"))
    report = tmp_path / "R.md"
    report.write_text("old report")
    script = textwrap.dedent(f"""
        import os, sys
        from photolib.project import outputs as output_files
        real = os.replace
        def replace(a, b):
            if str(b).endswith("out.json"):
                raise OSError(28, "No space left on device")
            real(a, b)
        output_files.os.replace = replace
        from photolib.cli import main
        sys.exit(main(["adjust", {str(source)!r}, "--report", {str(report)!r}, "--out",
                       {str(tmp_path / "deep" / "er" / "out.json")!r}, "--quiet"]))
    """)
    done = subprocess.run([sys.executable, "-c", script], cwd=ROOT, env=env(), capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 1 and "none was written" in done.stderr, done.stderr
    assert report.read_text() == "old report"
    assert_only(tmp_path, "project.json", "R.md")


def test_sigterm_while_writing_leaves_no_temporaries(tmp_path):
    source = write(tmp_path, documented("photolib-project"))
    script = textwrap.dedent(f"""
        import os, signal, sys
        from photolib.project import outputs as output_files
        real = output_files._Writing.temporary
        def temporary(self, final, content):
            real(self, final, content)
            os.kill(os.getpid(), signal.SIGTERM)        # the first temporary is written
        output_files._Writing.temporary = temporary
        from photolib.cli import main
        sys.exit(main(["adjust", {str(source)!r}, "--report", {str(tmp_path / "r.md")!r}, "--out",
                       {str(tmp_path / "new" / "o.json")!r}, "--quiet"]))
    """)
    done = subprocess.run([sys.executable, "-c", script], cwd=ROOT, env=env(), capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 143, done.stderr
    assert done.stderr.strip() == "terminated (SIGTERM)"
    assert_only(tmp_path, "project.json")


def test_a_closed_stdout_still_writes_the_files(tmp_path):
    source = write(tmp_path, documented("photolib-project"))
    command = [sys.executable, "-m", "photolib", "adjust", str(source), "--out", str(tmp_path / "r.json")]
    reader = subprocess.Popen(["true"], stdin=subprocess.PIPE)
    reader.wait()
    done = subprocess.run(command, cwd=ROOT, env=env(), stdout=reader.stdin, stderr=subprocess.PIPE,
                          text=True, timeout=60)
    reader.stdin.close()
    assert done.returncode == 141 and "Traceback" not in done.stderr, done.stderr
    assert json.loads((tmp_path / "r.json").read_text())["format"] == "photolib-result"
    with open("/dev/full", "w") as full:
        done = subprocess.run(command, cwd=ROOT, env=env(), stdout=full, stderr=subprocess.PIPE, text=True,
                              timeout=60)
    assert done.returncode == 1 and "Traceback" not in done.stderr, done.stderr
    assert done.stderr.splitlines()[-1] == "could not print to standard output: No space left on device"


def test_ctrl_c_is_exit_130_with_one_line(tmp_path):
    data = documented("photolib-project")
    data["points"] += [{"id": f"u{k}"} for k in range(300_000)]      # validation takes a while
    source = write(tmp_path, data, "interrupted_project.json")
    process = subprocess.Popen([sys.executable, "-m", "photolib", "adjust", str(source)], cwd=ROOT, env=env(),
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    proc = Path(f"/proc/{process.pid}")
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and process.poll() is None:
        # after exec (the command line names the file; before it the child is a copy of pytest, numpy
        # included), once photolib imports numpy: Python's Ctrl-C handler is in place
        if source.name in (proc / "cmdline").read_text(errors="replace") and \
                "numpy" in (proc / "maps").read_text(errors="replace"):
            break
        time.sleep(0.05)
    time.sleep(0.2)
    process.send_signal(signal.SIGINT)
    out, err = process.communicate(timeout=60)
    assert process.returncode == 130, err
    assert err == "interrupted (Ctrl-C)\n"


# --- the iterations and the numerical failures -----------------------------------------------------

def test_a_stalled_correction_stops_and_says_so(tmp_path):
    data = documented("photolib-project")
    data["options"].update(max_iterations=1000, tolerance=1e-16)
    done = photolib("adjust", write(tmp_path, data), "--out", tmp_path / "r.json")
    assert done.returncode == 0, done.stderr
    result = json.loads((tmp_path / "r.json").read_text())
    assert result["converged"] and result["stalled"] and result["iterations"] < 30
    assert "converged to the attainable precision" in done.stdout
    assert "to the attainable precision" in done.stderr


def test_a_numerical_breakdown_is_named(tmp_path):
    """A numpy error inside the computation names what was computed, never a bare 'Singular matrix'."""
    script = textwrap.dedent(f"""
        import sys, numpy as np
        from photolib.sequential import absolute_orientation as ao
        def broken(*args, **kwargs):
            raise np.linalg.LinAlgError("SVD did not converge")
        import photolib.commands.orient as orient
        orient.orient = broken
        from photolib.cli import main
        sys.exit(main(["orient", {str(write(tmp_path, documented("photolib-model"), "m.json"))!r}, "--quiet"]))
    """)
    done = subprocess.run([sys.executable, "-c", script], cwd=ROOT, env=env(), capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 1, done.stderr
    line = done.stderr.strip()
    assert line.startswith(f"{tmp_path / 'm.json'}: the absolute orientation failed while solving Eq. (1)")
    assert "the linear algebra broke down (LinAlgError: SVD did not converge)" in line


def test_the_report_counts_the_holds_that_fix_the_datum(tmp_path):
    data = documented("photolib-project")
    data["options"]["datum"] = {"hold": [{"photo": "S1", "parameters": ["X", "Y", "Z", "kappa"]}]}
    done = photolib("adjust", write(tmp_path, data), "--out", tmp_path / "r.json")
    assert done.returncode == 0, done.stderr
    assert "of which 4 fix the datum" in " ".join(done.stdout.split())
    assert json.loads((tmp_path / "r.json").read_text())["statistics"]["datum_rows"] == 4


def test_an_unexpected_validation_failure_is_exit_2_without_a_traceback(tmp_path):
    """Whatever the validation might raise, the command says so in one line (the class cannot crash)."""
    script = textwrap.dedent(f"""
        import sys
        import photolib.project.validate as validation
        def broken(*args, **kwargs):
            raise TypeError("unhashable type: 'list'")
        validation._units = broken
        from photolib.cli import main
        sys.exit(main(["adjust", {str(write(tmp_path, documented("photolib-project")))!r}, "--quiet"]))
    """)
    done = subprocess.run([sys.executable, "-c", script], cwd=ROOT, env=env(), capture_output=True, text=True,
                          timeout=60)
    assert_exit_2(done, "could not be validated (TypeError: unhashable type: 'list')")
    assert len(done.stderr.splitlines()) == 1
