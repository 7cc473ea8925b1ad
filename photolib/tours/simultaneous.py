"""Tour section: the simultaneous system (bundle with relative control), Eq. (26)-(54)."""
import numpy as np

from ..model.geometry import best_similarity
from ..simulation.mission import simulate_mission
from ..simultaneous.bundle import Bundle

ORDER = 20
TITLE = "Simultaneous system: bundle adjustment with relative control (Eq. 26-54)"

CASES = [
    ("no control", ()),
    ("distances (27)-(32)", ("gnomon length", "base P1-P2")),
    ("planes (33)-(38)", ("lander deck", "rock face", "inclined slab")),
    ("lines (39)-(46)", ("gnomon vertical", "lander strut", "antenna boom")),
    ("angles (47)-(49)", ("strut angle", "marker angle")),
    ("sphere, circle (50)-(54)", ("boulder r=0.4 m", "boulder of unknown radius", "crater rim")),
]


def _similarity(x, X):
    """The best similarity X ~ s R x + t (Umeyama) as a function of coordinates (..., 3)."""
    fit = best_similarity(x, X)
    mx, mX = x.mean(axis=0), X.mean(axis=0)
    return lambda y: fit.scale * (np.asarray(y) - mx) @ fit.rotation.T + mX


def _similarity_rms(x, X):
    """rms of X - (s R x + t) after the best similarity: the error of the shape."""
    return float(np.sqrt(np.mean(np.sum((_similarity(x, X)(x) - X) ** 2, axis=1))))


def _errors(result, mission):
    """(shape rms after a similarity, rms of distance errors) against the truth, in metres."""
    P = np.array([result.points[q] for q in mission.point_ids])
    T = mission.points_array()
    i, j = np.triu_indices(len(T), 1)
    d = np.linalg.norm(P[i] - P[j], axis=1) - np.linalg.norm(T[i] - T[j], axis=1)
    return _similarity_rms(P, T), float(np.sqrt(np.mean(d ** 2)))


def _approximations(mission, seed, angle=1e-3, station=1e-2, point=1e-2):
    rng = np.random.default_rng(seed)
    return {"photos": {p: mission.photos[p].exterior + rng.normal(0, [angle] * 3 + [station] * 3)
                       for p in mission.photo_ids},
            "points": {q: x + rng.normal(0, point, 3) for q, x in mission.object_points.items()}}


SHORT = {"scale": "s", "rotation about X": "rX", "rotation about Y": "rY", "rotation about Z": "rZ",
         "translation along X": "tX", "translation along Y": "tY", "translation along Z": "tZ"}


def _row(case, result, mission, items):
    shape, distance = _errors(result, mission)
    a = result.datum
    return {"case": case, "items": items, "defect": a.defect,
            "free": " ".join(SHORT.get(w, w) for w in a.free) or "-",
            "sigma0": f"{result.sigma0:.3f}", "redundancy": result.redundancy,
            "misclosure": f"{result.max_misclosure:.1e}", "shape_rms_mm": f"{1000 * shape:.2f}",
            "distance_rms_mm": f"{1000 * distance:.2f}" if a.status["scale"] == "fixed" else "(scale free)"}


def run(figures_dir):
    from ..plots.bundle import plot_datum_table, plot_plan, plot_redundancy_numbers, plot_w_tests
    from ..plots.common import save_figure
    import matplotlib.pyplot as plt

    mission = simulate_mission(1970, n_photos=6)
    by_name = {c.name: c for c in mission.control}
    rows, analyses = [], []
    approx = _approximations(mission, 1)
    for case, names in CASES:
        b = Bundle.from_mission(mission, control=[by_name[n] for n in names], approximations=approx)
        r = b.adjust()
        rows.append(_row(case, r, mission, len(names)))
        analyses.append((case, r.datum))

    # the whole surface mission: the paper's initial values, every control item, a planted blunder
    b = Bundle.from_mission(mission)
    start = b.initial_values()
    full = b.adjust()
    rows.append(_row("surface mission (paper's initial values)", full, mission, len(mission.control)))
    analyses.append(("all relative control", full.datum))
    # a rough start (1 degree, 10 cm, 5 cm): the approach (no shapes, then shapes fitted anew) comes first
    rough = Bundle.from_mission(mission, approximations=_approximations(mission, 2, np.radians(1.0), 0.10, 0.05))
    rough = rough.adjust(statistics=False)
    rows.append({**_row("rough start (1 deg, 10 cm, 5 cm)", rough, mission, len(mission.control)),
                 "iterations": f"{rough.approach.get('iterations', 0)} + {rough.iterations}"})
    bad, index = mission.with_blunder(size=20 * mission.sigma_photo)
    planted = f"{bad.point_ids[bad.point_index[index]]} on {bad.photo_ids[bad.photo_index[index]]}"
    blunder = Bundle.from_mission(bad, approximations={"photos": full.photos, "points": full.points}).adjust()
    found = blunder.statistics.largest()
    rows.append({**_row("with a planted blunder", blunder, mission, len(mission.control)),
                 "largest_w": f"{found[3]:.1f} ({found[1]} {found[2]})",
                 "blunder_found": "yes" if found[1] == planted else "NO"})

    print("free: s scale, rX rY rZ rotations, tX tY tZ translations (about the centroid); errors against the "
          "truth: shape rms after a similarity, distance rms where the control fixes the scale")
    print(f"mission: {len(mission.photo_ids)} photos, {len(mission.point_ids)} points, "
          f"{mission.n_observations} image points, {len(mission.control)} control items")
    print(f"initial values: relative orientation of {start['pair']}, sequential absolute orientation with "
          f"{len(start['absolute_orientation_items'])} items, resection of {', '.join(start['resected'])}")
    for row in rows:
        print(f"  {row['case']:<42} defect {row['defect']}  sigma0 {row['sigma0']}  r {row['redundancy']:>5}  "
              f"misclosure {row['misclosure']}  shape {row['shape_rms_mm']} mm  distances "
              f"{row['distance_rms_mm']}{' mm' if row['distance_rms_mm'][0] != '(' else ''}  free: {row['free']}")
    print(f"rough start: {rough.approach.get('iterations', 0)} iterations of the approach (without shapes and "
          f"holds; shapes then fitted anew: {', '.join(rough.approach.get('shapes', []))}), {rough.iterations} of the "
          f"adjustment; sigma0 {rough.sigma0:.6f} (from the paper's initial values {full.sigma0:.6f})")
    print(full.summary())
    print(f"planted blunder {planted!r} (20 sigma): largest |w| = {abs(found[3]):.1f} at {found[1]} {found[2]}"
          f" -> {'found' if found[1] == planted else 'NOT found'}")

    fig, ax = plt.subplots(figsize=(9, 4.5))
    plot_datum_table(analyses, ax)
    fig.tight_layout()
    save_figure(fig, "simultaneous_datum", figures_dir, size=(9, 4.5))
    fig = plt.figure(figsize=(10, 5))
    plot_redundancy_numbers(full.statistics, fig)
    fig.tight_layout()
    save_figure(fig, "simultaneous_redundancy_numbers", figures_dir, size=(10, 5))
    fig = plt.figure(figsize=(10, 5))
    plot_w_tests(blunder.statistics, fig, mark=planted)
    fig.tight_layout()
    save_figure(fig, "simultaneous_data_snooping", figures_dir, size=(10, 5))
    fig, ax = plt.subplots(figsize=(8, 7))
    P = np.array([full.points[q] for q in mission.point_ids])
    to_result = _similarity(mission.points_array(), P)         # the truth in the datum of the result
    plot_plan(full, ax, truth={q: to_result(x) for q, x in mission.object_points.items()})
    fig.tight_layout()
    save_figure(fig, "simultaneous_plan", figures_dir, size=(8, 7))
    plt.close("all")
    return rows
