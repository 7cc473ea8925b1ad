"""The catalogue of condition equations, read from the generated SPECS (no sympy)."""
from .generated import SPECS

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
