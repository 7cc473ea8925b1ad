"""The PNG figures of the CLI (--figures): bundle plan with error ellipses, residuals, and the
transformed model of an orientation."""
import io
import math

from matplotlib.figure import Figure
import numpy as np

from ..model.geometry import error_ellipses
from ..plots.common import PLAIN_TEXT, draw_ellipses
from .bundle import is_photo_coordinates, real_components
from .document import Display
from .orientation import transformed_points

FIGURE_SIZE = (8.0, 6.0)
FIGURE_DPI = 120


def _png(fig):
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=FIGURE_DPI, metadata={"Software": None})
    return buffer.getvalue()


#: the 2-D chi-square radius of the 95 % error ellipse, to four decimals
K95 = 2.4477


#: networks up to this many points get every point labelled on the plan; larger ones a label per control item
LABEL_ALL_POINTS = 30
#: photos per figure of residual vectors on the image plane
PHOTOS_PER_FIGURE = 12


def bundle_figures(project, result):
    """{file name: PNG bytes}: plan and elevation with error ellipses and labels, residuals and redundancy
    numbers, and the residual vectors of each photo on its image plane."""
    figures = {"plan.png": _plan_figure(project, result)}
    figures["residuals.png"] = _statistics_figure(project, result)
    figures.update(photo_residual_figures(project, result))
    return figures


def _plan_figure(project, result):
    """Plan (X, Y) and elevation (X, Z) of the points and camera stations, with 95 % error ellipses."""
    show = Display(project.units)
    X = np.array([show.length(v) for p in result.points.values() for v in p]).reshape(-1, 3)
    C = np.array([show.length(v) for e in result.photos.values() for v in e[3:]]).reshape(-1, 3)
    cov = result.point_covariances() / project.units.to_m ** 2
    labels = _plan_labels(project, result, X)
    fig = Figure(figsize=(FIGURE_SIZE[0], 1.3 * FIGURE_SIZE[1]))
    panels = ((fig.add_subplot(2, 1, 1), (0, 1), "plan"), (fig.add_subplot(2, 1, 2), (0, 2), "elevation"))
    for ax, (i, j), title in panels:
        std, angles = error_ellipses(cov[:, [i, j]][:, :, [i, j]])
        half = K95 * std
        extent = float(np.ptp(np.vstack([X[:, [i, j]], C[:, [i, j]]]), axis=0).max()) or 1.0
        exaggeration = 10 ** math.floor(math.log10(0.03 * extent / max(float(np.median(half[:, 1])), 1e-300)))
        ax.scatter(X[:, i], X[:, j], s=4, color="0.3", label="object points")
        draw_ellipses(ax, X[:, [i, j]], half, angles, exaggeration, color="tab:red", linewidth=0.6)
        ax.scatter(C[:, i], C[:, j], marker="^", s=40, color="tab:blue", label="camera stations")
        for pid, c in zip(result.photos, C):
            ax.annotate(pid, (c[i], c[j]), textcoords="offset points", xytext=(4, 4), fontsize=8,
                        color="tab:blue", **PLAIN_TEXT)
        for name, at in labels:
            ax.annotate(name, (at[i], at[j]), textcoords="offset points", xytext=(3, -8), fontsize=6,
                        color="0.25", **PLAIN_TEXT)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel(f"{'XYZ'[i]} ({project.units.length})")
        ax.set_ylabel(f"{'XYZ'[j]} ({project.units.length})")
        ax.set_title(f"{title.capitalize()}: 95 % error ellipses x {exaggeration:g} ({result.datum_method})"
                     + ("" if len(X) <= LABEL_ALL_POINTS else "; labels: control items"), fontsize=10)
    panels[0][0].legend(loc="best", fontsize=8)
    fig.tight_layout()
    return _png(fig)


def _plan_labels(project, result, X):
    """[(label, (3,) position)]: every point of a small network, else each control item at its points' centre."""
    if len(X) <= LABEL_ALL_POINTS:
        return list(zip(result.points, X))
    index = {pid: k for k, pid in enumerate(result.points)}
    labels = []
    for item in project.control:
        rows = [index[p] for p in item.points if p in index]
        if rows:
            labels.append((item.name, X[rows].mean(axis=0)))
    return labels


def photo_residual_figures(project, result):
    """{file name: PNG}: each photo's image points with their residual vectors, enlarged, with a scale arrow.

    Photo coordinates in the file's photo unit, x right and y up (photo coordinates, not pixels).
    """
    show = Display(project.units)
    by_photo = _residuals_by_photo(project, result)
    photos = [pid for pid in result.photos if pid in by_photo]
    figures = {}
    for f, first in enumerate(range(0, len(photos), PHOTOS_PER_FIGURE)):
        group = photos[first:first + PHOTOS_PER_FIGURE]
        columns = min(3, len(group))
        rows = math.ceil(len(group) / columns)
        fig = Figure(figsize=(4.0 * columns, 3.6 * rows + 0.6))
        largest = max(float(np.max(np.hypot(*by_photo[p][1].T))) for p in group)
        for n, pid in enumerate(group):
            xy, v = (np.array([[show.photo(c) for c in row] for row in a]) for a in by_photo[pid])
            _draw_photo_residuals(fig.add_subplot(rows, columns, n + 1), pid, xy, v, show.photo(largest),
                                  project.units.photo_length)
        fig.suptitle("Photo-coordinate residuals on the image plane (x right, y up)")
        fig.tight_layout()
        name = "photo_residuals.png" if len(photos) <= PHOTOS_PER_FIGURE else f"photo_residuals_{f + 1}.png"
        figures[name] = _png(fig)
    return figures


def _residuals_by_photo(project, result):
    """{photo id: ((N, 2) observed photo coordinates, (N, 2) residuals)} in metres, from the collinearity rows."""
    observed = {(o.point, o.photo): o.xy for o in project.photo_coordinates}
    rows = {}
    for o in result.statistics.observations:
        if not is_photo_coordinates(o):
            continue
        for label, v in zip(o.labels, o.residuals):
            point, photo = label.split(" on ", 1)
            if (point, photo) in observed:
                rows.setdefault(photo, []).append((observed[(point, photo)], v))
    return {pid: (np.array([r[0] for r in pairs], float).reshape(-1, 2), np.array([r[1] for r in pairs], float))
            for pid, pairs in rows.items()}


def _draw_photo_residuals(ax, pid, xy, v, largest, unit):
    """One photo: its image points and residual vectors enlarged so the largest spans 8 % of the format."""
    extent = float(np.ptp(xy, axis=0).max()) or 1.0
    scale_value = _round_scale(largest) if largest > 0 else 1.0
    enlarge = 0.08 * extent / scale_value
    ax.scatter(xy[:, 0], xy[:, 1], s=3, color="0.5")
    ax.quiver(xy[:, 0], xy[:, 1], v[:, 0] * enlarge, v[:, 1] * enlarge, angles="xy", scale_units="xy", scale=1,
              color="tab:red", width=0.004)
    x0, y0 = xy[:, 0].min(), xy[:, 1].min() - 0.12 * extent
    ax.quiver([x0], [y0], [scale_value * enlarge], [0.0], angles="xy", scale_units="xy", scale=1, color="k",
              width=0.006)
    ax.annotate(f"{scale_value:g} {unit}", (x0 + scale_value * enlarge, y0), textcoords="offset points",
                xytext=(4, -3), fontsize=7, **PLAIN_TEXT)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(f"{pid}: {len(xy)} points", fontsize=9, **PLAIN_TEXT)
    ax.tick_params(labelsize=7)
    ax.set_xlabel(f"x ({unit})", fontsize=7)
    ax.set_ylabel(f"y ({unit})", fontsize=7)


def _round_scale(value):
    """1, 2 or 5 times a power of ten, near ``value``: the length of the scale arrow."""
    power = 10 ** math.floor(math.log10(value))
    return min((1, 2, 5, 10), key=lambda m: abs(m * power - value)) * power


def _statistics_figure(project, result):
    """Histograms of the w-statistics and of the redundancy numbers."""
    st = result.statistics
    fig = Figure(figsize=FIGURE_SIZE)
    ax1, ax2 = fig.add_subplot(2, 1, 1), fig.add_subplot(2, 1, 2)
    masks = [real_components(project, o) for o in st.observations]
    w = np.concatenate([o.w[m] for o, m in zip(st.observations, masks)]) if masks else np.zeros(0)
    r = np.concatenate([o.redundancy_numbers[m] for o, m in zip(st.observations, masks)]) if masks else np.zeros(0)
    ax1.hist(w, bins=40, color="tab:blue")
    for sign in (-1, 1):
        ax1.axvline(sign * st.critical_w, color="tab:red", linestyle="--")
    ax1.set_xlabel("w-statistic (Baarda)")
    ax1.set_ylabel("observations")
    ax1.set_title(f"Data snooping: {len(st.flagged())} flagged beyond +-{st.critical_w:.2f}")
    ax2.hist(r, bins=40, range=(0.0, 1.0), color="tab:green")
    ax2.set_xlabel("redundancy number")
    ax2.set_ylabel("observations")
    ax2.set_title(f"Redundancy numbers (sum {st.redundancy_number_sum:.1f} = r = {result.redundancy})")
    fig.tight_layout()
    return _png(fig)


def orientation_figures(model, result):
    """{file name: PNG bytes}: the oriented points in plan and elevation, and the residuals."""
    show = Display(model.units)
    points = transformed_points(model, result)
    X = np.array([show.length(v) for X, _ in points.values() for v in X]).reshape(-1, 3)
    controlled = {p for item in model.control for p in item.points}
    mask = np.array([pid in controlled for pid in points])
    fig = Figure(figsize=FIGURE_SIZE)
    ax1, ax2 = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    for ax, (i, j), title in ((ax1, (0, 1), "plan"), (ax2, (0, 2), "elevation (X, Z)")):
        ax.scatter(X[~mask, i], X[~mask, j], s=6, color="0.5", label="model points")
        ax.scatter(X[mask, i], X[mask, j], s=12, color="tab:red", label="points in the control")
        ax.set_xlabel(f"{'XYZ'[i]} ({model.units.length})")
        ax.set_ylabel(f"{'XYZ'[j]} ({model.units.length})")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(title)
    ax1.legend(loc="best", fontsize=7)
    held = ", ".join(result.held) or "none"
    fig.suptitle(f"Eq. (1) with the estimated parameters (held: {held})")
    fig.tight_layout()
    figures = {"oriented_model.png": _png(fig)}

    ids = [pid for pid in points if pid in result.residuals]
    if ids:
        v = np.array([np.asarray(result.residuals[pid], float).reshape(-1) for pid in ids]) / model.sigma
        fig = Figure(figsize=FIGURE_SIZE)
        ax = fig.add_subplot()
        order = np.argsort(-np.abs(v).max(axis=1))[:40]
        for k, axis in enumerate("xyz"):
            ax.bar(np.arange(len(order)) + (k - 1) * 0.27, v[order, k], width=0.27, label=axis)
        ax.set_xticks(np.arange(len(order)))
        ax.set_xticklabels([ids[n] for n in order], rotation=90, fontsize=6, **PLAIN_TEXT)
        ax.axhline(3.29, color="tab:red", linestyle="--")
        ax.axhline(-3.29, color="tab:red", linestyle="--")
        ax.set_ylabel("model-coordinate residual / sigma")
        ax.set_title("Largest model-coordinate residuals")
        ax.legend(fontsize=8)
        fig.tight_layout()
        figures["model_residuals.png"] = _png(fig)
    return figures
