"""photolib's `bal` command next to SciPy's cookbook solver and pycolmap (Ceres) on the BAL Ladybug problem 49.

    python benchmarks/bal.py [--problem data/bal/problem-49-7776-pre.txt.bz2] [--iterations 100] [--peers scipy,pycolmap]

Each solver runs in a process of its own (peak memory = its maximum resident set size), one
BLAS thread.  photolib: ``python -m photolib bal`` (--json gives its cost, iterations, seconds).
SciPy: the cookbook "Large-scale bundle adjustment in scipy"
(https://scipy-cookbook.readthedocs.io/items/bundle_adjustment.html): least_squares, trust
region reflective, a finite-difference Jacobian with the sparsity pattern, x_scale='jac',
ftol=1e-4.  pycolmap: COLMAP's bundle adjuster (Ceres, dense Schur, see pycolmap_ceres).  Each
peer runs with the first Python that imports it: this one, build/bench-venv or build/bal-venv
(`make benchmark` installs benchmarks/requirements.txt there; no peer is a dependency of photolib).  Both costs are 1/2 sum |r|^2 in pixels^2 over all observations.
"""
import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
PROBLEM = os.path.join(ROOT, "data", "bal", "problem-49-7776-pre.txt.bz2")
PEER_PYTHONS = [sys.executable] + [os.path.join(ROOT, "build", v, "bin", "python") for v in ("bench-venv", "bal-venv")]
ENV = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1", PYTHONPATH=ROOT)


def scipy_cookbook(path):
    """The cookbook's solver on ``path``; its statistics (runs inside the peer's Python)."""
    import bz2

    import numpy as np
    from scipy.optimize import least_squares
    from scipy.sparse import lil_matrix

    start = time.perf_counter()
    with bz2.open(path, "rt") if path.endswith(".bz2") else open(path) as file:
        n_cameras, n_points, n_observations = map(int, file.readline().split())
        camera_indices = np.empty(n_observations, dtype=int)
        point_indices = np.empty(n_observations, dtype=int)
        points_2d = np.empty((n_observations, 2))
        for i in range(n_observations):
            camera_index, point_index, x, y = file.readline().split()
            camera_indices[i], point_indices[i] = int(camera_index), int(point_index)
            points_2d[i] = [float(x), float(y)]
        params = np.array([float(file.readline()) for _ in range(n_cameras * 9 + n_points * 3)])

    def rotate(points, rot_vecs):
        theta = np.linalg.norm(rot_vecs, axis=1)[:, np.newaxis]
        with np.errstate(invalid="ignore"):
            v = np.nan_to_num(rot_vecs / theta)
        dot = np.sum(points * v, axis=1)[:, np.newaxis]
        return np.cos(theta) * points + np.sin(theta) * np.cross(v, points) + dot * (1 - np.cos(theta)) * v

    def project(points, camera_params):
        p = rotate(points, camera_params[:, :3]) + camera_params[:, 3:6]
        p = -p[:, :2] / p[:, 2, np.newaxis]
        n = np.sum(p**2, axis=1)
        return p * (camera_params[:, 6] * (1 + camera_params[:, 7] * n + camera_params[:, 8] * n**2))[:, np.newaxis]

    def fun(x):
        cameras = x[:n_cameras * 9].reshape(n_cameras, 9)
        points = x[n_cameras * 9:].reshape(n_points, 3)
        return (project(points[point_indices], cameras[camera_indices]) - points_2d).ravel()

    A = lil_matrix((2 * n_observations, n_cameras * 9 + n_points * 3), dtype=int)
    i = np.arange(n_observations)
    for s in range(9):
        A[2 * i, camera_indices * 9 + s] = 1
        A[2 * i + 1, camera_indices * 9 + s] = 1
    for s in range(3):
        A[2 * i, n_cameras * 9 + point_indices * 3 + s] = 1
        A[2 * i + 1, n_cameras * 9 + point_indices * 3 + s] = 1
    initial = 0.5 * float(np.sum(fun(params) ** 2))
    result = least_squares(fun, params, jac_sparsity=A, verbose=0, x_scale="jac", ftol=1e-4, method="trf")
    return {"initial_cost": initial, "final_cost": float(result.cost), "iterations": int(result.nfev),
            "seconds": time.perf_counter() - start,
            "peak_MB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def pycolmap_ceres(path):
    """COLMAP's bundle adjuster (Ceres, dense Schur, 100 iterations at most) on ``path``: its statistics.

    BAL's camera looks down -z with y up; COLMAP's down +z with y down: cam_from_world = M (R, t),
    M = diag(1, -1, -1), a RADIAL camera (f, 0, 0, k1, k2) and pixels (x, -y).  Ceres drops the
    observations behind their camera from its cost; the final cost here is photolib's over all.
    """
    from dataclasses import replace

    import numpy as np
    import pycolmap

    from photolib.project.bal import read_bal
    from photolib.simultaneous.bal_bundle import cost_of, evaluate

    start = time.perf_counter()
    p = read_bal(path)
    M = np.diag([1.0, -1.0, -1.0])
    rec = pycolmap.Reconstruction()
    cams, pts = p.camera_index, p.point_index
    uv = np.column_stack([p.observations[:, 0], -p.observations[:, 1]])
    order = np.argsort(cams, kind="stable")
    slot = np.empty(len(cams), int)
    for c in range(len(p.cameras)):
        f, k1, k2 = p.cameras[c, 3:]
        rec.add_camera_with_trivial_rig(pycolmap.Camera(camera_id=c + 1, model="RADIAL", width=2000, height=2000,
                                                        params=[f, 0.0, 0.0, k1, k2]))
        mine = order[cams[order] == c]
        slot[mine] = np.arange(len(mine))
        image = pycolmap.Image(name=f"C{c}", keypoints=uv[mine], camera_id=c + 1, image_id=c + 1)
        rec.add_image_with_trivial_frame(image, pycolmap.Rigid3d(pycolmap.Rotation3d(M @ p.rotations[c]),
                                                                 M @ p.cameras[c, :3]))
    by_point = np.argsort(pts, kind="stable")
    starts = np.searchsorted(pts[by_point], np.arange(len(p.points) + 1))
    ids = [rec.add_point3D(p.points[q], pycolmap.Track([pycolmap.TrackElement(int(cams[o]) + 1, int(slot[o]))
                                                        for o in by_point[starts[q]:starts[q + 1]]]))
           for q in range(len(p.points))]
    options = pycolmap.BundleAdjustmentOptions()
    options.refine_focal_length, options.refine_principal_point, options.refine_extra_params = True, False, True
    solver = options.ceres.solver_options
    solver.num_threads, solver.max_num_iterations = 1, 100
    solver.linear_solver_type = type(solver.linear_solver_type).DENSE_SCHUR
    config = pycolmap.BundleAdjustmentConfig()
    for c in range(len(p.cameras)):
        config.add_image(c + 1)
    summary = pycolmap.create_default_bundle_adjuster(options, config, rec).solve().ceres_summary
    rotations, cameras = [], p.cameras.copy()
    for c in range(len(p.cameras)):
        pose = rec.image(c + 1).cam_from_world()
        rotations.append(M @ pose.rotation.matrix())
        cameras[c, :3] = M @ np.asarray(pose.translation)
        params = rec.camera(c + 1).params
        cameras[c, 3:] = params[0], params[3], params[4]
    adjusted = replace(p, rotations=np.array(rotations), cameras=cameras,
                       points=np.array([rec.point3D(i).xyz for i in ids]))
    return {"initial_cost": cost_of(evaluate(p)[0]), "final_cost": cost_of(evaluate(adjusted)[0]),
            "ceres_final_cost": float(summary.final_cost),
            "iterations": int(summary.num_successful_steps + summary.num_unsuccessful_steps),
            "seconds": time.perf_counter() - start,
            "peak_MB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


PEERS = {"scipy": ("scipy", scipy_cookbook), "pycolmap": ("pycolmap", pycolmap_ceres)}


def run_photolib(problem, iterations):
    with tempfile.TemporaryDirectory() as tmp:
        stats = os.path.join(tmp, "stats.json")
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "photolib", "bal", problem, "--iterations", str(iterations),
                        "--json", stats], check=True, env=ENV, cwd=ROOT, stdout=subprocess.DEVNULL)
        wall = time.perf_counter() - start
        with open(stats) as file:
            out = json.load(file)
    out["process_seconds"] = wall
    return out


def peer_python(module):
    for python in PEER_PYTHONS:
        if os.path.exists(python) and subprocess.run([python, "-c", f"import {module}"], capture_output=True,
                                                     env=ENV).returncode == 0:
            return python
    return None


def run_peer(name, problem):
    python = peer_python(PEERS[name][0])
    if python is None:
        return None
    start = time.perf_counter()
    out = subprocess.run([python, os.path.abspath(__file__), "--peer", name, problem], check=True, env=ENV,
                         capture_output=True, text=True)
    stats = json.loads(out.stdout.strip().splitlines()[-1])
    stats["process_seconds"] = time.perf_counter() - start
    return stats


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problem", default=PROBLEM)
    parser.add_argument("--iterations", type=int, default=100)
    parser.add_argument("--peers", default="scipy,pycolmap", help="comma-separated: scipy, pycolmap (or none)")
    parser.add_argument("--peer", nargs=2, help=argparse.SUPPRESS)   # internal: run one peer on a file
    args = parser.parse_args(argv)
    if args.peer:
        print(json.dumps(PEERS[args.peer[0]][1](args.peer[1])))
        return 0
    rows = [("photolib", run_photolib(args.problem, args.iterations))]
    for name in [n for n in args.peers.split(",") if n in PEERS]:
        rows.append((name, run_peer(name, args.problem)))
    print(f"BAL {os.path.basename(args.problem)}: cost 1/2 sum |r|^2 (pixels^2) over all observations")
    print(f"{'solver':10s} {'initial cost':>13s} {'final cost':>13s} {'iterations':>10s} {'s':>7s} {'MB':>6s}")
    for name, s in rows:
        if s is None:
            print(f"{name:10s} (not importable: `make benchmark` installs benchmarks/requirements.txt)")
            continue
        extra = f"  (Ceres' own cost, without the points behind a camera: {s['ceres_final_cost']:.6e})" \
            if "ceres_final_cost" in s else ""
        print(f"{name:10s} {s['initial_cost']:13.6e} {s['final_cost']:13.6e} {s['iterations']:10d} "
              f"{s['process_seconds']:7.1f} {s['peak_MB']:6.0f}{extra}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
