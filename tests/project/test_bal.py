"""BAL files: the real Ladybug problem, writing and reading back, and every kind of bad file."""
from pathlib import Path

import numpy as np
import pytest

from photolib import cli
from photolib.project.bal import BALFileError, bal_text, read_bal, write_bal
from photolib.simulation.bal import simulated_bal_problem
from photolib.simultaneous.bal_bundle import cost_of, evaluate

LADYBUG = Path(__file__).resolve().parents[2] / "data" / "bal" / "problem-49-7776-pre.txt.bz2"


def small_file(tmp_path, name="small.txt"):
    truth, observed = simulated_bal_problem(cameras=3, points=4)
    path = tmp_path / name
    write_bal(path, observed)
    return path, observed


def test_reads_the_ladybug_problem_and_its_published_initial_cost():
    problem = read_bal(LADYBUG)
    assert problem.sizes == (49, 7776, 31843)
    assert (problem.camera_index[1], problem.point_index[1]) == (1, 0)
    np.testing.assert_array_equal(problem.observations[0], [-332.65, 262.09])
    np.testing.assert_allclose(problem.cameras[0, 3:], [399.75152639358436, -3.1770643852803579e-07,
                                                        5.8820490534594022e-13])
    # the cookbook publishes 8.5091e+05 at the start (all observations)
    assert cost_of(evaluate(problem)[0]) == pytest.approx(8.5091e5, rel=1e-4)


@pytest.mark.parametrize("name", ["plain.txt", "packed.txt.bz2"])
def test_write_and_read_back_plain_and_bz2(tmp_path, name):
    path, problem = small_file(tmp_path, name)
    if name.endswith(".bz2"):
        assert path.read_bytes()[:3] == b"BZh"
    again = read_bal(path)
    np.testing.assert_array_equal(again.camera_index, problem.camera_index)
    np.testing.assert_array_equal(again.observations, problem.observations)
    np.testing.assert_allclose(again.rotations, problem.rotations, atol=1e-15)
    np.testing.assert_array_equal(again.cameras, problem.cameras)
    np.testing.assert_array_equal(again.points, problem.points)


def test_text_layout_is_bal():
    _, problem = simulated_bal_problem(cameras=2, points=3)
    lines = bal_text(problem).splitlines()
    assert lines[0] == "2 3 6"
    assert len(lines) == 1 + 6 + 2 * 9 + 3 * 3
    assert all(len(line.split()) == 4 for line in lines[1:7])
    assert all(len(line.split()) == 1 for line in lines[7:])


def _broken(tmp_path, edit):
    path, _ = small_file(tmp_path)
    lines = path.read_text().splitlines()
    path.write_text("\n".join(edit(lines)) + "\n")
    return path


BAD = {   # edit of the 3 cameras x 4 points file (12 observations: lines 2-13) -> expected message
    "truncated": (lambda l: l[:-5], r"line 48: file ends in point 3 of 4"),
    "truncated in cameras": (lambda l: l[:20], r"file ends in camera 1 of 3"),
    "more observations in the header": (lambda l: ["3 4 13"] + l[1:], r"line 14: observation 13 needs 4 numbers"),
    "fewer points in the header": (lambda l: ["3 3 12"] + l[1:], r"point index 3 is not an integer in 0..2"),
    "numbers after the last point": (lambda l: l + ["1.0"], r"line 53: 1 numbers after the last point"),
    "a word in an observation": (lambda l: l[:4] + ["0 1 abc 2.0"] + l[5:], r"line 5: observation: 'abc'"),
    "a nan parameter": (lambda l: l[:30] + ["nan"] + l[31:], r"line 31: .*'nan' is not a finite number"),
    "a fractional index": (lambda l: l[:2] + ["0.5 1 2.0 3.0"] + l[3:], r"line 3: camera index 0.5"),
    "a bad header": (lambda l: ["3 4"] + l[1:], r"line 1: expected three counts"),
    "an empty file": (lambda l: [], r"line 1: expected three counts"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_files_name_the_line(tmp_path, case):
    edit, message = BAD[case]
    with pytest.raises(BALFileError, match=message):
        read_bal(_broken(tmp_path, edit))


def test_not_bz2_nor_text(tmp_path):
    path = tmp_path / "broken.txt.bz2"
    path.write_bytes(b"BZh9" + bytes(range(256)))
    with pytest.raises(BALFileError, match="not a BAL text file"):
        read_bal(path)


def test_command_exits_2_on_a_bad_file_with_the_line(tmp_path, capsys):
    path = _broken(tmp_path, BAD["truncated"][0])
    assert cli.main(["bal", str(path)]) == 2
    assert "line 48: file ends in point 3 of 4" in capsys.readouterr().err


def test_command_adjusts_and_writes_bal(tmp_path, capsys):
    path, problem = small_file(tmp_path)
    out, stats = tmp_path / "solution.txt", tmp_path / "stats.json"
    assert cli.main(["bal", str(path), "--out", str(out), "--json", str(stats), "--iterations", "5"]) == 0
    printed = capsys.readouterr().out
    assert "iteration   0  cost" in printed and "iteration   1  cost" in printed
    solution = read_bal(out)
    np.testing.assert_array_equal(solution.observations, problem.observations)
    final = float(printed.split("final cost ")[1].split()[0])
    assert cost_of(evaluate(solution)[0]) == pytest.approx(final, rel=1e-6, abs=1e-12)
    assert "\"final_cost\"" in stats.read_text()


def test_command_checks_the_outputs_before_adjusting(tmp_path, capsys):
    path, _ = small_file(tmp_path)
    assert cli.main(["bal", str(path), "--out", str(path)]) == 2          # would overwrite its input
    assert "iteration" not in capsys.readouterr().out
    assert cli.main(["bal", str(path), "--out", str(tmp_path)]) == 2                # a folder, not a file
