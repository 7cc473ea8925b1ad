"""``python -m photolib bal PROBLEM.txt[.bz2]``: adjust a BAL problem ("Bundle Adjustment in the Large").

Reads the BAL file, plain or bz2 (photolib.project.bal; a bad file exits 2 naming the line),
adjusts it with each camera's rotation, translation, f, k1 and k2 free
(photolib.simultaneous.bal_bundle: Levenberg-Marquardt on the reduced camera system), prints
the cost 1/2 sum |r|^2 in pixels^2 at the start and after each iteration, and writes the
solution in BAL's own text format (--out) and the statistics (--json).

The reduced camera matrix is small (9 x cameras); on a machine shared with other jobs, BLAS
threads that wait for work slow every step down (2x measured here): run with
OPENBLAS_NUM_THREADS=1 there, as benchmarks/bal.py does.
"""
import resource
import sys
import time

from ..project.bal import BALFileError, read_bal, write_bal
from ..project.files import write_json_atomic
from ..project.outputs import OutputError, plan_outputs
from ..simultaneous.bal_bundle import adjust_bal

HELP = "adjust a BAL problem (Agarwal et al. 2010), plain or .bz2; --out SOLUTION.txt in BAL format"


def add_arguments(parser):
    parser.add_argument("problem", help="BAL problem file (.txt or .txt.bz2)")
    parser.add_argument("--out", help="write the adjusted problem in BAL's text format (.bz2: compressed)")
    parser.add_argument("--json", help="write the statistics (costs, iterations, seconds, MB) as JSON")
    parser.add_argument("--iterations", type=int, default=100, help="at most this many iterations (default 100)")


def peak_megabytes():
    """Peak resident memory of this process in MB (Linux reports kB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _progress(start):
    def show(step):
        verdict = "start" if step.iteration == 0 else ("accepted" if step.accepted else "rejected")
        print(f"iteration {step.iteration:3d}  cost {step.cost:.6e}  damping {step.damping:.1e}  "
              f"{verdict:8s}  {time.perf_counter() - start:6.1f} s", flush=True)
    return show


def solve(path, iterations, out=None):
    """(solution, statistics dict) of the BAL file ``path``; BALFileError for a bad file."""
    start = time.perf_counter()
    problem = read_bal(path)
    cameras, points, observations = problem.sizes
    print(f"{path}: {cameras} cameras, {points} points, {observations} observations "
          f"(read in {time.perf_counter() - start:.1f} s)", flush=True)
    solution = adjust_bal(problem, iterations=iterations, progress=_progress(start))
    if out:
        write_bal(out, solution.problem)
    stats = {"problem": str(path), "cameras": cameras, "points": points, "observations": observations,
             "initial_cost": solution.initial_cost, "final_cost": solution.cost,
             "iterations": solution.iterations, "stop": solution.stop,
             "seconds": time.perf_counter() - start, "peak_MB": peak_megabytes()}
    return solution, stats


def run(args):
    if args.iterations < 1:
        print(f"bal: --iterations must be at least 1, got {args.iterations}", file=sys.stderr)
        return 2
    try:                                     # the output paths are checked before the adjustment runs
        plan_outputs({"--out": args.out, "--json": args.json}, protect=(args.problem,))
    except OutputError as error:
        print(f"bal: {error}", file=sys.stderr)
        return 2
    try:
        solution, stats = solve(args.problem, args.iterations, args.out)
    except BALFileError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    except OSError as error:                 # --out or --json cannot be written
        print(f"error: cannot write {error.filename}: {error.strerror}", file=sys.stderr)
        return 2
    except ValueError as error:              # the problem is too large for the dense reduced matrix
        print(f"error: {args.problem}: {error}", file=sys.stderr)
        return 1
    print(f"final cost {stats['final_cost']:.6e} after {stats['iterations']} iterations ({stats['stop']}); "
          f"{stats['seconds']:.1f} s, peak {stats['peak_MB']:.0f} MB"
          + (f"; solution written to {args.out}" if args.out else ""), flush=True)
    if args.json:
        write_json_atomic(args.json, stats)
    return 0
