"""The 1,000-photo planetary mapping strip (photolib.simulation.strip) adjusted with its relative control.

    .venv/bin/python benchmarks/strip.py [--photos 1000 --points 100000] [--iterative auto|yes|no]

1,000 vertical photos x 100,000 points (about 1 M image points), a measured
distance every 100 photos and a level floor; photos 1 and 2 held (the datum).
Approximations: the truth perturbed by 0.1 mrad, 0.2 m at the stations and
0.2 m at the points.  Above photolib.leastsquares.reduction.ITERATIVE_PHOTOS photos
the reduced camera system is solved by projected PCG (photolib.leastsquares.pcg).
Prints the time of each stage, the iterations (and the PCG iterations of each)
and the peak memory (maximum resident set size).  One BLAS thread.
"""
import argparse
import os
import resource
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

import numpy as np  # noqa: E402

from photolib.leastsquares import reduction  # noqa: E402
from photolib.simultaneous.bundle import Bundle  # noqa: E402
from photolib.simultaneous.datum import hold_photo  # noqa: E402
from photolib.simulation.strip import planetary_strip  # noqa: E402


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--photos", type=int, default=1000)
    parser.add_argument("--points", type=int, default=100_000)
    parser.add_argument("--iterative", choices=("auto", "yes", "no"), default="auto")
    args = parser.parse_args(argv)
    if args.iterative != "auto":
        reduction.ITERATIVE_PHOTOS = 0 if args.iterative == "yes" else 10 ** 9
    start = time.perf_counter()
    m = planetary_strip(0, n_photos=args.photos, n_points=args.points)
    rng = np.random.default_rng(1)
    approx = {"photos": {p: m.photos[p].exterior + rng.normal(0, [1e-4] * 3 + [0.2] * 3) for p in m.photo_ids},
              "points": {q: x + rng.normal(0, 0.2, 3) for q, x in m.object_points.items()}}
    for p in m.photo_ids[:2]:
        approx["photos"][p] = m.photos[p].exterior.copy()
    simulated = time.perf_counter() - start
    start = time.perf_counter()
    bundle = Bundle.from_mission(m, approximations=approx)
    built = time.perf_counter() - start
    pcg = []
    original = reduction.ReducedSolution._solve_iterative

    def counted(self, *a):
        original(self, *a)
        pcg.append(self.pcg_iterations)
    reduction.ReducedSolution._solve_iterative = counted
    start = time.perf_counter()
    result = bundle.adjust(datum=[hold_photo(m.photo_ids[0]), hold_photo(m.photo_ids[1])], statistics=False)
    adjusted = time.perf_counter() - start
    errors = np.array([result.points[q] - m.object_points[q] for q in m.point_ids])
    print(f"strip: {len(m.photo_ids)} photos x {len(m.point_ids)} points, {m.n_observations} image points, "
          f"{len(m.control)} control items")
    print(f"simulate {simulated:.1f} s, bundle from the mission {built:.1f} s, adjust {adjusted:.1f} s "
          f"(total {simulated + built + adjusted:.1f} s)")
    print(f"iterations {result.iterations} (+{result.approach.get('iterations', 0)} approach), PCG iterations "
          f"{pcg or 'none (dense reduced solve)'}, sigma0 {result.sigma0:.4f}, largest misclosure "
          f"{result.max_misclosure:.1e}, RMS point error {np.sqrt(np.mean(errors ** 2)):.3f} m")
    print(f"peak memory {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
