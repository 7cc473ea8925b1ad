"""Calls of the generated Eq. (1) and seconds of the sequential system, before and after batching it.

    .venv/bin/python benchmarks/sequential.py [--before 8569788] [--repeats 5] [--large-repeats 1]

Rows:

* the approximations of ``examples/surface.json`` and
  ``examples/surface_control_points.json`` (the bundle's initial values with
  the given approximations dropped: relative orientation, resections,
  intersections and one sequential absolute orientation of the whole block);
* a larger sequential case: the general absolute orientation of the lander
  model (photolib.simulation.stereo, seed 0, model sigma 1e-3) with 18 control
  items of ten kinds whose lines carry 50 points each (485 model points, 399
  of them on control items; about 730 conditions).

Columns, for the tree at ``--before`` (default 8569788, the per-instance
code the architecture review profiled: one generated call per instance) and
for this working tree: calls of the generated functions of
photolib.generated.sequential (Eq. (1) ``absolute_control`` and its
increment form) and wall-clock seconds (best of ``--repeats``, of
``--large-repeats`` for the larger case).  Each tree runs in its own interpreter; the
old one is taken from git (``git archive``) into a temporary folder.
"""
import argparse
import collections
import json
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
PROJECTS = ("surface.json", "surface_control_points.json")
LARGE_LINE_POINTS = 50
LARGE_EXTRA_ITEMS = ("deck_edge_x", "deck_edge_y", "leg_2", "leg_3", "leg_4")


def _count_calls(counts):
    """Wrap every generated sequential function wherever a loaded photolib module holds it."""
    import photolib.generated.sequential as generated
    originals = {value: name for name, value in vars(generated).items()
                 if callable(value) and getattr(value, "__module__", "") == generated.__name__}

    def counted(function, name):
        def call(*args, **kwargs):
            counts[name] += 1
            return function(*args, **kwargs)
        return call

    wrapped = {function: counted(function, name) for function, name in originals.items()}
    for name, module in list(sys.modules.items()):
        if name.startswith("photolib") and module is not None:
            for attr, value in list(vars(module).items()):
                if callable(value) and value in wrapped:
                    setattr(module, attr, wrapped[value])


def _imports():
    """(read_project, to_bundle, stereo_model, surface_scene, absolute_orientation, control names) of either tree."""
    try:
        from photolib.project.files import read_project
        from photolib.project.convert import to_bundle
        from photolib.simulation.stereo import stereo_model, surface_scene
        from photolib.sequential.absolute_orientation import absolute_orientation
    except ImportError:                 # the flat package before the redesign
        from photolib.project import read_project, to_bundle
        from photolib.simulate import stereo_model, surface_scene
        from photolib.absolute_orientation import absolute_orientation
    from photolib.commands.simulate import MODEL_SURFACE_CONTROL
    return read_project, to_bundle, stereo_model, surface_scene, absolute_orientation, MODEL_SURFACE_CONTROL


def _strip(bundle):
    """Drop the given approximations (weighted ones stay), as benchmarks/approximations.py does."""
    for p in bundle.photos.values():
        if p["sigma"] is None:
            p["exterior"] = None
    for q in bundle.points.values():
        if q["sigma"] is None:
            q["approximate"] = None


def measure(tree, repeats, large_repeats):
    """{row: {"calls": calls of Eq. (1) in one run, "seconds": best wall-clock time}} of the tree."""
    sys.path.insert(0, tree)
    read_project, to_bundle, stereo_model, surface_scene, absolute_orientation, control = _imports()
    counts = collections.Counter()
    _count_calls(counts)

    def approximations(path):
        project = read_project(path)

        def run():
            bundle = to_bundle(project)
            _strip(bundle)
            bundle.initial_values()
        return run

    model = stereo_model(0, 1e-3, scene=surface_scene(0, line_points=LARGE_LINE_POINTS))
    items = [i for i in model.items if i.name in set(control) | set(LARGE_EXTRA_ITEMS)]
    rows = {f"approximations {name}": approximations(os.path.join(tree, "examples", name)) for name in PROJECTS}
    large = f"absolute orientation, {len(items)} items, {len(model.model_points)} model points"
    rows[large] = lambda: absolute_orientation(model, items)
    out = {}
    for row, run in rows.items():
        best, calls = float("inf"), None
        for _ in range(large_repeats if row == large else repeats):
            counts.clear()
            start = time.perf_counter()
            run()
            best = min(best, time.perf_counter() - start)
            calls = sum(counts.values())
        out[row] = {"calls": calls, "seconds": best}
    return out


def _run_tree(tree, repeats, large_repeats):
    command = [sys.executable, os.path.abspath(__file__), "--tree", tree, "--repeats", str(repeats),
               "--large-repeats", str(large_repeats)]
    child = subprocess.run(command, capture_output=True, text=True, check=True, env={**os.environ, "MPLBACKEND": "Agg"})
    return json.loads(child.stdout.strip().splitlines()[-1])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", default="8569788", help="git revision of the per-instance code")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--large-repeats", type=int, default=1)
    parser.add_argument("--tree", help=argparse.SUPPRESS)       # internal: measure this tree, print JSON
    args = parser.parse_args(argv)
    if args.tree:
        print(json.dumps(measure(args.tree, args.repeats, args.large_repeats)))
        return
    with tempfile.TemporaryDirectory() as old:
        archive = subprocess.run(["git", "-C", ROOT, "archive", args.before], capture_output=True, check=True)
        subprocess.run(["tar", "-x", "-C", old], input=archive.stdout, check=True)
        before = _run_tree(old, args.repeats, args.large_repeats)
    after = _run_tree(os.path.abspath(ROOT), args.repeats, args.large_repeats)
    print(f"{'':<52} {'before (' + args.before + ')':>24} {'after (this tree)':>24}")
    print(f"{'row':<52} {'Eq. (1) calls':>13} {'seconds':>10} {'Eq. (1) calls':>13} {'seconds':>10} {'speed-up':>9}")
    for row in after:
        b, a = before[row], after[row]
        print(f"{row:<52} {b['calls']:>13} {b['seconds']:>10.3f} {a['calls']:>13} {a['seconds']:>10.3f} "
              f"{b['seconds'] / a['seconds']:>8.1f}x")


if __name__ == "__main__":
    main()
