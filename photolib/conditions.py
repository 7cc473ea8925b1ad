"""Run-time access to the generated conditions (numpy only, no sympy).

A relative-control item names a catalogue entry and its points in order
(point 1, point 2, ...).  :func:`instances` expands the paper's instance
pattern (points 1..k shared, one instance per further point i) into index
arrays, and :func:`evaluate` calls the generated function for all instances
of one item at once.
"""
import importlib

import numpy as np

from . import generated
from .generated import SPECS

__all__ = ["INCREMENT_FORMS", "ATTITUDE_HOLD_FORMS", "spec", "function", "instances", "evaluate",
    "general_line_rows"]

# Conditions on a photo's attitude and their form with the local rotation increment
# R <- R(dtheta) R0 (same blocks, the first three of exterior_orientation being dtheta, plus
# the constant block "attitude" R0): the adjustment and the orientations use these at any attitude.
INCREMENT_FORMS = {"collinearity": "collinearity_increment",
                   "observed_exterior": "observed_exterior_increment",
                   "exterior_orientation_similarity": "exterior_orientation_similarity_increment"}

# An exact hold of all three angles of a photo: its attitude as a whole, regular also at gimbal lock.
ATTITUDE_HOLD_FORMS = {"observed_exterior": "observed_exterior_attitude"}


def spec(name):
    """The generated SPECS entry of a catalogue condition."""
    try:
        return SPECS[name]
    except KeyError:
        raise KeyError(f"unknown condition {name!r}; known: {', '.join(sorted(SPECS))}") from None


def function(name):
    """The generated function of a catalogue condition (KeyError for an unknown name)."""
    spec(name)
    family = next(f for f, specs in _family_specs().items() if name in specs)
    return getattr(importlib.import_module(f"photolib.generated.{family}"), name)


def _family_specs():
    return {f: getattr(generated, f).SPECS for f in generated.FAMILIES}


def point_blocks(name):
    """Names of the point-like blocks (object, model or camera positions) in order."""
    return [b for b, role, size in spec(name)["blocks"]
            if role in ("object_point", "model_point", "camera_station")]


def instances(name, n_points):
    """Index array (instances, point blocks) into an item's n points.

    Raises ValueError when n is below the entry's minimum.
    """
    s = spec(name)
    arity = len(point_blocks(name))
    if n_points < s["min_points"]:
        raise ValueError(f"Eq. ({s['eq']}) {name}: needs at least {s['min_points']} points, got {n_points}")
    if not s["repeat"]:
        if n_points != arity:
            raise ValueError(f"Eq. ({s['eq']}) {name}: takes exactly {arity} points, got {n_points}")
        return np.arange(arity)[None, :]
    shared = s["shared"]
    further = np.arange(shared, n_points)
    head = np.broadcast_to(np.arange(shared), (len(further), shared))
    return np.column_stack([head, further]).astype(int)


def general_line_rows(point_1, point_2):
    """Rows of the cross product kept for Eq. (44)-(46) (see the catalogue note).

    For each instance, the two rows orthogonal to the largest component of
    P2 - P1; points of shape (..., 3) give an index array of shape (..., 2).
    """
    d = np.abs(np.asarray(point_2, float) - np.asarray(point_1, float))
    dominant = np.argmax(d, axis=-1)
    keep = np.array([[1, 2], [0, 2], [0, 1]])
    return keep[dominant]


def evaluate(name, *arrays):
    """(F, J) of ``name`` with the rank-deficient rows of Eq. (44) removed."""
    F, J = function(name)(*arrays)
    if name == "general_line":
        rows = np.broadcast_to(general_line_rows(arrays[0], arrays[1]), F.shape[:-1] + (2,))
        F = np.take_along_axis(F, rows, axis=-1)
        J = {k: np.take_along_axis(v, rows[..., None], axis=-2) for k, v in J.items()}
    return F, J


KIND_WORDS = {
    "observed": "observed (residual)",
    "constraint": "constraint (no observational error)",
    "shape": "constraint with shape parameters",
    "sequential": "sequential (absolute orientation)",
}


def entries():
    """One plain dict per catalogue entry, in the paper's order."""
    out = []
    for name, s in SPECS.items():
        out.append({
            "eq": s["eq"], "name": name, "kind": s["kind"], "title": s["title"],
            "blocks": [{"name": b, "role": role, "size": size} for b, role, size in s["blocks"]],
            "observations": [b for b, role, _ in s["blocks"] if role in ("observation", "model_point")],
            "rows": s["rows"], "rank_per_instance": s["rank_per_instance"],
            "min_points": s["min_points"], "count": s["count"],
            "generated": s["generated"], "note": s["note"], "printed": s["printed"],
        })
    return out


def format_table():
    """The catalogue as a readable fixed-width table, notes below it."""
    rows = [("Eq.", "name", "kind", "blocks", "conditions from n points")]
    for e in entries():
        blocks = ", ".join(f"{b['name']}[{b['size']}]" for b in e["blocks"] if b["role"] != "constant")
        rows.append((e["eq"] + ("*" if e["note"] else ""), e["name"], KIND_WORDS[e["kind"]], blocks, e["count"]))
    widths = [max(len(r[k]) for r in rows) for k in range(4)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r[:4], widths)) + "  " + r[4] for r in rows]
    lines.insert(1, "-" * len(lines[0]))
    lines += ["", "* the code departs from the printed paper:"]
    lines += [f"  Eq. ({e['eq']}) {e['name']}: {e['note']}" for e in entries() if e["note"]]
    return "\n".join(lines)
