"""Benchmark: cost of the simultaneous adjustment against the size of the network.

Simulated traverses (photolib.simulation.mission, scene "benchmark": a rover's camera
stations 2 m apart looking at a strip of terrain, with a set of features
every 40 m carrying relative control of every kind -- a gnomon (vertical
line, distance), a level deck (horizontal plane), a strut (line), a boom
(horizontal line), a rock face (vertical plane), an inclined slab (plane),
two boulders (spheres, one of known radius), a crater rim (circle), markers
(horizontal angle), a known angle, a measured base (camera-camera
distance), plus here a camera-point distance) from 10 photos
x 500 points up to 100 photos x 20,000 points.  Approximations: the truth
perturbed by 1 mrad and 1 cm (the initial-value path is not timed here);
datum: inner constraints.  From such a start Bundle.adjust first runs its
approach (the network without its shapes, then the shapes fitted anew:
photolib.simultaneous.approach.approach_start); its iterations are counted and timed too.

Each case runs in its own process so that the peak memory (maximum
resident set size) is its own.  OpenBLAS is limited to one thread: the
machine is shared, and threads fighting for two cores make timings erratic.

    python benchmarks/bundle_scaling.py                  # the table
    python benchmarks/bundle_scaling.py --statistics     # also time the statistics
    python benchmarks/bundle_scaling.py --cases 10x500,20x2000
"""
import argparse
import json
import os
import subprocess
import sys
import time

CASES = ((10, 500), (20, 2000), (50, 5000), (100, 10000), (100, 20000))


def run_case(n_photos, n_points, seed=0, statistics=False):
    """Adjust one simulated network; returns a dict of measurements."""
    import resource

    import numpy as np

    from photolib.simultaneous.bundle import Bundle
    from photolib.model.control import ControlItem
    from photolib.simulation.mission import simulate_mission

    start = time.perf_counter()
    mission = simulate_mission(seed, n_photos=n_photos, n_points=n_points, scene="benchmark")
    truth = mission.object_points
    extra = []
    station = mission.photos[mission.photo_ids[0]].exterior[3:]
    first = mission.point_ids[0]
    extra.append(ControlItem("distance", (mission.photo_ids[0], first), sigma=0.002, name="tape camera-point",
                             value=float(np.linalg.norm(station - truth[first]))))
    rng = np.random.default_rng(seed + 1)
    approximations = {
        "photos": {p: mission.photos[p].exterior + rng.normal(0, [1e-3] * 3 + [1e-2] * 3) for p in mission.photo_ids},
        "points": {q: x + rng.normal(0, 1e-2, 3) for q, x in truth.items()}}
    bundle = Bundle.from_mission(mission, control=list(mission.control) + extra, approximations=approximations)
    simulated = time.perf_counter() - start
    start = time.perf_counter()
    result = bundle.adjust(statistics=False)
    total = time.perf_counter() - start
    out = {"photos": n_photos, "points": len(mission.point_ids), "image_points": mission.n_observations,
           "control": len(bundle.control), "kinds": len({c.kind for c in bundle.control}),
           "unknowns": result.n_unknowns, "constraints": result.n_constraints, "redundancy": result.redundancy,
           "iterations": result.iterations, "approach_iterations": result.approach.get("iterations", 0),
           "total_s": total,
           "per_iteration_s": total / (result.iterations + result.approach.get("iterations", 0)),
           "simulate_s": simulated, "sigma0": result.sigma0, "defect": result.datum.defect,
           "max_misclosure": result.max_misclosure}
    if statistics:
        start = time.perf_counter()
        s = result.statistics
        out["statistics_s"] = time.perf_counter() - start
        out["redundancy_number_sum"] = s.redundancy_number_sum
    out["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    return out


def format_table(rows, statistics=False):
    header = ["photos", "points", "image pts", "control", "unknowns", "iter (+approach)", "s/iter", "total s",
              "s/iter per 1k pts", "peak MB", "sigma0", "misclosure"]
    if statistics:
        header += ["stats s"]
    lines = [header]
    for r in rows:
        line = [str(r["photos"]), str(r["points"]), str(r["image_points"]), f"{r['control']} ({r['kinds']} kinds)",
                str(r["unknowns"]), f"{r['iterations']} (+{r.get('approach_iterations', 0)})",
                f"{r['per_iteration_s']:.3f}", f"{r['total_s']:.2f}",
                f"{1000 * r['per_iteration_s'] / r['points']:.4f}", f"{r['peak_rss_mb']:.0f}", f"{r['sigma0']:.3f}",
                f"{r['max_misclosure']:.1e}"]
        if statistics:
            line += [f"{r.get('statistics_s', float('nan')):.2f}"]
        lines.append(line)
    widths = [max(len(l[k]) for l in lines) for k in range(len(header))]
    text = ["  ".join(c.rjust(w) for c, w in zip(l, widths)) for l in lines]
    text.insert(1, "-" * len(text[0]))
    return "\n".join(text)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--cases", default=None, help="comma-separated PHOTOSxPOINTS, e.g. 10x500,20x2000")
    parser.add_argument("--statistics", action="store_true", help="also time redundancy numbers and snooping")
    parser.add_argument("--case", nargs=2, type=int, help=argparse.SUPPRESS)   # one case, JSON out
    args = parser.parse_args(argv)
    if args.case:
        print(json.dumps(run_case(*args.case, statistics=args.statistics)))
        return 0
    cases = CASES if args.cases is None else [tuple(int(v) for v in c.split("x")) for c in args.cases.split(",")]
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env["PYTHONPATH"] = root + os.pathsep + env.get("PYTHONPATH", "")
    rows = []
    for n_photos, n_points in cases:
        command = [sys.executable, os.path.abspath(__file__), "--case", str(n_photos), str(n_points)]
        if args.statistics:
            command.append("--statistics")
        done = subprocess.run(command, env=env, capture_output=True, text=True)
        if done.returncode:
            print(f"case {n_photos} x {n_points} failed:\n{done.stderr}", file=sys.stderr)
            return 1
        rows.append(json.loads(done.stdout.strip().splitlines()[-1]))
        print(f"  {n_photos} photos x {n_points} points: {rows[-1]['total_s']:.2f} s", file=sys.stderr)
    print(format_table(rows, args.statistics))
    return 0


if __name__ == "__main__":
    sys.exit(main())
