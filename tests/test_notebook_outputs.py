"""The book's stored outputs hold nothing that depends on the machine that ran it.

nbval compares every stored text output of every notebook character by
character.  A value at round-off level (1.5e-12, 2.4e-18 m, a net rotation of
9.4e-08 rad at the convergence tolerance) changes with the CPU and the BLAS
kernel, so a book that stores one fails its own test on a student's laptop.
This test reads only the .ipynb JSON (no kernel) and fails on:

* **tiny numbers printed as values** -- a number token with 0 < |x| < 1e-6
  (decimal ``0.0000003`` or scientific ``3e-07``, ``1.5e-12``) in a stored
  text output, unless the text just before it (spaces, quotes, ``:``, ``=``
  and ``(`` ignored) ends with a bound word: ``<``, ``<=``, ``≤``, ``below``,
  ``at most``, ``under``, ``less than``, ``smaller than``, ``within``,
  ``tolerance``, ``tol``, ``limit``, ``sigma``, ``σ`` (the last ones name a
  chosen input, not a computed value).  The cell prints the bound it asserts
  (``net rotation < 1e-6 rad``) instead of the value.  Exact zeros pass;
* **negative zeros** -- ``-0.``, ``-0.000``, ``-0e+00``: a tiny negative
  value rounded away, whose sign flips with round-off;
* **repr-length numbers** -- a decimal or scientific token with 12 or more
  significant digits (``0.30000000000000004``): the last digits are round-off.
  A line that prints an exception (``ControlError: ... got 3.141592653589793``)
  echoes an input as given and is exempt from this rule only;
* **memory addresses** -- ``0x`` followed by six or more hex digits;
* **paths into a figures folder** (``../figures/x.png``): the book's figures
  go to build/figures/ under nbval and to figures/ under ``make book-figures``,
  so a printed path would differ; notebooks print the file name only;
* **figure reprs without their image** -- a ``<Figure size ...>`` text that
  is not the text/plain fallback of a displayed PNG (a Figure returned by the
  cell's last expression or printed): end the cell with ``plt.show()`` or ``;``;
* **figures without ``%matplotlib inline``** -- a notebook that displays
  matplotlib figures must select the inline backend in its first code cell,
  or with MPLBACKEND=Agg the figures are not shown and nbval fails;
* **stored errors** and **code cells never executed** (no execution count).

Scanned: stream text, and the ``text/plain`` and ``text/markdown`` parts of
display data and execute results (the parts nbval compares).  The notebooks'
sources must not name a figures folder themselves: they use
:func:`photolib.plots.common.book_figures_dir`.
"""
import json
import re
from pathlib import Path

import pytest

NOTEBOOKS = sorted((Path(__file__).resolve().parent.parent / "notebooks").glob("*.ipynb"))
TINY = 1e-6
BOUND_WORDS = ("<", "<=", "≤", "below", "at most", "under", "less than", "smaller than",
               "within", "tolerance", "tol", "tol=", "limit", "sigma", "σ")
NUMBER = re.compile(r"(?<![\w.])-?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?(?![\w.])")
ADDRESS = re.compile(r"0x[0-9a-fA-F]{6,}")
FIGURE_REPR = re.compile(r"<Figure size [^>]*>")
FOLDER_PATH = re.compile(r"\bfigures/")
HARD_CODED_FIGURES = re.compile(r"/\s*[\"']figures[\"']|[\"'](\.\./)?figures/?[\"']")
INLINE = re.compile(r"^%matplotlib inline\s*$", re.MULTILINE)
REPR_DIGITS = 12
SCANNED_MIME = ("text/plain", "text/markdown")
EXCEPTION_LINE = re.compile(r"\s*[A-Z]\w*(Error|Exception|Warning): ")


def _text(value):
    return "".join(value) if isinstance(value, list) else str(value)


def output_texts(cell):
    """The stored texts of one code cell that nbval compares."""
    for output in cell.get("outputs", []):
        if output["output_type"] == "stream":
            yield _text(output.get("text", ""))
        elif output["output_type"] in ("display_data", "execute_result"):
            for mime in SCANNED_MIME:
                if mime in output.get("data", {}):
                    yield _text(output["data"][mime])


def _bounded(prefix):
    prefix = prefix.lower().rstrip(" '\":=(")
    return any(prefix.endswith(word) for word in BOUND_WORDS)


def _in_error_message(text, position):
    line = text[text.rfind("\n", 0, position) + 1:position]
    return EXCEPTION_LINE.match(line) is not None


def _significant_digits(token):
    mantissa = re.split(r"[eE]", token.lstrip("-"))[0]
    return len(mantissa.replace(".", "").lstrip("0"))


def problems_in_text(text):
    """The round-off-dependent tokens in one output text, as short descriptions."""
    found = []
    for match in NUMBER.finditer(text):
        token = match.group()
        value = float(token)
        if token.startswith("-") and value == 0.0:
            found.append(f"negative zero {token!r}")
        elif 0.0 < abs(value) < TINY and not _bounded(text[max(0, match.start() - 20):match.start()]):
            found.append(f"round-off-level value {token!r} not printed as a bound")
        elif (("." in token or "e" in token.lower()) and _significant_digits(token) >= REPR_DIGITS
              and not _in_error_message(text, match.start())):
            found.append(f"repr-length number {token!r}")
    found += [f"memory address {m.group()!r}" for m in ADDRESS.finditer(text)]
    found += [f"a path into a figures folder ({m.group()!r}): it differs between nbval and make book-figures"
              for m in FOLDER_PATH.finditer(text)]
    return found


def _is_displayed_figure(output):
    data = output.get("data", {})
    return "image/png" in data and FIGURE_REPR.match(_text(data.get("text/plain", ""))) is not None


def _figure_reprs(output):
    """``<Figure size ...>`` texts of one output that are not the fallback of a displayed image."""
    if _is_displayed_figure(output):
        return []
    text = _text(output.get("text", "")) + "".join(_text(v) for k, v in output.get("data", {}).items()
                                                 if k.startswith("text/"))
    return FIGURE_REPR.findall(text)


def problems_in_notebook(notebook):
    """['cell N: problem', ...] for one notebook; N is the index in the notebook's list of cells."""
    found = []
    code_cells = [(i, c) for i, c in enumerate(notebook["cells"]) if c["cell_type"] == "code"]
    for index, cell in code_cells:
        if "".join(cell["source"]).strip() and cell.get("execution_count") is None:
            found.append(f"cell {index}: never executed")
        for output in cell.get("outputs", []):
            if output["output_type"] == "error":
                found.append(f"cell {index}: stored error {output.get('ename')}")
            found += [f"cell {index}: figure repr {r!r} without its image (end the cell with plt.show() or ';')"
                      for r in _figure_reprs(output)]
        for text in output_texts(cell):
            found += [f"cell {index}: {p}" for p in problems_in_text(text)]
    shows_figures = any(_is_displayed_figure(o) for _, c in code_cells for o in c.get("outputs", []))
    if shows_figures and not INLINE.search("".join(code_cells[0][1]["source"])):
        found.append(f"cell {code_cells[0][0]}: the notebook shows figures but its first code cell does not "
                     "select '%matplotlib inline' (with MPLBACKEND=Agg they would not be shown)")
    return found


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_stored_outputs_are_machine_independent(path):
    problems = problems_in_notebook(json.loads(path.read_text(encoding="utf-8")))
    assert not problems, f"{path.name}:\n  " + "\n  ".join(problems)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_figures_go_where_book_figures_dir_says(path):
    # a hard-coded figures folder would make nbval rewrite the tracked figures/
    notebook = json.loads(path.read_text(encoding="utf-8"))
    sources = ["".join(c["source"]) for c in notebook["cells"] if c["cell_type"] == "code"]
    assert not [s for s in sources if HARD_CODED_FIGURES.search(s)], f"{path.name} names a figures folder itself"


def test_the_book_is_scanned():
    assert len(NOTEBOOKS) >= 16


@pytest.mark.parametrize("text", [
    "net rotation 9.4e-08 rad", "redundancy number 1.5e-12, residual 2.4e-18 m",
    "[ 1. -0.  0.]", "difference 0.0000002", "x = 0.30000000000000004",
    "<photolib.Thing object at 0x7f3a2b4c5d60>", "written to ../figures/a.png",
])
def test_the_scan_catches(text):
    assert problems_in_text(text)


@pytest.mark.parametrize("text", [
    "net rotation < 1e-06 rad", "residual below 1e-9 m", "|x| <= 2e-12", "orthogonality ≤ 1e-15",
    "s0 = 1.0432, scale 0.99987", "[ 1.  0.  0.]", "seed 19700301", "sigma 5e-07 m", "0e+00",
    "{'tolerance': 1e-08}", "ControlError: an angle must lie strictly between 0 and pi, got 3.141592653589793",
    "a.png", "<Figure size 800x600 with 1 Axes>",
])
def test_the_scan_passes(text):
    assert not problems_in_text(text)


def _code_cell(source, outputs=(), count=1):
    return {"cell_type": "code", "source": [source], "execution_count": count, "outputs": list(outputs)}


FIGURE_OUTPUT = {"output_type": "display_data", "metadata": {},
                 "data": {"image/png": "iVBORw0KGgo=", "text/plain": ["<Figure size 800x600 with 1 Axes>"]}}


def test_unexecuted_cells_and_errors_are_caught():
    notebook = {"cells": [_code_cell("x = 1", count=None),
                          _code_cell("1 / 0", [{"output_type": "error", "ename": "ZeroDivisionError"}])]}
    assert problems_in_notebook(notebook) == ["cell 0: never executed", "cell 1: stored error ZeroDivisionError"]


def test_figures_need_matplotlib_inline_and_their_image():
    shown = {"cells": [_code_cell("import matplotlib.pyplot as plt"), _code_cell("plt.plot([1])", [FIGURE_OUTPUT])]}
    assert any("%matplotlib inline" in p for p in problems_in_notebook(shown))
    shown["cells"][0] = _code_cell("%matplotlib inline\nimport matplotlib.pyplot as plt")
    assert problems_in_notebook(shown) == []
    bare_repr = {"output_type": "execute_result", "metadata": {}, "execution_count": 1,
                 "data": {"text/plain": ["<Figure size 640x480 with 1 Axes>"]}}
    shown["cells"].append(_code_cell("fig", [bare_repr]))
    assert any("figure repr" in p for p in problems_in_notebook(shown))


def test_book_figures_go_to_build_unless_asked(monkeypatch, tmp_path):
    from photolib.plots.common import FIGURES_DIR_VARIABLE, book_figures_dir
    monkeypatch.delenv(FIGURES_DIR_VARIABLE, raising=False)
    assert book_figures_dir() == Path("..") / "build" / "figures"
    assert book_figures_dir(tmp_path) == tmp_path / "build" / "figures"
    monkeypatch.setenv(FIGURES_DIR_VARIABLE, str(tmp_path / "figures"))
    assert book_figures_dir() == tmp_path / "figures"


def test_the_tour_writes_its_figures_into_build_by_default():
    import argparse
    from photolib.commands import tour
    parser = argparse.ArgumentParser()
    tour.add_arguments(parser)
    assert Path(parser.parse_args([]).figures) == Path("build") / "figures"


def test_save_figure_without_a_folder_writes_into_build(monkeypatch, tmp_path):
    import matplotlib.pyplot as plt
    from photolib.plots.common import FIGURES_DIR_VARIABLE, save_figure
    monkeypatch.delenv(FIGURES_DIR_VARIABLE, raising=False)
    monkeypatch.chdir(tmp_path)
    fig = plt.figure()
    try:
        assert save_figure(fig, "check") == Path("build") / "figures" / "check.png"
    finally:
        plt.close(fig)
    assert (tmp_path / "build" / "figures" / "check.png").is_file() and not (tmp_path / "figures").exists()
