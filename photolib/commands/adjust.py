"""``python -m photolib adjust PROJECT.json``: the simultaneous adjustment of a project file.

Checks the output paths and reads and validates the ``photolib-project``
file (every error at once, exit code 2) before anything is computed, runs
the bundle adjustment with its relative control (photolib.simultaneous.bundle), writes
the requested outputs (``--report`` Markdown, ``--out`` JSON, ``--figures``
PNGs; ``-`` is standard output), all of them or none, and then prints the
report.  A failure of the computation is a clean message naming what
failed, exit code 1.
"""
import argparse
import gc
import sys
import time
import traceback

import numpy as np

from ..cli import BROKEN_PIPE, say, silence_stdout
from ..project.checks import ProjectError
from ..project.adjustment import adjust_project, needs_approximations
from ..project.files import collection_paused, format_json_chunks, read_project
from ..project.outputs import STDOUT, OutputError, plan_outputs, write_planned
from ..report.bundle import stalled
from ..report.review import project_report, project_result
from ..report.snooping import snoop

HELP = "adjust a project file (bundle with relative control); report, --out JSON, --figures"

#: numpy and arithmetic failures that are reported with their context, never bare
NUMERICAL_ERRORS = (np.linalg.LinAlgError, IndexError, FloatingPointError, ZeroDivisionError, OverflowError)


def add_arguments(parser):
    parser.add_argument("project", help="photolib-project JSON file (see docs/project-format.md)")
    parser.add_argument("--snoop", action="store_true",
                        help="iterative data snooping: remove the largest |w| beyond its critical value, re-adjust, "
                             "repeat until none is left; the report lists each removal")
    add_output_arguments(parser)


def add_output_arguments(parser):
    """The output options shared by ``adjust`` and ``orient``."""
    parser.add_argument("--report", metavar="FILE", help="write the report as Markdown (- for standard output)")
    parser.add_argument("--out", metavar="FILE", help="write the results as JSON, same ids as the input "
                                                      "(- for standard output)")
    parser.add_argument("--figures", metavar="DIR", help="write PNG figures into this folder")
    parser.add_argument("--html", metavar="FILE", help="write the report as one self-contained HTML page with "
                                                       "the figures embedded, readable offline")
    parser.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")
    parser.add_argument("-v", "--verbose", action="store_true",
                        help="also print each step as it starts, with the time since the start (stderr)")
    parser.add_argument("--traceback", action="store_true", help=argparse.SUPPRESS)   # for bug reports


def note(quiet, text):
    """A progress line on stderr unless quiet (an unusable stderr is ignored)."""
    if not quiet:
        say(text)


def progress_printer(quiet):
    """A callback printing one line per iteration to stderr (None when quiet)."""
    if quiet:
        return None
    start = time.perf_counter()

    def progress(entry):
        sigma0 = entry.get("sigma0", float("nan"))
        note(False, f"  iteration {entry.get('iteration', '?'):>3}: largest correction "
                    f"{entry.get('max_correction', float('nan')):.3e}, s0 {sigma0:.4f} "
                    f"({time.perf_counter() - start:.1f} s)")
    return progress


def fail(source, what, exc, show_traceback=False, context=""):
    """Print a clean failure message (and the traceback on request); return exit code 1.

    A numpy or arithmetic failure (:data:`NUMERICAL_ERRORS`) or running out
    of memory is named as such, with ``context`` (what was being computed).
    """
    if show_traceback:
        traceback.print_exc()
    where = f" while {context}" if context else ""
    if isinstance(exc, MemoryError):
        say(f"{source}: {what} failed: out of memory{where}")
    elif isinstance(exc, NUMERICAL_ERRORS) and not _is_photolib_error(exc):
        say(f"{source}: {what} failed{where}: the linear algebra broke down ({type(exc).__name__}: {exc}); "
            "the geometry is degenerate (points on one line, coincident camera stations, a photo seeing too "
            "few points) or the standard deviations are extreme. Run with --traceback to report it.")
    else:
        name = "" if isinstance(exc, ValueError) else f" ({type(exc).__name__})"
        say(f"{source}: {what} failed{name}{where}: {exc}")
    return 1


def _is_photolib_error(exc):
    return type(exc).__module__.startswith("photolib")


def read_input(reader, source, show_traceback=False):
    """(the validated file, None) or (None, exit code 2) after printing why it cannot be used.

    Validation reports every problem as a ProjectError; anything else it
    raises (a bug, or memory) is still a clean message and exit code 2.
    """
    try:
        return reader(source), None
    except ProjectError as exc:
        say(str(exc))
    except (RecursionError, MemoryError) as exc:
        say(f"{source}: the file is too large or too deeply nested to validate ({type(exc).__name__})")
    except Exception as exc:
        if show_traceback:
            traceback.print_exc()
        say(f"{source}: the file could not be validated ({type(exc).__name__}: {exc}); this is a bug in "
            "photolib's validation, please report it (run with --traceback)")
    return None, 2


def plan(args, source):
    """The checked outputs of ``args`` (photolib.project.outputs.plan_outputs); OutputError when unusable."""
    return plan_outputs({"--report": args.report, "--out": args.out, "--html": args.html}, figures=args.figures,
                        protect=[source])


def usage_error(exc):
    say(f"error: {exc}")
    return 2


def collect_outputs(plan_, report, result_dict, figures):
    """({option: content}, {figure name: PNG bytes}) of the outputs planned."""
    contents = {}
    if "--report" in plan_.files:
        contents["--report"] = report.to_markdown()
    if "--out" in plan_.files:                 # a file gets the text in pieces: no second copy of a large result
        pieces = format_json_chunks(result_dict())
        contents["--out"] = "".join(pieces) if plan_.files["--out"] == STDOUT else list(pieces)
    drawn = figures() if plan_.figures is not None or "--html" in plan_.files else {}
    if "--html" in plan_.files:
        contents["--html"] = report.to_html(drawn)
    return contents, (drawn if plan_.figures is not None else {})


def write_all(source, plan_, contents, figures, args):
    """Write the planned files all together, then print to standard output; the exit code."""
    try:
        written = write_planned(plan_, contents, figures)
    except OSError as exc:
        say(f"{source}: could not write the outputs (none was written): {exc}")
        return 1
    for path in written:
        note(args.quiet, f"wrote {path}")
    return 0


def print_stdout(text):
    """Write ``text`` to standard output; the exit code (0, 141 when its reader is gone, 1 when it fails).

    Characters the terminal cannot encode are written as backslash escapes.
    """
    stream = sys.stdout
    if stream is None:                         # started with standard output closed
        return 0
    encoding = getattr(stream, "encoding", None) or "utf-8"
    try:
        stream.write(text.encode(encoding, "backslashreplace").decode(encoding))
        stream.flush()
    except BrokenPipeError:
        silence_stdout()
        return BROKEN_PIPE
    except OSError as exc:
        say(f"could not print to standard output: {exc.strerror or exc}")
        return 1
    return 0


def finish(source, plan_, report, contents, figures, args):
    """Write the files, then the standard-output part: the report, or the ``-`` output instead of it."""
    code = write_all(source, plan_, contents, figures, args)
    if code:
        return code
    option = plan_.to_stdout
    if option is not None:
        return print_stdout(contents[option])
    return 0 if args.quiet else print_stdout(report.to_text())


class Stage:
    """The step being computed (``text``, named when it fails); printed as it starts when verbose."""

    def __init__(self, verbose=False):
        self.verbose, self._text, self._start = verbose, "", time.perf_counter()

    @property
    def text(self):
        return self._text

    @text.setter
    def text(self, value):
        self._text = value
        if self.verbose and value:
            say(f"  [{time.perf_counter() - self._start:7.2f} s] {value}")


def run_file(args, source, reader, what, describe, solve, outputs_of):
    """The run of ``adjust`` and ``orient``: plan the outputs, read, solve, report, write; the exit code.

    ``describe(data)`` is the opening note; ``solve(data, stage)`` returns
    (result, closing note) and keeps ``stage.text`` on the step it is at (named
    when ``what`` fails); ``outputs_of(data, result)`` returns the report and
    the thunks of the result dict and of the figures (photolib.report).
    """
    try:
        outputs = plan(args, source)
    except OutputError as exc:
        return usage_error(exc)
    data, code = read_input(reader, source, args.traceback)
    if data is None:
        return code
    gc.freeze()                       # the file's objects live to the end: later collections need not visit them
    try:
        return _solve_and_write(args, source, data, what, describe, solve, outputs_of, outputs)
    finally:
        gc.unfreeze()


def _solve_and_write(args, source, data, what, describe, solve, outputs_of, outputs):
    """The part of :func:`run_file` after the file is read: solve, report, write; the exit code."""
    note(args.quiet, describe(data))
    stage = Stage(verbose=getattr(args, "verbose", False) and not args.quiet)
    try:
        result, done = solve(data, stage)
    except Exception as exc:          # a valid file never crashes the program: report and exit 1
        return fail(source, what, exc, args.traceback, stage.text)
    note(args.quiet, done)
    try:
        with collection_paused():     # a line per point and per photo coordinate: millions of objects
            report, result_dict, figures = outputs_of(data, result)
            contents, figures = collect_outputs(outputs, report, result_dict, figures)
    except Exception as exc:
        return fail(source, "the report", exc, args.traceback, "writing the report and figures")
    return finish(source, outputs, report, contents, figures, args)


def _bundle_figures(project, result):
    """The ``--figures`` PNGs; matplotlib is imported only when they are asked for (0.25 s)."""
    from ..report.figures import bundle_figures
    return bundle_figures(project, result)


def run(args):
    source = args.project

    def describe(project):
        return (f"adjusting {source}: {len(project.photos)} photos, {len(project.points)} points, "
                f"{len(project.photo_coordinates)} photo coordinates, {len(project.control)} control items")

    def solve(project, stage):
        start = time.perf_counter()

        def step(text):
            stage.text = text
            if text.startswith("finding the approximations"):
                note(args.quiet, "  finding approximations the paper's way: relative orientation of the best pair, "
                                 "resections and intersections into one block, then one absolute orientation of "
                                 "the whole block with all its control")
            elif text.startswith("adjusting") and needs_approximations(project):
                note(args.quiet, f"  approximations found ({time.perf_counter() - start:.1f} s); adjusting")

        if args.snoop:
            snooping = snoop(project, progress=progress_printer(args.quiet), stage=step)
            for r in snooping.removals:
                note(args.quiet, f"  data snooping removed {r.label} ({r.component}, w = {r.w:.2f} beyond "
                                 f"{r.critical:.2f})")
            result, start_report = snooping.result, snooping.start
        else:
            snooping = None
            result, start_report = adjust_project(project, progress_printer(args.quiet), step)
        return (result, start_report, snooping), (f"  converged in {result.iterations} iterations "
                                                  f"({time.perf_counter() - start:.1f} s)" + _stalled_words(result))

    def outputs_of(project, solved):
        result, start_report, snooping = solved
        if snooping is not None:
            project = snooping.project
        return (project_report(project, result, start_report, snooping),
                lambda: project_result(project, result, snooping), lambda: _bundle_figures(project, result))

    return run_file(args, source, read_project, "the adjustment", describe, solve, outputs_of)


def _stalled_words(result):
    return (", to the attainable precision: the corrections stopped decreasing above the tolerance"
            if stalled(result) else "")
