"""``python -m photolib export colmap RESULT.json DIR`` and ``export csv RESULT.json DIR``: results for other tools.

``colmap`` writes the adjusted model as a COLMAP text model (cameras.txt, images.txt,
points3D.txt; photolib.project.colmap_convert): the cameras and measurements of the project the
result came from (its ``source``, or ``--project``), the adjusted orientations and points of
the result.  Given a project instead of a result, it writes the project's approximations.
``csv`` writes points.csv, points.ply, photos.csv and residuals.csv (photolib.project.tables).
The files of one export are written all together or none; bad input exits 2.
"""
from pathlib import Path
import sys

from ..project.checks import ProjectError
from ..project.colmap import ColmapFileError, colmap_texts
from ..project.colmap_convert import colmap_from_project
from ..project.files import load_json, write_outputs
from ..project.format import PROJECT_FORMAT, RESULT_FORMAT
from ..project.outputs import OutputError
from ..project.tables import result_tables
from ..project.validate import validate_project

HELP = "write a result as a COLMAP text model (export colmap) or as CSV and PLY tables (export csv)"


class ExportError(ValueError):
    """Inputs that cannot be exported; the message says which and why."""


def add_arguments(parser):
    kinds = parser.add_subparsers(dest="kind", required=True, metavar="{colmap,csv}")
    colmap = kinds.add_parser("colmap", help="cameras.txt, images.txt, points3D.txt of the adjusted model",
                              description="The adjusted orientations and points with the project's cameras and "
                              "measurements, in COLMAP's text format.")
    colmap.add_argument("result", help="photolib-result (adjust --out) or photolib-project (its approximations)")
    colmap.add_argument("folder", help="folder to write the three files into (created if needed)")
    colmap.add_argument("--project", help="the project of the result (default: the result's 'source')")
    colmap.add_argument("--pixel-pitch", type=float, help="photo_length per pixel, for photos whose interior "
                        "orientation is in photo_length (COLMAP needs pixels)")
    colmap.add_argument("--image-size", type=int, nargs=2, metavar=("WIDTH", "HEIGHT"),
                        help="image size in pixels for those photos (default: the smallest that holds the "
                        "measurements)")
    table = kinds.add_parser("csv", help="points.csv, points.ply, photos.csv, residuals.csv",
                             description="The result's points (with sigma), photos (exterior orientation with "
                             "sigma) and residuals (with redundancy numbers and w) as tables.")
    table.add_argument("result", help="photolib-result (adjust --out)")
    table.add_argument("folder", help="folder to write the four files into (created if needed)")


def _project_path(result_path, result, given):
    if given:
        return Path(given)
    source = Path(str(result.get("source", "")))
    for candidate in (source, Path(result_path).parent / source):
        if str(source) and candidate.is_file():
            return candidate
    raise ExportError(f"{result_path}: its project {str(source)!r} is not found; give it with --project")


def _matches(project, result, where):
    for section in ("photos", "points"):
        ids = [str(p["id"]) for p in project[section]]
        got = [str(p["id"]) for p in result[section]]
        if sorted(ids) != sorted(got):
            missing = sorted(set(ids) ^ set(got))
            raise ExportError(f"{where}: the result's {section} are not the project's (e.g. {missing[:3]}): "
                              "give the project it came from with --project")


def _colmap_files(args):
    data = load_json(args.result)
    result = None
    if isinstance(data, dict) and data.get("format") == RESULT_FORMAT:
        if data.get("system") != "simultaneous":
            raise ExportError(f"{args.result}: a result of 'orient' has no photos to write")
        path = _project_path(args.result, data, args.project)
        result, data = data, load_json(path)
        validate_project(data, source=str(path))
        _matches(data, result, f"{args.result} and {path}")
    elif isinstance(data, dict) and data.get("format") == PROJECT_FORMAT:
        validate_project(data, source=str(args.result))
    else:
        raise ExportError(f"{args.result}: expected a photolib-result or a photolib-project file")
    if args.pixel_pitch is not None and not args.pixel_pitch > 0:
        raise ExportError(f"--pixel-pitch must be positive, got {args.pixel_pitch}")
    if args.image_size is not None and min(args.image_size) < 1:
        raise ExportError(f"--image-size must be positive, got {args.image_size}")
    return colmap_texts(colmap_from_project(data, result, args.pixel_pitch, args.image_size))


def _csv_files(args):
    data = load_json(args.result)
    if not isinstance(data, dict) or data.get("format") != RESULT_FORMAT or data.get("system") != "simultaneous":
        raise ExportError(f"{args.result}: expected the photolib-result of a bundle adjustment (adjust --out)")
    return result_tables(data)


def run(args):
    try:
        files = _colmap_files(args) if args.kind == "colmap" else _csv_files(args)
    except (ExportError, ColmapFileError, ProjectError) as exc:
        print(f"export {args.kind}: error: {exc}", file=sys.stderr)
        return 2
    folder = Path(args.folder)
    if folder.exists() and not folder.is_dir():
        print(f"export {args.kind}: error: {folder} exists and is not a folder", file=sys.stderr)
        return 2
    try:
        folder.mkdir(parents=True, exist_ok=True)
        write_outputs({folder / name: text for name, text in files.items()})
    except (OutputError, ValueError) as exc:
        print(f"export {args.kind}: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"export {args.kind}: cannot write into {folder}: {exc.strerror or exc}", file=sys.stderr)
        return 1
    print(f"wrote {', '.join(files)} into {folder}", file=sys.stderr)
    return 0
