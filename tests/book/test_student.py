"""Student copies (photolib/book/student.py): no solution code left, and a copy runs to its end with every
check saying "not yet answered"."""
import json
import os
import re
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

from photolib.book.student import student_copy, write_student_copies
from photolib.plots.common import FIGURES_DIR_VARIABLE

ROOT = Path(__file__).resolve().parents[2]
NOTEBOOKS = ROOT / "notebooks"
CHAPTERS = sorted(p for p in NOTEBOOKS.glob("*.ipynb") if re.match(r"(1\d|2\d)_", p.name))
EXECUTED = "22_planes.ipynb"           # a chapter that runs in a few seconds


def tags(cell):
    return cell.get("metadata", {}).get("tags", [])


BARE = re.compile(r"^(#.*|continue|break|pass|else:|try:|finally:|[)\]}]+[,:]?)?$")   # no solution in them


def solution_lines(notebook):
    """The code lines of the worked solutions (comments, blank lines and bare keywords aside)."""
    return {line.strip() for cell in notebook.cells if "solution" in tags(cell)
            for line in cell.source.splitlines() if not BARE.match(line.strip())}


def exercises(notebook):
    """[(exercise cell, [given cells], solution cell, check cell)] in notebook order."""
    cells, out = notebook.cells, []
    for i, cell in enumerate(cells):
        if "exercise" in tags(cell):
            j = i + 1
            while j < len(cells) and not tags(cells[j]):
                j += 1
            out.append((cell, cells[i + 1:j], cells[j], cells[j + 1]))
    return out


@pytest.mark.parametrize("path", CHAPTERS, ids=[p.stem for p in CHAPTERS])
def test_every_chapter_ends_with_three_checked_exercises(path):
    notebook = nbformat.read(path, as_version=4)
    found = exercises(notebook)
    assert len(found) >= 3, f"{path.name}: {len(found)} exercises"
    for question, given, solution, check in found:
        assert question.cell_type == "markdown" and question.source.startswith("**Exercise")
        assert "solution" in tags(solution) and "check" in tags(check), question.source[:40]
        name = re.search(r"answer_\d+_\d+", check.source).group()
        assert f'globals().get("{name}")' in check.source and f"{name} =" in solution.source
        assert not any(re.search(rf"\b{name}\b", g.source) for g in given), f"{name}: given cells must not answer"
    assert notebook.cells.index(found[0][0]) > max(i for i, c in enumerate(notebook.cells)
                                                   if c.cell_type == "markdown" and c.source.startswith("## Summary"))


@pytest.mark.parametrize("path", CHAPTERS, ids=[p.stem for p in CHAPTERS])
def test_a_student_copy_holds_no_solution_code_and_no_output(path):
    notebook = nbformat.read(path, as_version=4)
    lines = solution_lines(notebook)
    copy = student_copy(notebook)
    assert lines and solution_lines(copy) == set()
    assert all(not c.source for c in copy.cells if "solution" in tags(c))
    left = {line.strip() for c in copy.cells for line in c.source.splitlines()}
    assert sorted(line for line in lines if line in left) == []
    assert all(c.outputs == [] and c.execution_count is None for c in copy.cells if c.cell_type == "code")
    assert len(copy.cells) == len(notebook.cells) and solution_lines(notebook) == lines   # the original is kept


def test_write_student_copies_writes_every_notebook(tmp_path):
    written = write_student_copies(NOTEBOOKS, tmp_path / "student")
    assert [p.name for p in written] == sorted(p.name for p in NOTEBOOKS.glob("*.ipynb"))
    for path in written:
        notebook = json.loads(path.read_text(encoding="utf-8"))
        assert all(not c.get("outputs") for c in notebook["cells"] if c["cell_type"] == "code")
    with pytest.raises(FileNotFoundError, match="no notebooks"):
        write_student_copies(tmp_path / "empty", tmp_path / "out")


def test_a_student_copy_runs_to_its_end_and_every_check_is_not_yet_answered(tmp_path, monkeypatch):
    copy = write_student_copies_of_one(tmp_path)
    monkeypatch.setenv(FIGURES_DIR_VARIABLE, str(tmp_path / "figures"))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])))
    NotebookClient(copy, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}).execute()
    checks = [c for c in copy.cells if "check" in tags(c)]
    printed = ["".join(o.get("text", "") for o in c.outputs if o.output_type == "stream") for c in checks]
    names = [re.search(r"answer_\d+_\d+", c.source).group() for c in checks]
    assert len(checks) >= 3 and printed == [f"{name}: not yet answered\n" for name in names]
    assert not [o for c in copy.cells for o in c.get("outputs", []) if o.output_type == "error"]


def write_student_copies_of_one(tmp_path):
    path = tmp_path / EXECUTED
    nbformat.write(student_copy(nbformat.read(NOTEBOOKS / EXECUTED, as_version=4)), path)
    return nbformat.read(path, as_version=4)
