"""The paper's claims about what each kind of control determines, checked on the simulated
scenes (PAPER_CLAIMS, paper_cases), and the equivalences between kinds of control."""
import math
from dataclasses import replace

import numpy as np

from ..leastsquares.errors import InputError
from ..model.control import ControlItem
from ..model.rotation import rotation_about_line
from ..simulation.stereo import CASES, case_scene, surface_scene
from .determinability import analyse, subspace_gap

__all__ = ["paper_cases", "analyse_case", "equivalences", "PAPER_CLAIMS", "format_table",
           "printed_eq5_rotation", "printed_eq5_distance_change"]

PAPER_CLAIMS = {
    "one_known_distance": "distances of any kind determine the scale s only",
    "one_vertical_plane": "one vertical plane is not sufficient to level the model",
    "vertical_plane_parallel_to_XZ": "a vertical plane parallel to XZ fixes omega and kappa",
    "vertical_plane_parallel_to_YZ": "a vertical plane parallel to YZ: similar (phi and kappa)",
    "two_nonparallel_vertical_planes": "two or more non-parallel vertical planes level the model (omega, phi)",
    "two_parallel_vertical_planes": "parallel vertical planes do not level the model",
    "one_horizontal_plane": "a horizontal plane levels the model (omega, phi)",
    "one_inclined_plane": "an inclined plane determines no parameter",
    "one_vertical_line": "a vertical line levels the model (omega, phi)",
    "two_vertical_lines": "several vertical lines level the model (omega, phi)",
    "one_horizontal_line": "one horizontal line: a single rotation",
    "two_nonparallel_horizontal_lines": "two or more non-parallel horizontal lines level the model",
    "two_parallel_horizontal_lines": "(implied) parallel horizontal lines do not level the model",
    "one_inclined_line": "an inclined line determines no parameter",
    "known_angle": "angles are reconstructed correctly: a known angle alone fixes nothing",
    "known_horizontal_angle": "a known horizontal angle is equivalent to a horizontal plane",
    "known_vertical_angle": "a known vertical angle is equivalent to a vertical plane",
    "horizontal_angle_side_along_Y_apex_origin": "levels, fixes the azimuth and, with the apex as origin, "
                                                 "the translations; the model must already be scaled",
    "known_shape_without_dimensions": "shapes alone determine no parameter",
    "known_shape_with_dimensions": "a shape of known dimensions determines the scale",
    "known_circle_with_radius": "a shape of known dimensions determines the scale",
    "vertical_plane_and_horizontal_line": "a horizontal line or a vertical plane gives no valuable information "
                                          "unless more than one (line or plane) are given",
    "vertical_plane_containing_horizontal_line": "(not in the paper) the plane fixes the tilt about the line",
    "vertical_plane_perpendicular_to_horizontal_line": "the condition of a horizontal line is equivalent to "
                                                       "that of a vertical plane (here: the same tilt twice)",
}


def analyse_case(name, seed=0):
    """Determinability of a named case of photolib.simulation.stereo.CASES, on its true scene."""
    model = case_scene(name, seed)
    return analyse(model.items, model.scene.object_points, model.scene.camera_stations), model


def paper_cases(seed=0, names=None):
    """The determinability table: one dict per case (case, rank, determined, free, fixed, singular_values, ...)."""
    rows = []
    for name in (names or CASES):
        d, model = analyse_case(name, seed)
        rows.append({"case": name, **d.as_dict(), "items": [i.name for i in model.items],
                     "conditions": d.conditions, "paper": PAPER_CLAIMS.get(name, CASES[name][0]),
                     "fixed_fraction": [float(v) for v in d.fixed_fraction]})
    return rows


def format_table(rows):
    """The table as fixed-width text."""
    head = ("case", "rank", "determined", "free directions")
    body = [(r["case"], str(r["rank"]), ", ".join(r["determined"]) or "-", "; ".join(r["free"]) or "-")
            for r in rows]
    widths = [max(len(x[k]) for x in [head] + body) for k in range(3)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(row[:3], widths)) + "  " + row[3] for row in [head] + body]
    lines.insert(1, "-" * min(len(lines[0]) + 40, 160))
    return "\n".join(lines)


def _same_null_space(a, b):
    """Largest principal-angle sine between the null spaces of two analyses (0: identical), unit-free."""
    scale = np.r_[1, 1, 1, 1, [a.length_scale] * 3][:, None]
    return subspace_gap(a.null_space / scale, b.null_space / scale)


def _analysis(items, scene):
    return analyse(items, scene.object_points, scene.camera_stations)


def _compare(claim, paper, label_a, a, label_b, b):
    gap = _same_null_space(a, b)
    same_rank, same_space = a.rank == b.rank, gap < 1e-6
    sense = ("same rank and the same fixed subspace" if same_space else
             "same rank, different fixed subspace" if same_rank else "different rank")
    return {"claim": claim, "paper": paper, "cases": [label_a, label_b], "holds": bool(same_space),
            "sense": sense, "ranks": [a.rank, b.rank], "subspace_gap": gap,
            "fixed": [a.fixed, b.fixed], "free": [a.free, b.free]}


def equivalences(seed=0):
    """Check the paper's equivalences and claims computationally on one seeded scene.

    Returns a list of dicts: claim, paper (what the paper says), cases,
    holds (bool), sense (in what sense it holds or fails), ranks and the
    fixed / free words.  Two control sets are equivalent in the strong sense
    when their free directions (null spaces) coincide.
    """
    sc = surface_scene(seed)
    c = sc.control
    plain = lambda item: replace(item, axis="")  # noqa: E731
    A = lambda *names: _analysis([c[n] if isinstance(n, str) else n for n in names], sc)  # noqa: E731
    out = []
    out.append(_compare("one vertical line = two non-parallel vertical planes",
                        "one given vertical line is equivalent to two given vertical planes that are not parallel",
                        "vertical line (gnomon)", A("gnomon"),
                        "two non-parallel vertical planes (rock faces)", A("rock_face_1", "rock_face_2")))
    line = A("deck_edge_x")
    perpendicular = A(plain(c["side_panel"]))
    containing = A(plain(c["front_panel"]))
    r = _compare("a horizontal line = the vertical plane PERPENDICULAR to it",
                 "the condition of a horizontal line is equivalent to that of a vertical plane",
                 "horizontal line along X (deck edge)", line, "vertical plane with normal X (side panel)",
                 perpendicular)
    out.append(r)
    out.append(_compare("a horizontal line = a vertical plane CONTAINING it",
                        "the condition of a horizontal line is equivalent to that of a vertical plane",
                        "horizontal line along X (deck edge)", line,
                        "vertical plane containing it, normal Y (front panel)", containing))
    out.append(_compare("a known vertical angle = the vertical plane of the angle",
                        "a known vertical angle is equivalent to a known vertical plane",
                        "vertical angle on the front panel", A("panel_angle"),
                        "the front panel as a vertical plane", A(plain(c["front_panel"]))))
    out.append(_compare("a known horizontal angle = a horizontal plane",
                        "a known horizontal angle [is equivalent] to a known horizontal plane",
                        "horizontal angle at the deck corner", A("deck_corner"), "the deck", A("deck")))
    out.append(_compare("a horizontal plane = two or more vertical planes (levelling)",
                        "this is the same as the preceding instance of two or more vertical planes",
                        "the deck", A("deck"), "two rock faces", A("rock_face_1", "rock_face_2")))
    out.append(_compare("a vertical line = a horizontal plane (both level the model)",
                        "the z'-axis becomes parallel to the Z-axis in both",
                        "vertical line (gnomon)", A("gnomon"), "the deck", A("deck")))
    claims = [
        ("one vertical plane does not level the model", "rock_face_1",
         lambda d: d.rank == 1 and not {"omega", "phi"} <= set(d.determined)),
        ("two parallel vertical planes do not level the model", (plain(c["front_panel"]), plain(c["back_panel"])),
         lambda d: d.rank == 1),
        ("two parallel horizontal lines do not level the model", ("deck_edge_x", "deck_edge_back"),
         lambda d: d.rank == 1),
        ("an inclined plane determines nothing", "slab", lambda d: d.rank == 0),
        ("an inclined line determines nothing", "strut", lambda d: d.rank == 0),
        ("a known angle alone determines nothing", "terrain_angle", lambda d: d.rank == 0),
        ("a shape without dimensions determines nothing", "boulder", lambda d: d.rank == 0),
        ("a shape with a known dimension determines the scale only", "boulder_sized",
         lambda d: d.rank == 1 and d.determined == ["s"]),
        ("distances determine only the scale", ("base", "gnomon_length"),
         lambda d: d.rank == 1 and d.determined == ["s"]),
        ("one horizontal line gives a single rotation", "deck_edge_x", lambda d: d.rank == 1),
        ("a vertical plane parallel to XZ fixes omega and kappa", "front_panel",
         lambda d: d.rank == 2 and d.determined == ["omega", "kappa"]),
        ("horizontal angle with a side along Y, apex as origin: all but the scale",
         ("deck_corner_along_Y", "apex_origin"),
         lambda d: d.rank == 6 and d.determined == ["omega", "phi", "kappa", "Cx", "Cy", "Cz"]),
    ]
    for claim, names, test in claims:
        names = (names,) if isinstance(names, (str, ControlItem)) else names
        d = A(*names)
        out.append({"claim": claim, "paper": claim, "cases": [", ".join(n if isinstance(n, str) else n.name
                                                                        for n in names)],
                    "holds": bool(test(d)), "sense": d.summary(), "ranks": [d.rank], "subspace_gap": None,
                    "fixed": [d.fixed], "free": [d.free]})
    return out


def printed_eq5_rotation(direction, alpha):
    """Eq. (5) exactly as printed: element (3, 1) reads lambda gamma (1 - cos alpha) + mu sin alpha.

    The rotation about the directed line needs - mu sin alpha
    (:func:`photolib.model.rotation.rotation_about_line`); the printed matrix
    is not orthogonal.  Numeric twin of ``photolib.symbolic.rotation.R_line_printed``.
    """
    R = rotation_about_line(direction, alpha)
    lam, mu, gam = np.asarray(direction, float) / np.linalg.norm(direction)
    R[2, 0] = lam * gam * (1.0 - math.cos(alpha)) + mu * math.sin(alpha)
    return R


def printed_eq5_distance_change(model_points, alpha, beta):
    """Largest relative change |d'/d - 1| of the distances between model points turned by the printed Eq. (5).

    The line of Eq. (7) (lambda = cos beta, mu = sin beta, gamma = 0, the
    trace of a vertical plane) and the angle alpha of Eq. (8): the printed
    element (3, 1) is + sin alpha sin beta instead of - sin alpha sin beta.
    The slip is in row 3 only, so Eq. (12), which uses rows 1 and 2, cannot
    see it; it shows when the printed matrix is applied to the model.
    ``model_points``: dict id -> (3,) or an (n, 3) array, n >= 2 distinct points.
    """
    values = model_points.values() if isinstance(model_points, dict) else model_points
    X = np.asarray([np.asarray(v, float) for v in values], dtype=float)
    if X.ndim != 2 or X.shape[1] != 3:
        raise InputError(f"printed_eq5_distance_change: model points must be (n, 3), got shape {X.shape}")
    if not np.all(np.isfinite(X)) or not (np.isfinite(alpha) and np.isfinite(beta)):
        raise InputError("printed_eq5_distance_change: model points, alpha and beta must be finite")
    i, j = np.triu_indices(len(X), k=1)
    d = np.linalg.norm(X[i] - X[j], axis=1)
    if not np.any(d > 0):
        raise InputError("printed_eq5_distance_change: needs at least two distinct model points")
    turned = X @ printed_eq5_rotation((math.cos(beta), math.sin(beta), 0.0), alpha).T
    d_turned = np.linalg.norm(turned[i] - turned[j], axis=1)
    keep = d > 0
    return float(np.max(np.abs(d_turned[keep] / d[keep] - 1.0)))
