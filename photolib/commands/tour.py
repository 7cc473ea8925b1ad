"""``python -m photolib tour``: every paper case end to end on simulated data.

Each section is a module in photolib/tours/ with ``ORDER`` (int), ``TITLE``
and ``run(figures_dir) -> list of summary rows (dicts)``; the tour prints
each section, then one summary table of all rows.
"""
import importlib
from pathlib import Path
import pkgutil
import time

from .. import tours

# The tour's figures go to the ignored build/ folder: a run leaves the tracked figures/ alone
# (`make book-figures` passes --figures figures to refresh them on purpose).
DEFAULT_FIGURES = "build/figures"

HELP = "run every paper case on the embedded simulated data; figures into build/figures/"


def add_arguments(parser):
    parser.add_argument("--figures", default=DEFAULT_FIGURES,
                        help=f"folder for the figures (default: {DEFAULT_FIGURES}, ignored by git)")
    parser.add_argument("--only", default=None, help="run only sections whose module name contains this")


def _sections(only=None):
    names = [m.name for m in pkgutil.iter_modules(tours.__path__) if only is None or only in m.name]
    modules = [importlib.import_module(f"{tours.__name__}.{name}") for name in names]
    return sorted(modules, key=lambda m: m.ORDER)


def run(args):
    import matplotlib
    matplotlib.use("Agg")
    figures = Path(args.figures)
    figures.mkdir(parents=True, exist_ok=True)
    summary, failed = [], []
    for section in _sections(args.only):
        print(f"\n=== {section.TITLE} ===")
        start = time.perf_counter()
        try:
            rows = section.run(figures)
        except Exception as exc:  # a section's failure is reported, the tour goes on
            print(f"FAILED: {type(exc).__name__}: {exc}")
            failed.append(section.TITLE)
            continue
        for row in rows:
            summary.append({"section": section.TITLE, **row})
        print(f"({time.perf_counter() - start:.1f} s)")
    print("\n=== Summary ===")
    for title in dict.fromkeys(row["section"] for row in summary):
        print(f"\n{title}")
        print(format_rows([{k: v for k, v in row.items() if k != "section"}
                           for row in summary if row["section"] == title]))
    if failed:
        print(f"\n{len(failed)} section(s) failed: {', '.join(failed)}")
        return 1
    return 0


def format_rows(rows):
    """Fixed-width table of dict rows (union of keys, in first-seen order)."""
    if not rows:
        return "(no rows)"
    keys = list(dict.fromkeys(k for r in rows for k in r))
    cells = [keys] + [[str(r.get(k, "")) for k in keys] for r in rows]
    widths = [max(len(c[i]) for c in cells) for i in range(len(keys))]
    lines = ["  ".join(c[i].ljust(widths[i]) for i in range(len(keys))).rstrip() for c in cells]
    lines.insert(1, "-" * max(len(l) for l in lines))
    return "\n".join(lines)
