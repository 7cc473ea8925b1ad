"""``python -m photolib import colmap MODEL_DIR --out PROJECT.json`` and ``import csv MEASUREMENTS.csv
--cameras CAMERAS.json --out PROJECT.json``: other tools' measurements as a photolib project.

(The module is not called ``import.py``: ``import`` is a Python keyword; ``NAME`` gives the
subcommand its name.)  ``colmap`` reads a COLMAP text model (photolib.project.colmap,
converted by photolib.project.colmap_convert); ``csv`` reads image measurements and a camera
block (photolib.project.csv_import).  The project is validated before it is written, and
written completely or not at all; a bad input exits 2 naming the file and line.
"""
import sys

from ..project.checks import ProjectError
from ..project.colmap import ColmapFileError, read_colmap
from ..project.colmap_convert import DEFAULT_PIXEL_PITCH, project_from_colmap
from ..project.csv_import import CsvFileError, project_from_csv
from ..project.files import format_json, load_json
from ..project.outputs import OutputError, plan_outputs, write_planned
from ..project.validate import validate_project

NAME = "import"
HELP = "write a project file from a COLMAP text model (import colmap) or CSV measurements (import csv)"


def add_arguments(parser):
    kinds = parser.add_subparsers(dest="kind", required=True, metavar="{colmap,csv}")
    colmap = kinds.add_parser("colmap", help="a COLMAP text model: cameras.txt, images.txt, points3D.txt",
                              description="Cameras, image poses (as approximations), 3-D points (as approximate "
                              "object points) and their 2-D points (as photo coordinates in pixels).")
    colmap.add_argument("model", help="folder of the COLMAP text model")
    colmap.add_argument("--out", required=True, help="project file to write (JSON; - for standard output)")
    colmap.add_argument("--sigma", type=float, default=1.0, help="standard deviation of a 2-D point in pixels "
                        "(default 1)")
    colmap.add_argument("--pixel-pitch", type=float, default=DEFAULT_PIXEL_PITCH,
                        help=f"mm per pixel (COLMAP knows no sensor size; default {DEFAULT_PIXEL_PITCH}: it "
                        "only sets the millimetres of the report)")
    table = kinds.add_parser("csv", help="image measurements (photo, point, x, y[, unit, sigma]) and a camera block",
                             description="Measurements as CSV with a header row (docs/project-format.md, "
                             "'Importing measurements'), cameras from a JSON file.")
    table.add_argument("measurements", help="CSV file: photo, point, x, y and optional unit, sigma")
    table.add_argument("--cameras", required=True, help="JSON file with units, cameras and photos")
    table.add_argument("--out", required=True, help="project file to write (JSON; - for standard output)")
    table.add_argument("--unit", default=None, help="unit of x, y when the CSV has no unit column "
                       "(px or the photo_length of the cameras file; default px)")
    table.add_argument("--sigma", type=float, default=None, help="standard deviation of x and y in their unit "
                       "when the CSV has no sigma column (default 1)")


def _project(args):
    if args.kind == "colmap":
        if not args.sigma > 0 or not args.pixel_pitch > 0:
            raise CsvFileError("--sigma and --pixel-pitch must be positive")
        return project_from_colmap(read_colmap(args.model), sigma=args.sigma, pixel_pitch=args.pixel_pitch)
    if args.sigma is not None and not args.sigma > 0:
        raise CsvFileError(f"--sigma must be positive, got {args.sigma}")
    return project_from_csv(args.measurements, load_json(args.cameras), cameras_source=args.cameras,
                            unit=args.unit, sigma=args.sigma)


def run(args):
    try:
        plan = plan_outputs({"--out": args.out})
    except OutputError as exc:
        print(f"import: error: {exc}", file=sys.stderr)
        return 2
    source = args.model if args.kind == "colmap" else args.measurements
    try:
        data = _project(args)
        validate_project(data, source=f"the project imported from {source}")
    except (ColmapFileError, CsvFileError) as exc:
        print(f"import {args.kind}: error: {exc}", file=sys.stderr)
        return 2
    except ProjectError as exc:           # an unreadable cameras file, or the imported project is not valid
        print(f"import {args.kind}: {exc}", file=sys.stderr)
        return 2
    text = format_json(data)
    if plan.to_stdout:
        sys.stdout.write(text)
        return 0
    try:
        write_planned(plan, {"--out": text})
    except OSError as exc:
        print(f"import: cannot write {args.out}: {exc.strerror or exc}", file=sys.stderr)
        return 1
    print(f"wrote {args.out}: {len(data.get('cameras', []))} cameras, {len(data['photos'])} photos, "
          f"{len(data['points'])} points, {len(data['photo_coordinates'])} photo coordinates", file=sys.stderr)
    return 0
