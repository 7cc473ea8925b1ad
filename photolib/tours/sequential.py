"""Tour section: the sequential system, every case of the paper on a simulated stereo model."""
import math

import numpy as np

from ..leastsquares.errors import AdjustmentError
from ..model.control import ControlError
from ..sequential.absolute_orientation import absolute_orientation
from ..sequential.cases import CASE_FUNCTIONS, case_truth, solve_case
from ..sequential.paper import equivalences, paper_cases
from ..simulation.stereo import CASES, case_scene

ORDER = 10
TITLE = "Sequential system: absolute orientation from relative control (Eq. 1-25)"
SEED = 1970
NOISE = 1e-3         # model units


def _errors(result, model):
    truth = case_truth(result, model)
    out = {}
    for k, t in truth.items():
        d = result.parameters[k] - t
        out[k] = math.remainder(d, 2 * math.pi) if k in ("omega", "phi", "kappa", "alpha", "beta", "tau") else d
    return out


def _general_errors(result, model):
    out = {}
    for p in result.determined:
        d = result.parameters[p] - model.true_parameters[p]
        out[p] = math.remainder(d, 2 * math.pi) if p in ("omega", "phi", "kappa") else d
    return out


def _row(case, how, determined, redundancy, errors, std):
    worst = max((abs(e) / std[k] for k, e in errors.items() if std.get(k, 0) > 0), default=float("nan"))
    return {"case": case, "solved by": how, "determined": ", ".join(determined) or "-",
            "redundancy": redundancy,
            "max |error|": f"{max((abs(e) for e in errors.values()), default=0.0):.2e}",
            "max |error|/std": "-" if not np.isfinite(worst) else f"{worst:.2f}"}


def run(figures_dir):
    rows = []
    for case in CASES:
        model = case_scene(case, SEED, NOISE)
        print(f"\n{case}: {CASES[case][0]}")
        if case in CASE_FUNCTIONS:
            try:
                result = solve_case(case, model)
            except (ControlError, AdjustmentError) as exc:
                print(f"  sequential case refuses, as it should: {exc}")
            else:
                errors = _errors(result, model)
                print("  " + result.summary().replace("\n", "\n  "))
                print("  recovered - true: " + (", ".join(f"{k} {v:+.2e}" for k, v in errors.items()) or "-"))
                rows.append(_row(case, "sequential", list(result.parameters), result.redundancy, errors, result.std))
                continue
        result = absolute_orientation(model, model.items)
        errors = _general_errors(result, model)
        print("  " + result.summary().replace("\n", "\n  "))
        print("  recovered - true (determined only): " + (", ".join(f"{k} {v:+.2e}" for k, v in errors.items()) or "-"))
        rows.append(_row(case, "general", result.determined, result.redundancy, errors, result.std))
    table = paper_cases(seed=0)
    checks = equivalences(seed=0)
    print(f"\nequivalences and claims of the paper: {sum(c['holds'] for c in checks)} of {len(checks)} hold")
    for c in checks:
        print(f"  {'holds        ' if c['holds'] else 'does not hold'}  {c['claim']}  ({c['sense'].split(':')[0]})")
    _figures(figures_dir, table)
    return rows


def _figures(figures_dir, table):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from ..plots.sequential import determinability_heatmap, singular_values_plot
    fig, ax = plt.subplots(figsize=(8.5, 0.3 * len(table) + 1.8))
    determinability_heatmap(table, ax)
    fig.tight_layout()
    fig.savefig(figures_dir / "determinability_heatmap.png", dpi=120)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(8.5, 0.3 * len(table) + 1.5))
    singular_values_plot(table, ax)
    fig.tight_layout()
    fig.savefig(figures_dir / "determinability_singular_values.png", dpi=120)
    plt.close(fig)
    print(f"figures: {figures_dir / 'determinability_heatmap.png'}, "
          f"{figures_dir / 'determinability_singular_values.png'}")
