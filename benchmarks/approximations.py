"""Time to find the paper's approximations against the bundle adjustment, per network.

    .venv/bin/python benchmarks/approximations.py [--no-ring] [--ring-photos 50 --ring-points 5000]

Rows: every project in examples/ (its given approximations dropped), the
notebook scenes of photolib.simulation.mission (the surface mission, the traverse
benchmark), and the seeded ring network (photos on a ring looking inward,
4 distances, a horizontal and a vertical plane) started from its own
approximations: converged, iterations, seconds.  The adjustment is timed
without the statistics (redundancy numbers, data snooping); the small
networks give the best of 3 runs (wall-clock seconds).
"""
import argparse
import glob
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from photolib.simultaneous.bundle import Bundle  # noqa: E402
from photolib.simulation.mission import ring_mission, simulate_mission  # noqa: E402
from photolib.project.checks import ProjectError
from photolib.project.convert import bundle_datum, to_bundle
from photolib.project.files import read_project  # noqa: E402


def _strip(bundle):
    """Drop the given approximations (weighted ones stay: their sigma needs a value)."""
    for p in bundle.photos.values():
        if p["sigma"] is None:
            p["exterior"] = None
    for q in bundle.points.values():
        if q["sigma"] is None:
            q["approximate"] = None


def _time(make, repeats, **adjust):
    """Best of ``repeats`` runs: (approximations s, adjustment s, converged, iterations or the error)."""
    best = None
    for _ in range(repeats):
        bundle = make()
        _strip(bundle)
        start = time.perf_counter()
        bundle.initial_values()
        found = time.perf_counter() - start
        start = time.perf_counter()
        try:
            result = bundle.adjust(statistics=False, **adjust)
        except Exception as exc:              # a failure is a result of the benchmark: print it
            return found, time.perf_counter() - start, False, f"{type(exc).__name__}: {str(exc)[:60]}"
        run = (found, time.perf_counter() - start, result.converged, result.iterations)
        best = run if best is None else (min(best[0], run[0]), min(best[1], run[1])) + run[2:]
    return best


def networks(ring_photos, ring_points, ring=True):
    """(name, a function making its bundle, adjust keywords, repeats) of every benchmarked network."""
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "examples")
    for path in sorted(glob.glob(os.path.join(root, "*.json"))):
        try:
            project = read_project(path)
        except ProjectError:              # a model file of the sequential system
            continue
        options = project.options
        yield (os.path.basename(path), lambda project=project: to_bundle(project),
               {"datum": bundle_datum(options["datum"]), "max_iterations": options["max_iterations"],
                "tolerance": options["tolerance"]}, 3)
    surface, traverse = simulate_mission(0), simulate_mission(0, n_photos=12, scene="benchmark")
    yield "surface mission (notebooks)", lambda: Bundle.from_mission(surface), {}, 3
    yield "traverse benchmark (notebooks)", lambda: Bundle.from_mission(traverse), {}, 3
    if ring:
        m = ring_mission(0, n_photos=ring_photos, n_points=ring_points)
        yield (f"ring {ring_photos} x {len(m.point_ids)} ({m.n_observations} photo coordinates)",
               lambda: Bundle.from_mission(m), {}, 1)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-ring", action="store_true")
    parser.add_argument("--ring-photos", type=int, default=50)
    parser.add_argument("--ring-points", type=int, default=5000)
    args = parser.parse_args(argv)
    print(f"{'network':<52} {'approximations s':>16} {'adjustment s':>12} {'converged':>9} {'iterations':>10}")
    for name, make, adjust, repeats in networks(args.ring_photos, args.ring_points, not args.no_ring):
        found, adjusted, converged, iterations = _time(make, repeats, **adjust)
        print(f"{name:<52} {found:16.3f} {adjusted:12.3f} {str(converged):>9} {iterations!s:>10}")


if __name__ == "__main__":
    main()
