"""Student copies of the book: every notebook with its worked solutions emptied and all outputs cleared.

``make student`` runs ``python -m photolib.book.student notebooks build/student``. In the copy a code cell
tagged ``solution`` keeps its id and tags but loses its source; every code cell loses its outputs and its
execution count. The exercise cells and the checks stay as they are: run on the copy, each check prints
"not yet answered" until the student sets the answer (photolib.book.exercises).
"""
import argparse
import copy
import sys
from pathlib import Path

import nbformat

SOLUTION = "solution"


def tags(cell):
    return cell.get("metadata", {}).get("tags", [])


def student_copy(notebook):
    """A copy of ``notebook`` (an nbformat NotebookNode) without solutions and outputs; the original is unchanged."""
    copied = copy.deepcopy(notebook)
    for cell in copied.cells:
        if cell.cell_type != "code":
            continue
        if SOLUTION in tags(cell):
            cell.source = ""
        cell.outputs = []
        cell.execution_count = None
        cell.metadata.pop("execution", None)          # the kernel's timing of the instructor's run
    return copied


def write_student_copies(source, target):
    """Write the student copy of every notebook in the folder ``source`` into ``target``; returns their paths."""
    source, target = Path(source), Path(target)
    notebooks = sorted(source.glob("*.ipynb"))
    if not notebooks:
        raise FileNotFoundError(f"student copies: no notebooks (*.ipynb) in {source}")
    target.mkdir(parents=True, exist_ok=True)
    written = []
    for path in notebooks:
        out = target / path.name
        nbformat.write(student_copy(nbformat.read(path, as_version=4)), out)
        written.append(out)
    return written


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m photolib.book.student", description=__doc__.splitlines()[0])
    parser.add_argument("source", help="folder of the instructor's notebooks (notebooks/)")
    parser.add_argument("target", help="folder for the student copies (build/student/)")
    args = parser.parse_args(argv)
    written = write_student_copies(args.source, args.target)
    print(f"{len(written)} student copies (solutions emptied, outputs cleared) in {args.target}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
