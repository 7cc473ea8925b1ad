"""Per-stage time of the bundle adjustment: where an iteration goes (the profile of `make benchmark`'s networks).

    .venv/bin/python benchmarks/bundle_stages.py [--network pure-50x5000] [--repeats 3] [--profile]

Solves a network of benchmarks/peers.py (the same ring networks, photos 1 and
2 held) and times each stage of photolib.leastsquares.iterate with wrappers around
the functions that do it: layout (the ordering, once), linearize (the
generated conditions and their weights), datum (the datum rows of each
iteration), assemble (the bordered normal equations into the reduced sink),
eliminate (the group blocks M_g and their products into the photo system),
solve (the rest of the reduced solve: condition number and the dense solve
or PCG), back-substitute (the group corrections), update (new residuals and
parameters, the history entry); datum+other is the rest of Bundle.adjust
(building the terms, the datum analysis, the result).  Seconds summed over the iterations, the
minimum of ``--repeats`` runs, in CPU seconds (time.process_time: the
machine is shared, wall-clock stages are not comparable); ``--profile`` prints the cProfile of one run.
"""
import argparse
import cProfile
import os
import pstats
import sys
import time
from collections import defaultdict

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.dirname(HERE))

from photolib.leastsquares import iterate, reduction  # noqa: E402
from photolib.simultaneous.bundle import Bundle  # noqa: E402

import peer_solvers  # noqa: E402
import peers  # noqa: E402

STAGES = (("total", Bundle, "adjust"), ("layout", iterate, "Layout"), ("linearize", iterate, "linearize"),
          ("assemble", reduction, "_assemble"), ("eliminate", reduction.ReducedSolution, "_eliminate"),
          ("eliminate", reduction, "_subtract_coupling"), ("back-substitute", reduction.ReducedSolution,
                                                          "_back_substitute"),
          ("update", iterate, "residual_update"), ("update", iterate, "_entry"))


def instrument(totals):
    """Wrap the stage functions; ReducedSolution.__init__ minus its parts is 'solve'."""
    for stage, owner, name in STAGES:
        if not hasattr(owner, name):
            continue
        original = getattr(owner, name)

        def timed(*args, __original=original, __stage=stage, **kwargs):
            start = time.process_time()
            try:
                return __original(*args, **kwargs)
            finally:
                totals[__stage] += time.process_time() - start
        setattr(owner, name, timed)
    init = reduction.ReducedSolution.__init__

    def solution(self, *args, **kwargs):
        before = {k: totals[k] for k in ("assemble", "eliminate", "back-substitute")}
        start = time.process_time()
        init(self, *args, **kwargs)
        inner = sum(totals[k] - before[k] for k in before)
        totals["solve"] += time.process_time() - start - inner
    reduction.ReducedSolution.__init__ = solution


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--network", default="pure-50x5000", choices=list(peers.NETWORKS))
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--profile", action="store_true")
    args = parser.parse_args(argv)
    photos, points, control, radius, _ = peers.NETWORKS[args.network]
    net = peers.make_network(photos, points, control, radius)
    totals = defaultdict(float)
    instrument(totals)
    best = None
    for _ in range(args.repeats):
        totals.clear()
        out = peer_solvers.solve_photolib(net)
        run = dict(totals, iterations=out["iterations"])
        best = run if best is None else {k: min(best.get(k, run[k]), run[k]) for k in run}
    order = ["layout", "linearize", "datum+other", "assemble", "eliminate", "solve", "back-substitute", "update"]
    best["datum+other"] = best["total"] - sum(best.get(k, 0.0) for k in order if k != "datum+other")
    print(f"{args.network}: {best['iterations']} iterations, {best['total']:.3f} CPU s in Bundle.adjust "
          f"(minimum of {args.repeats})")
    for k in order:
        print(f"  {k:<16} {best.get(k, 0.0):8.3f} s")
    if args.profile:
        cProfile.runctx("peer_solvers.solve_photolib(net)", globals(), {"net": net, "peer_solvers": peer_solvers},
                        "/tmp/bundle_stages.prof")
        pstats.Stats("/tmp/bundle_stages.prof").sort_stats("tottime").print_stats(20)
    return 0


if __name__ == "__main__":
    sys.exit(main())
