"""Tour section: the catalogue and its numeric self-checks."""
import numpy as np

from .. import conditions
from ..conditions import entries
from ..model.rotation import rotation_opk

ORDER = 0
TITLE = "Catalogue of condition equations (Eq. 1-54)"


def _finite_difference_error(name, rng):
    """Largest |generated Jacobian - central difference| / max(1, |J|) over all blocks, one random instance."""
    s = conditions.spec(name)
    args = [rng.normal(size=size) if size > 1 else rng.normal() for _, _, size in s["blocks"]]
    if name in ("collinearity", "collinearity_increment"):   # object point well in front, W far from 0
        args[1] = args[0][3:] + np.array([0.0, 0.0, -10.0]) + 0.1 * args[1]
    for k, (block, _, _) in enumerate(s["blocks"]):
        if block == "attitude":     # R0 of the increment forms: a rotation near the identity
            args[k] = rotation_opk(*(0.1 * rng.normal(size=3))).reshape(9)
    F, J = conditions.function(name)(*args)
    worst = 0.0
    for k, (block, role, size) in enumerate(s["blocks"]):
        if role == "constant":
            continue
        for c in range(size):
            h = 1e-6
            plus, minus = list(args), list(args)
            if size > 1:
                plus[k] = args[k].copy(); plus[k][c] += h
                minus[k] = args[k].copy(); minus[k][c] -= h
            else:
                plus[k] = args[k] + h
                minus[k] = args[k] - h
            fd = (conditions.function(name)(*plus)[0] - conditions.function(name)(*minus)[0]) / (2 * h)
            scale = max(1.0, float(np.max(np.abs(J[block][..., c]))))
            worst = max(worst, float(np.max(np.abs(fd - J[block][..., c]))) / scale)
    return worst


def run(figures_dir):
    rng = np.random.default_rng(1970)
    rows = []
    for e in entries():
        err = _finite_difference_error(e["name"], rng)
        rows.append({"eq": e["eq"], "condition": e["name"], "kind": e["kind"],
                     "jacobian_vs_fd (rel)": f"{err:.1e}", "erratum": "yes" if e["note"] else ""})
    print(f"{len(rows)} catalogue entries, {sum(r['erratum'] == 'yes' for r in rows)} with errata; "
          f"worst relative Jacobian - finite difference: {max(float(r['jacobian_vs_fd (rel)']) for r in rows):.1e}")
    return rows
