"""``python -m photolib orient MODEL.json``: the sequential absolute orientation of a model file.

Reads and validates the ``photolib-model`` file (exit code 2 on errors),
solves Eq. (1) X = s R x + C for the seven parameters from the relative
control (photolib.sequential.absolute_orientation), says which the control determines
and which are held, prints the report and writes the requested outputs,
all of them or none.  A failure of the computation exits with code 1.
"""
import time
from types import SimpleNamespace

from ..project.files import read_model
from ..report.orientation import orientation_report, orientation_result_dict
from ..sequential.absolute_orientation import absolute_orientation
from .adjust import add_output_arguments, run_file

HELP = "absolute orientation of a model file from relative control; report, --out JSON, --figures"


def add_arguments(parser):
    parser.add_argument("model", help="photolib-model JSON file (see docs/project-format.md)")
    add_output_arguments(parser)


def stereo_of(model):
    """The model as photolib.sequential.absolute_orientation takes it (model points, camera stations, sigma)."""
    points = {p.id: list(p.xyz) for p in model.model_points if not p.camera_station}
    cameras = {p.id: list(p.xyz) for p in model.model_points if p.camera_station}
    return SimpleNamespace(model_points=points, camera_stations=cameras, sigma=model.sigma)


def orient(model):
    """The OrientationResult of a validated :class:`photolib.project.format.ModelProject`."""
    return absolute_orientation(stereo_of(model), model.control, sigma=model.sigma, up=model.options.get("up"))


def _orientation_figures(model, result):
    """The ``--figures`` PNGs; matplotlib is imported only when they are asked for."""
    from ..report.figures import orientation_figures
    return orientation_figures(model, result)


def run(args):
    source = args.model

    def describe(model):
        return f"orienting {source}: {len(model.model_points)} model points, {len(model.control)} control items"

    def solve(model, stage):
        stage.text = f"solving Eq. (1) for the 7 parameters from {len(model.control)} control items"
        start = time.perf_counter()
        result = orient(model)
        return result, f"  solved in {result.iterations} iterations ({time.perf_counter() - start:.1f} s)"

    def outputs_of(model, result):
        return (orientation_report(model, result), lambda: orientation_result_dict(model, result),
                lambda: _orientation_figures(model, result))

    return run_file(args, source, read_model, "the absolute orientation", describe, solve, outputs_of)
