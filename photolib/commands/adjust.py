"""``python -m photolib adjust PROJECT.json``: the simultaneous adjustment of a project file.

Reads and validates the ``photolib-project`` file (every error at once,
exit code 2), runs the bundle adjustment with its relative control
(photolib.bundle), prints the report and writes the requested outputs
(``--report`` Markdown, ``--out`` JSON, ``--figures`` PNGs), all of them
or none.  A failure of the computation is a clean message and exit code 1.
"""
import argparse
import inspect
import sys
import time
import traceback
from pathlib import Path

HELP = "adjust a project file (bundle with relative control); report, --out JSON, --figures"


def add_arguments(parser):
    parser.add_argument("project", help="photolib-project JSON file (see docs/project-format.md)")
    add_output_arguments(parser)


def add_output_arguments(parser):
    """The output options shared by ``adjust`` and ``orient``."""
    parser.add_argument("--report", metavar="FILE", help="write the report as Markdown")
    parser.add_argument("--out", metavar="FILE", help="write the results as JSON (same ids as the input)")
    parser.add_argument("--figures", metavar="DIR", help="write PNG figures into this folder")
    parser.add_argument("--quiet", action="store_true", help="print nothing but errors")
    parser.add_argument("--traceback", action="store_true", help=argparse.SUPPRESS)   # for bug reports


def progress_printer(quiet, stream=None):
    """A callback printing one line per iteration to stderr (None when quiet)."""
    if quiet:
        return None
    stream = stream or sys.stderr
    start = time.perf_counter()

    def progress(entry):
        sigma0 = entry.get("sigma0", float("nan"))
        print(f"  iteration {entry.get('iteration', '?'):>3}: largest correction "
              f"{entry.get('max_correction', float('nan')):.3e}, s0 {sigma0:.4f} "
              f"({time.perf_counter() - start:.1f} s)", file=stream, flush=True)
    return progress


def call_with_progress(function, progress, **kwargs):
    """``function(**kwargs)``, passing ``progress`` when the function accepts it."""
    if progress is not None and "progress" in inspect.signature(function).parameters:
        kwargs["progress"] = progress
    return function(**kwargs)


def fail(source, what, exc, show_traceback=False):
    """Print a clean failure message (and the traceback on request); return exit code 1."""
    if show_traceback:
        traceback.print_exc()
    name = "" if isinstance(exc, ValueError) else f" ({type(exc).__name__})"
    print(f"{source}: {what} failed{name}: {exc}", file=sys.stderr)
    return 1


def write_all(source, outputs, args):
    """Write {path: content} all together, never over the input file; exit code 0 or 1."""
    from ..project import write_outputs
    if not outputs:
        return 0
    try:
        written = write_outputs(outputs, protect=[source])
    except (OSError, ValueError) as exc:
        print(f"{source}: could not write the outputs (none was written): {exc}", file=sys.stderr)
        return 1
    if not args.quiet:
        for path in written:
            print(f"wrote {path}", file=sys.stderr)
    return 0


def collect_outputs(args, report, result_dict, figures):
    """{path: content} of the outputs asked for; figures a callable giving {name: PNG bytes}."""
    from ..project import format_json
    outputs = {}
    if args.report:
        outputs[args.report] = report.to_markdown()
    if args.out:
        outputs[args.out] = format_json(result_dict())
    if args.figures:
        for name, png in figures().items():
            outputs[str(Path(args.figures) / name)] = png
    return outputs


def needs_approximations(project):
    """True when a photo has no approximate exterior orientation or a point no approximate coordinates."""
    return any(p.exterior is None for p in project.photos) or any(q.approximate is None for q in project.points)


def run(args):
    from ..project import ProjectError, bundle_datum, read_project, to_bundle
    from ..report import bundle_figures, bundle_report, bundle_result_dict
    source = args.project
    try:
        project = read_project(source)
    except ProjectError as exc:
        print(exc, file=sys.stderr)
        return 2
    if not args.quiet:
        print(f"adjusting {source}: {len(project.photos)} photos, {len(project.points)} points, "
              f"{len(project.photo_coordinates)} photo coordinates, {len(project.control)} control items",
              file=sys.stderr)
    options = project.options
    start = time.perf_counter()
    start_report = None
    try:
        bundle = to_bundle(project)
        if needs_approximations(project):
            if not args.quiet:
                print("  finding approximations the paper's way: relative orientation of a pair, its "
                      "absolute orientation with the relative control, resection, intersection", file=sys.stderr)
            start_report = bundle.initial_values()
            if not args.quiet:
                print(f"  approximations found ({time.perf_counter() - start:.1f} s); adjusting", file=sys.stderr)
        result = call_with_progress(bundle.adjust, progress_printer(args.quiet),
                                    datum=bundle_datum(options["datum"]),
                                    max_iterations=options["max_iterations"], tolerance=options["tolerance"])
    except Exception as exc:          # a valid file never crashes the program: report and exit 1
        return fail(source, "the adjustment", exc, args.traceback)
    if not args.quiet:
        print(f"  converged in {result.iterations} iterations ({time.perf_counter() - start:.1f} s)",
              file=sys.stderr)
    try:
        report = bundle_report(project, result, start=start_report)
        outputs = collect_outputs(args, report, lambda: bundle_result_dict(project, result),
                                  lambda: bundle_figures(project, result))
    except Exception as exc:
        return fail(source, "the report", exc, args.traceback)
    if not args.quiet:
        sys.stdout.write(report.to_text())
    return write_all(source, outputs, args)
