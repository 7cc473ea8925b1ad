"""Benchmark: the stages of the whole ``python -m photolib adjust`` command against its solve.

Seeded ring networks (photolib.simulation.mission.ring_mission: photos on a
ring looking inward, 4 known distances, a horizontal and a vertical plane
of relative control) of 50 x 5,000 and 100 x 20,000 (photos x points), and
below 16 photos (4 x 60, 8 x 400), where the ring's control is not seen
twice, the traverse of bundle_scaling.py (scene "benchmark", every kind of
relative control) are written as project files into a temporary folder, with approximations (the
truth perturbed by 1 mrad and 1 cm).  Each is then adjusted

* in-process, stage by stage, with the same functions the command calls
  (photolib.commands.adjust): read (the JSON parsed), validate, set up the
  bundle, approximations (only when the file has none), solve
  (Bundle.adjust), statistics (redundancy numbers, w-tests), write the
  result (the JSON result, the Markdown report; figures only with
  ``--figures``);
* as a subprocess ``python -m photolib adjust PROJECT --out R.json --report
  R.md --quiet`` for the wall time of the whole command and its peak memory
  (maximum resident set size, from os.wait4); the import is the wall time of
  ``python -m photolib adjust --help``.

The table gives the best of ``--repeats`` runs per stage (interleaved: each
repetition runs every network once), the whole command and the ratio
whole / solve.  OpenBLAS runs on one thread, as in bundle_scaling.py.

    python benchmarks/command_stages.py                        # 4x60, 8x400, 50x5000
    python benchmarks/command_stages.py --cases 4x60,100x20000 --repeats 1
    python benchmarks/command_stages.py --profile 50x5000      # cProfile of the whole command
    python benchmarks/command_stages.py --tree before=/tmp/old --tree after=.   # two trees, interleaved
"""
import argparse
import contextlib
import cProfile
import gc
import json
import os
import pstats
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CASES = ((4, 60), (8, 400), (50, 5000))          # 100x20000 on request (--cases), it takes minutes
STAGES = ("read", "validate", "setup", "approximations", "solve", "statistics", "write")
SEED = 0
RING_PHOTOS = 16          # fewer photos on the ring do not see its control twice: the traverse instead


def environment(root=ROOT):
    """The environment of the subprocesses: one BLAS thread, photolib from ``root``."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1", MPLBACKEND="Agg")
    env["PYTHONPATH"] = root + os.pathsep + env.get("PYTHONPATH", "")
    return env


def write_project(n_photos, n_points, folder, seed=SEED):
    """The ring network as a project file with approximations; its path and the number of image points."""
    import numpy as np

    from photolib.project.convert import project_from_mission, project_to_dict
    from photolib.project.files import write_json_atomic
    from photolib.simulation.mission import ring_mission, simulate_mission

    if n_photos >= RING_PHOTOS:
        mission = ring_mission(seed, n_photos=n_photos, n_points=n_points)
    else:
        mission = simulate_mission(seed, n_photos=n_photos, n_points=n_points, scene="benchmark")
    rng = np.random.default_rng(seed + 1)
    exterior = {p: mission.photos[p].exterior + rng.normal(0, [1e-3] * 3 + [1e-2] * 3) for p in mission.photo_ids}
    approximate = {q: x + rng.normal(0, 1e-2, 3) for q, x in mission.object_points.items()}
    project = project_from_mission(mission, title=f"ring {n_photos} x {n_points}", exterior=exterior,
                                   approximate=approximate)
    data = project_to_dict(project)
    path = os.path.join(folder, f"ring_{n_photos}x{n_points}.json")
    write_json_atomic(path, data)
    return path, mission.n_observations


def staged_run(path, folder):
    """Seconds per stage of the adjust command run in-process on ``path`` (see the module docstring).

    The outputs go through the command's own collect_outputs and write_planned (photolib.commands.adjust),
    with the result the command writes (bundle_result_sections where the tree has it).
    """
    from photolib.commands import adjust as command
    from photolib.project.convert import bundle_datum, to_bundle
    from photolib.project import files
    from photolib.project.files import load_json
    from photolib.project.outputs import plan_outputs, write_planned
    from photolib.project.validate import validate_project
    from photolib.report import bundle as report_bundle

    result_of = getattr(report_bundle, "bundle_result_sections", report_bundle.bundle_result_dict)
    times = {}
    clock = time.perf_counter
    paused = getattr(files, "collection_paused", contextlib.nullcontext)     # as read_project and run_file
    with paused():
        t = clock()
        data = load_json(path)
        times["read"] = clock() - t
        t = clock()
        project = validate_project(data, source=path)
        times["validate"] = clock() - t
    del data
    if paused is not contextlib.nullcontext:
        gc.freeze()
    t = clock()
    bundle = to_bundle(project)
    times["setup"] = clock() - t
    t = clock()
    if any(p.exterior is None for p in project.photos) or any(q.approximate is None for q in project.points):
        bundle.initial_values()
    times["approximations"] = clock() - t
    options = project.options
    t = clock()
    result = bundle.adjust(datum=bundle_datum(options["datum"]), max_iterations=options["max_iterations"],
                           tolerance=options["tolerance"], statistics=False)
    times["solve"] = clock() - t
    t = clock()
    result.statistics
    times["statistics"] = clock() - t
    t = clock()
    plan = plan_outputs({"--report": os.path.join(folder, "staged.md"), "--out": os.path.join(folder, "staged.json")})
    with paused():
        contents, figures = command.collect_outputs(plan, report_bundle.bundle_report(project, result),
                                                    lambda: result_of(project, result), lambda: {})
    write_planned(plan, contents, figures)
    times["write"] = clock() - t
    return times


def whole_command(path, folder, env):
    """(wall seconds, peak MB) of ``python -m photolib adjust`` as a subprocess."""
    command = [sys.executable, "-m", "photolib", "adjust", path, "--out", os.path.join(folder, "whole.json"),
               "--report", os.path.join(folder, "whole.md"), "--quiet"]
    start = time.perf_counter()
    process = subprocess.Popen(command, env=env, cwd=folder, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(process.pid, 0)
    wall = time.perf_counter() - start
    process.returncode = os.waitstatus_to_exitcode(status)
    error = process.stderr.read().decode()
    process.stderr.close()
    if process.returncode:
        raise RuntimeError(f"adjust {path} failed ({process.returncode}):\n{error}")
    return wall, usage.ru_maxrss / 1024.0


def import_time(env, repeats):
    """Best wall time of ``python -m photolib adjust --help`` less that of an empty interpreter."""
    def best(command):
        runs = []
        for _ in range(repeats):
            start = time.perf_counter()
            subprocess.run(command, env=env, cwd=tempfile.gettempdir(), stdout=subprocess.DEVNULL, check=True)
            runs.append(time.perf_counter() - start)
        return min(runs)
    return best([sys.executable, "-m", "photolib", "adjust", "--help"]) - best([sys.executable, "-c", "pass"])


def stage_case(path, folder):
    """One staged run in a fresh process (JSON of the stage times on stdout)."""
    print(json.dumps(staged_run(path, folder)))
    return 0


def run_cases(cases, repeats, trees):
    """{(tree, case): measurements}, {tree: import seconds}; the runs interleaved over trees and cases."""
    rows, imported = {}, {}
    with tempfile.TemporaryDirectory(prefix="photolib-stages-") as folder:
        paths = {case: write_project(*case, folder) for case in cases}
        for tree, root in trees.items():
            imported[tree] = import_time(environment(root), max(3, repeats))
            for case in cases:
                rows[tree, case] = {"image_points": paths[case][1], "runs": [], "whole": [], "peak": []}
        for _ in range(repeats):
            for case in cases:
                for tree, root in trees.items():
                    env, path, row = environment(root), paths[case][0], rows[tree, case]
                    staged = subprocess.run([sys.executable, os.path.abspath(__file__), "--stage", path, folder],
                                            env=env, cwd=folder, capture_output=True, text=True)
                    if staged.returncode:
                        raise RuntimeError(f"staged run of {path} ({tree}) failed:\n{staged.stderr}")
                    row["runs"].append(json.loads(staged.stdout.strip().splitlines()[-1]))
                    wall, peak = whole_command(path, folder, env)
                    row["whole"].append(wall)
                    row["peak"].append(peak)
                    print(f"  {tree} {case[0]} x {case[1]}: whole {wall:.2f} s, solve {row['runs'][-1]['solve']:.2f} s",
                          file=sys.stderr)
    return rows, imported


def format_table(rows, imported):
    header = ["tree", "photos x points", "image pts", "import"] + list(STAGES) + ["whole", "whole/solve", "peak MB"]
    lines = [header]
    for (tree, (n_photos, n_points)), row in sorted(rows.items(), key=lambda item: (item[0][1], item[0][0])):
        best = {s: min(r[s] for r in row["runs"]) for s in STAGES}
        whole = min(row["whole"])
        lines.append([tree, f"{n_photos} x {n_points}", str(row["image_points"]), f"{imported[tree]:.3f}"]
                     + [f"{best[s]:.3f}" for s in STAGES]
                     + [f"{whole:.3f}", f"{whole / best['solve']:.2f}", f"{max(row['peak']):.0f}"])
    widths = [max(len(line[k]) for line in lines) for k in range(len(header))]
    text = ["  ".join(c.rjust(w) for c, w in zip(line, widths)) for line in lines]
    text.insert(1, "-" * len(text[0]))
    return "\n".join(text) + ("\nseconds, best of the runs; import: `adjust --help` less an empty interpreter; "
                              "whole: the command as a subprocess (--out, --report, --quiet)")


def profile(case, env, top=30):
    """cProfile of the whole command (in-process, after the imports) on one network."""
    from photolib.cli import main
    with tempfile.TemporaryDirectory(prefix="photolib-stages-") as folder:
        path, _ = write_project(*case, folder)
        profiler = cProfile.Profile()
        profiler.enable()
        main(["adjust", path, "--out", os.path.join(folder, "p.json"), "--report", os.path.join(folder, "p.md"),
              "--quiet"])
        profiler.disable()
    stats = pstats.Stats(profiler)
    stats.sort_stats("cumulative").print_stats(top)
    stats.sort_stats("tottime").print_stats(top)


def parse_cases(text):
    return [tuple(int(v) for v in c.split("x")) for c in text.split(",")]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--cases", default=None, help="comma-separated PHOTOSxPOINTS, e.g. 4x60,50x5000")
    parser.add_argument("--repeats", type=int, default=3, help="runs per network (interleaved), default 3")
    parser.add_argument("--profile", metavar="PHOTOSxPOINTS", help="print a cProfile of the command instead")
    parser.add_argument("--tree", action="append", metavar="NAME=PATH",
                        help="a photolib source tree to time (repeat to compare trees side by side, interleaved); "
                             "default: this checkout")
    parser.add_argument("--stage", nargs=2, help=argparse.SUPPRESS)      # one staged run: PROJECT FOLDER
    args = parser.parse_args(argv)
    if args.stage:
        return stage_case(*args.stage)
    env = environment()
    if args.profile:
        os.environ.update({k: env[k] for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")})
        profile(parse_cases(args.profile)[0], env)
        return 0
    cases = CASES if args.cases is None else parse_cases(args.cases)
    trees = dict(t.split("=", 1) for t in args.tree) if args.tree else {"photolib": ROOT}
    rows, imported = run_cases(cases, max(1, args.repeats), trees)
    print(format_table(rows, imported))
    return 0


if __name__ == "__main__":
    if "--stage" not in sys.argv:          # a staged run imports photolib from its tree (PYTHONPATH)
        sys.path.insert(0, ROOT)
    sys.exit(main())
