"""photolib next to its peers (pycolmap/Ceres, GTSAM, scipy) on the same generated networks.

    make benchmark                                  # installs benchmarks/requirements.txt into build/bench-venv
    build/bench-venv/bin/python benchmarks/peers.py [--repeats 3] [--networks pure-50x5000,control-8x400]

Networks (photolib.simulation.mission.ring_mission, seed 0): the pure bundle
50 photos x 5,000 points (no control), and with relative control (4 observed
distances, a level platform and a vertical panel) 50 x 5,000, 100 x 20,000,
8 x 400 and 4 x 60 (these two on a ring of 20 m radius, where
the control is seen on two photos at least).  Approximations: the truth perturbed by 1 mrad and 1 cm;
photos 1 and 2 are held at theirs (the datum, the same in every solver).
Each network is written once to build/bench/<name>.npz; every solver then
runs in a process of its own (peak memory = its maximum resident set size),
with one BLAS/solver thread.  The runs are interleaved (repetition, network,
solver) over ``--repeats`` repetitions and the minimum of each time is
reported.  Before timing, each peer's camera conversion is checked against
the noise-free photo coordinates (``conv``, metres on the photo).

Columns: time per iteration, iterations, total solve (the solver call; wall
clock, and its CPU seconds over all threads, which a shared machine disturbs less),
whole process (start of the interpreter to the end: import, reading the
network, building, solving), peak MB, final RMS of the photo coordinates
(micrometres), v^T P v relative to photolib's, and the largest difference of
an object point from photolib's (metres).  The hard conditions are 1e-6 m
penalties in GTSAM, so its agreement is at that bias level.
"""
import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
sys.path.insert(0, ROOT)

from peer_solvers import SOLVERS, cost  # noqa: E402

NETWORKS = {              # name: (photos, points, relative control, ring radius m, solvers)
    "pure-50x5000": (50, 5000, False, 10.0, ("photolib", "pycolmap", "gtsam", "scipy")),
    "control-50x5000": (50, 5000, True, 10.0, ("photolib", "gtsam")),
    "control-100x20000": (100, 20000, True, 10.0, ("photolib", "gtsam")),
    "control-8x400": (8, 400, True, 20.0, ("photolib", "gtsam")),
    "control-4x60": (4, 60, True, 20.0, ("photolib", "gtsam")),
}
OUT = os.path.join(ROOT, "build", "bench")


def make_network(n_photos, n_points, control, radius, seed=0):
    """The network arrays: approximations, observations, truth and the relative control (point indices)."""
    from photolib.simulation.mission import ring_mission

    m = ring_mission(seed, n_photos=n_photos, n_points=n_points, radius=radius)
    rng = np.random.default_rng(seed + 1)
    true_ext = np.array([m.photos[p].exterior for p in m.photo_ids])
    true_pts = np.array([m.object_points[q] for q in m.point_ids])
    ext = true_ext + rng.normal(0, [1e-3] * 3 + [1e-2] * 3, true_ext.shape)
    ext[:2] = true_ext[:2]                      # photos 1 and 2 are held: at their true values
    pts = true_pts + rng.normal(0, 1e-2, true_pts.shape)
    index = {q: j for j, q in enumerate(m.point_ids)}
    net = {"exteriors": ext, "points": pts, "true_exteriors": true_ext, "true_points": true_pts,
           "interior": m.photos[m.photo_ids[0]].interior, "photo_index": m.photo_index, "point_index": m.point_index,
           "xy": m.xy, "xy_true": m.xy_true, "sigma": np.float64(m.sigma_photo),
           "distance_pairs": np.zeros((0, 2), int), "distance_values": np.zeros(0), "distance_sigmas": np.zeros(0)}
    if control:
        distances = [c for c in m.control if c.kind == "distance"]
        net["distance_pairs"] = np.array([[index[p] for p in c.points] for c in distances])
        net["distance_values"] = np.array([c.value for c in distances])
        net["distance_sigmas"] = np.array([c.sigma for c in distances])
        for kind in ("horizontal_plane", "vertical_plane"):
            net[kind] = np.array([[index[p] for p in c.points] for c in m.control if c.kind == kind])
    return net


def load(name):
    with np.load(os.path.join(OUT, f"{name}.npz")) as data:
        return {k: data[k] for k in data.files}


def run_child(name, solver):
    """In the child process: solve, store the solution, print the measurements as JSON."""
    import resource

    net = load(name)
    out = SOLVERS[solver](net)
    np.savez(os.path.join(OUT, f"{name}-{solver}.npz"), rotations=out["rotations"], stations=out["stations"],
             points=out["points"])
    with open("/proc/self/status") as status:       # VmHWM: ru_maxrss keeps the parent's peak across exec
        peak = next((float(l.split()[1]) / 1024.0 for l in status if l.startswith("VmHWM:")), None)
    if peak is None:
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(json.dumps({"iterations": out["iterations"], "solve_s": out["solve_s"], "solve_cpu_s": out["solve_cpu_s"],
                      "peak_mb": peak,
                      "conversion_error": out["conversion_error"]}))


def run(name, solver, env):
    start = time.perf_counter()
    done = subprocess.run([sys.executable, os.path.abspath(__file__), "--child", name, solver], env=env,
                          capture_output=True, text=True)
    whole = time.perf_counter() - start
    if done.returncode:
        raise RuntimeError(f"{solver} on {name} failed:\n{done.stderr[-3000:]}")
    row = json.loads(done.stdout.strip().splitlines()[-1])
    row["whole_s"] = whole
    return row


def table(rows):
    header = ["network", "solver", "s/iter", "iter", "solve s", "CPU s", "process s", "peak MB", "RMS um",
              "vTPv/photolib", "max |dX| m", "conv m", "solve / photolib", "CPU / photolib"]
    lines = [header]
    for r in rows:
        lines.append([r["network"], r["solver"], f"{r['solve_s'] / max(r['iterations'], 1):.4f}", str(r["iterations"]),
                      f"{r['solve_s']:.3f}", f"{r['solve_cpu_s']:.3f}", f"{r['whole_s']:.2f}", f"{r['peak_mb']:.0f}",
                      f"{1e6 * r['rms']:.4f}",
                      f"{r['cost_ratio']:.10f}", f"{r['agreement']:.1e}", f"{r['conversion_error']:.1e}",
                      f"{r['ratio']:.2f}", f"{r['cpu_ratio']:.2f}"])
    widths = [max(len(l[k]) for l in lines) for k in range(len(header))]
    text = ["  ".join(c.rjust(w) for c, w in zip(l, widths)) for l in lines]
    text.insert(1, "-" * len(text[0]))
    return "\n".join(text)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--networks", default=",".join(NETWORKS))
    parser.add_argument("--solvers", default=None, help="comma-separated subset of " + ",".join(SOLVERS))
    parser.add_argument("--child", nargs=2, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        run_child(*args.child)
        return 0
    os.makedirs(OUT, exist_ok=True)
    names = args.networks.split(",")
    wanted = set(args.solvers.split(",")) if args.solvers else set(SOLVERS)
    for name in names:
        photos, points, control, radius, _ = NETWORKS[name]
        np.savez(os.path.join(OUT, f"{name}.npz"), **make_network(photos, points, control, radius))
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1",
               TBB_NUM_THREADS="1", MPLBACKEND="Agg")
    env["PYTHONPATH"] = ROOT + os.pathsep + env.get("PYTHONPATH", "")
    best = {}
    for repeat in range(args.repeats):
        for name in names:
            for solver in NETWORKS[name][4]:
                if solver not in wanted:
                    continue
                row = run(name, solver, env)
                print(f"  [{repeat + 1}/{args.repeats}] {name} {solver}: solve {row['solve_s']:.3f} s, "
                      f"{row['iterations']} iterations", file=sys.stderr)
                key = (name, solver)
                if key in best:
                    for field in ("solve_s", "solve_cpu_s", "whole_s", "peak_mb"):
                        row[field] = min(row[field], best[key][field])
                best[key] = row
    rows = []
    for name in names:
        net = load(name)
        reference = None
        for solver in NETWORKS[name][4]:
            if (name, solver) not in best:
                continue
            r = dict(best[(name, solver)], network=name, solver=solver)
            with np.load(os.path.join(OUT, f"{name}-{solver}.npz")) as s:
                solution = {k: s[k] for k in s.files}
            r["cost"], r["rms"] = cost(net, solution)
            if reference is None:
                reference = (solution, r)
            r["cost_ratio"] = r["cost"] / reference[1]["cost"]
            r["agreement"] = float(np.max(np.abs(solution["points"] - reference[0]["points"])))
            r["ratio"] = r["solve_s"] / reference[1]["solve_s"]
            r["cpu_ratio"] = r["solve_cpu_s"] / reference[1]["solve_cpu_s"]
            rows.append(r)
    print(table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
