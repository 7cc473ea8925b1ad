"""The PNG figures of the CLI (--figures): bundle plan with error ellipses, residuals, and the
transformed model of an orientation."""
import io
import math

from matplotlib.figure import Figure
import numpy as np

from ..model.geometry import error_ellipses
from ..plots.common import PLAIN_TEXT, draw_ellipses
from .bundle import real_components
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


def bundle_figures(project, result):
    """{file name: PNG bytes}: plan with error ellipses, residuals and redundancy numbers."""
    show = Display(project.units)
    figures = {}

    fig = Figure(figsize=FIGURE_SIZE)
    ax = fig.add_subplot()
    X = np.array([show.length(v) for p in result.points.values() for v in p]).reshape(-1, 3)
    C = np.array([show.length(v) for e in result.photos.values() for v in e[3:]]).reshape(-1, 3)
    cov = result.point_covariances() / project.units.to_m ** 2
    std, angles = error_ellipses(cov[:, :2, :2])
    half = K95 * std
    sizes = [max(a, 1e-300) for a in half[:, 1]]
    extent = float(np.ptp(np.vstack([X[:, :2], C[:, :2]]), axis=0).max()) or 1.0
    exaggeration = 10 ** math.floor(math.log10(0.03 * extent / max(float(np.median(sizes)), 1e-300)))
    ax.scatter(X[:, 0], X[:, 1], s=4, color="0.3", label="object points")
    draw_ellipses(ax, X, half, angles, exaggeration, color="tab:red", linewidth=0.6)
    ax.scatter(C[:, 0], C[:, 1], marker="^", s=40, color="tab:blue", label="camera stations")
    for pid, (x, y, _) in zip(result.photos, C):
        ax.annotate(pid, (x, y), textcoords="offset points", xytext=(4, 4), fontsize=8, **PLAIN_TEXT)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel(f"X ({project.units.length})")
    ax.set_ylabel(f"Y ({project.units.length})")
    ax.set_title(f"Plan: 95 % error ellipses x {exaggeration:g} ({result.datum_method})")
    ax.legend(loc="best", fontsize=8)
    figures["plan.png"] = _png(fig)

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
    figures["residuals.png"] = _png(fig)
    return figures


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
