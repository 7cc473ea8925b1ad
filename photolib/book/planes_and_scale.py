"""Helpers of the book chapters on the sequential system (notebooks 10-12).

Plots (numpy and matplotlib only) for the chapters on distances and scale
(Eq. (2)-(4)), vertical planes (Eq. (5)-(17)) and horizontal and inclined
planes (Eq. (18)-(19)); they draw only.  More points on a plane of a
simulated scene (for a redundancy curve) come from
photolib.simulation.stereo.extend_plane.

Every plot function draws on the axes given (or on new ones) and returns
the axes; nothing here changes global matplotlib settings.  Figures are
saved with :func:`photolib.plots.common.save_figure`.
"""
from matplotlib import ticker
import matplotlib.pyplot as plt
from mpl_toolkits.mplot3d.art3d import Poly3DCollection
import numpy as np

from ..model.geometry import fit_plane
from ..plots.common import BookError, axes_or_new as _axes, draw_standard_normal

__all__ = ["DISTANCE_COLOURS", "distance_kind", "plot_known_distances",
    "plot_scale_estimates", "plot_precision_curves", "plot_redundancy", "plot_point_residuals",
    "plot_z_scores", "plot_planes_3d", "plot_side_view", "plot_section"]

DISTANCE_COLOURS = {"camera-camera": "tab:red", "point-point": "tab:blue", "camera-point": "tab:green"}


# --------------------------------------------------------------------------- scene helper

def distance_kind(item, camera_ids):
    """'camera-camera' (Eq. (3), the base), 'point-point' or 'camera-point' (Eq. (4)) of a distance item."""
    if item.kind != "distance":
        raise BookError(f"{item.label}: not a distance")
    cameras = sum(p in camera_ids for p in item.points)
    return ("point-point", "camera-point", "camera-camera")[cameras]


# --------------------------------------------------------------------------- distances and scale

def plot_known_distances(coordinates, items, camera_ids=(), background=None, ax=None, view=(22, -58)):
    """The known distances in 3D object space, one segment per item, coloured by kind.

    ``coordinates`` maps ids to object coordinates (3,); ``background``
    (m, 3) points are drawn faintly; each segment is labelled with its
    length at a third of the way along it.  Equal axis scales.  Returns the
    3D axes.
    """
    ax = _axes(ax, (6.5, 6.0), projection="3d")
    ends = []
    seen = set()
    for item in items:
        kind = distance_kind(item, camera_ids)
        a, b = (np.asarray(coordinates[p], dtype=float) for p in item.points)
        label = None if kind in seen else kind
        seen.add(kind)
        ax.plot(*np.column_stack([a, b]), color=DISTANCE_COLOURS[kind], lw=2, marker="o", ms=3, label=label)
        ax.text(*(a + (b - a) / 3), f" {item.value:.2f}", fontsize=7, color=DISTANCE_COLOURS[kind])
        ends += [a, b]
    E = np.array(ends)
    if background is not None and len(background):
        B = np.asarray(background, dtype=float)
        low, high = E.min(axis=0) - 0.5, E.max(axis=0) + 0.5
        B = B[np.all((B >= low) & (B <= high), axis=1)]
        ax.scatter(*B.T, s=4, color="0.7", depthshade=False)
    cams = [np.asarray(coordinates[c], dtype=float) for c in camera_ids if c in coordinates]
    if cams:
        ax.scatter(*np.array(cams).T, marker="^", s=50, color="k", depthshade=False, label="camera stations")
    middle, half = (E.max(axis=0) + E.min(axis=0)) / 2, (E.max(axis=0) - E.min(axis=0)).max() / 2 * 1.05
    for setter, m in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), middle):
        setter(m - half, m + half)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=view[0], azim=view[1])
    ax.set_xlabel("X (m)")
    ax.set_ylabel("Y (m)")
    ax.set_zlabel("Z (m)")
    ax.tick_params(labelsize=7)
    ax.legend(fontsize=8, loc="upper left")
    return ax


def plot_scale_estimates(labels, ratios, sigmas, estimates, truth=None, ax=None):
    """Each distance's own scale s_i = D_i / d_i with its 1-sigma bar, and the means.

    ``estimates`` maps a legend to (value, standard deviation): drawn as a
    horizontal line with a shaded 1-sigma band; ``truth`` as a dashed black
    line.  Returns the axes.
    """
    ax = _axes(ax, (7.0, 4.5))
    ratios, sigmas = np.asarray(ratios, dtype=float), np.asarray(sigmas, dtype=float)
    if ratios.shape != (len(labels),) or sigmas.shape != ratios.shape:
        raise BookError(f"plot_scale_estimates: {len(labels)} labels, {ratios.size} ratios, {sigmas.size} sigmas")
    x = np.arange(len(labels))
    ax.errorbar(x, ratios, yerr=sigmas, fmt="o", color="0.3", capsize=3, label="$s_i = D_i / d_i$ (1 sigma)")
    for k, (name, (value, std)) in enumerate(estimates.items()):
        colour = f"C{k}"
        ax.axhline(value, color=colour, lw=1.5, label=f"{name}: {value:.6f} ± {std:.1e}")
        ax.axhspan(value - std, value + std, color=colour, alpha=0.15)
    if truth is not None:
        ax.axhline(truth, color="k", ls="--", lw=1, label=f"true s = {truth:.6f}")
    ax.set_xticks(x, labels, rotation=40, ha="right", fontsize=8)
    ax.set_ylabel("scale s")
    ax.legend(fontsize=8, loc="best")
    ax.grid(alpha=0.3)
    return ax


def plot_precision_curves(n, predicted, empirical=None, ax=None, ylabel="standard deviation", title=None):
    """Predicted standard deviations (lines) and Monte Carlo rms errors (markers) against a count.

    ``predicted`` and ``empirical`` map the same legends to arrays over ``n``
    (an empirical series may be missing).  Log-log axes.  Returns the axes.
    """
    ax = _axes(ax, (6.0, 4.5))
    n = np.asarray(n, dtype=float)
    for k, (name, values) in enumerate(predicted.items()):
        values = np.asarray(values, dtype=float)
        if values.shape != n.shape:
            raise BookError(f"plot_precision_curves: series {name!r} has {values.size} values for {n.size} counts")
        ax.plot(n, values, color=f"C{k}", lw=1.5, label=f"{name} (predicted)")
        if empirical and name in empirical:
            ax.plot(n, empirical[name], "o", color=f"C{k}", ms=5, label=f"{name} (rms error, simulation)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xticks(n, [f"{v:g}" for v in n])
    ax.xaxis.set_minor_locator(ticker.NullLocator())
    ax.yaxis.set_minor_locator(ticker.LogLocator(subs=(2.0, 5.0)))
    ax.yaxis.set_minor_formatter(ticker.FuncFormatter(lambda v, _: f"{v:.0e}"))
    ax.yaxis.set_major_formatter(ticker.FuncFormatter(lambda v, _: f"{v:.0e}"))
    ax.set_xlabel("number of known distances n")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title, fontsize=10)
    return ax


# --------------------------------------------------------------------------- redundancy, residuals, errors

def plot_redundancy(curves, ax=None, xlabel="points per control item"):
    """Redundancy against a count: the formula (line) and what the solver reports (markers).

    ``curves`` maps a legend to (counts, solver redundancies, formula
    redundancies), three equal-length sequences.  A series whose markers
    would hide some of an earlier one's (the same numbers) is drawn shifted
    by a tenth of a count to the right.  Returns the axes.
    """
    ax = _axes(ax, (6.0, 4.5))
    markers = "osD^v<>"
    drawn = []
    for k, (name, (n, solved, formula)) in enumerate(curves.items()):
        n, solved, formula = (np.asarray(v, dtype=float) for v in (n, solved, formula))
        if not (n.shape == solved.shape == formula.shape):
            raise BookError(f"plot_redundancy: series {name!r} has unequal lengths")
        points = set(zip(n.tolist(), solved.tolist()))
        shift = 0.1 * sum(1 for earlier in drawn if earlier & points)
        drawn.append(points)
        colour = f"C{k}"
        ax.plot(n + shift, formula, color=colour, lw=1.2, alpha=0.7)
        ax.plot(n + shift, solved, markers[k % len(markers)], color=colour, ms=6, mfc="none", mew=1.5,
                label=name + (" (shifted right)" if shift else ""))
    ax.axhline(0, color="0.5", lw=0.8)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("redundancy = conditions - unknowns")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, title="markers: solver, lines: formula", title_fontsize=8)
    return ax


def plot_point_residuals(ids, residuals, sigma, ax=None, title=None):
    """Model-coordinate residuals (n, 3) of points ``ids`` as grouped bars, in units of ``sigma``."""
    ax = _axes(ax, (7.0, 3.5))
    V = np.asarray(residuals, dtype=float)
    if V.shape != (len(ids), 3):
        raise BookError(f"plot_point_residuals: residuals of shape {V.shape} for {len(ids)} points")
    if not sigma > 0:
        raise BookError(f"plot_point_residuals: sigma must be positive, got {sigma}")
    x = np.arange(len(ids))
    for k, c in enumerate("xyz"):
        ax.bar(x + (k - 1) * 0.27, V[:, k] / sigma, width=0.27, color=f"C{k}", label=f"$v_{c}$")
    ax.axhline(0, color="0.3", lw=0.8)
    ax.set_xticks(x, ids, rotation=40, ha="right", fontsize=8)
    ax.set_ylabel("residual / sigma")
    ax.legend(fontsize=8, ncol=3)
    ax.grid(axis="y", alpha=0.3)
    if title:
        ax.set_title(title, fontsize=10)
    return ax


def plot_z_scores(z, ax=None, bins=24, title=None):
    """Histogram of normalized errors (estimate - truth) / std against the standard normal density."""
    ax = _axes(ax, (5.0, 4.0))
    z = np.asarray(z, dtype=float).ravel()
    if z.size == 0 or not np.all(np.isfinite(z)):
        raise BookError("plot_z_scores: needs finite normalized errors")
    edges = np.linspace(-4.0, 4.0, bins + 1)
    ax.hist(np.clip(z, -4.0, 4.0), bins=edges, density=True, color="tab:blue", alpha=0.6,
            label=f"{z.size} normalized errors")
    ax.axvspan(-4.0, -3.0, color="tab:red", alpha=0.08)
    ax.axvspan(3.0, 4.0, color="tab:red", alpha=0.08)
    return draw_standard_normal(ax, "(estimate - truth) / standard deviation", label="standard normal", title=title,
                                color="k", lw=1.5)


# --------------------------------------------------------------------------- planes in 3D

def _hull_2d(uv):
    """Indices of the convex hull of 2D points (monotone chain), counter-clockwise."""
    order = np.lexsort((uv[:, 1], uv[:, 0]))

    def half(indices):
        chain = []
        for i in indices:
            while len(chain) >= 2:
                a, b = uv[chain[-2]], uv[chain[-1]]
                if (b[0] - a[0]) * (uv[i][1] - a[1]) - (b[1] - a[1]) * (uv[i][0] - a[0]) > 0:
                    break
                chain.pop()
            chain.append(i)
        return chain
    lower, upper = half(order), half(order[::-1])
    return lower[:-1] + upper[:-1]


def plot_planes_3d(planes, ax=None, others=None, arrows=None, title=None, view=(20, -60)):
    """Points of planes with a translucent patch (their convex hull in the plane), and arrows.

    ``planes`` maps a label to points (n, 3); ``others`` (m, 3) are drawn as
    small grey dots; ``arrows`` maps a label to (origin (3,), vector (3,),
    colour).  Equal axis scales.  Returns the 3D axes.
    """
    ax = _axes(ax, (6.0, 5.5), projection="3d")
    everything = []
    for k, (label, P) in enumerate(planes.items()):
        P = np.asarray(P, dtype=float)
        colour = f"C{k}"
        ax.scatter(*P.T, color=colour, s=18, depthshade=False, label=label)
        plane = fit_plane(P)                       # the patch spans the least-squares plane of the points
        centre, (e1, e2) = plane.centroid, plane.in_plane
        uv = np.column_stack([(P - centre) @ e1, (P - centre) @ e2])
        hull = _hull_2d(uv)
        patch = Poly3DCollection([centre + uv[hull, :1] * e1 + uv[hull, 1:] * e2], alpha=0.25, facecolor=colour,
                                 edgecolor=colour)
        ax.add_collection3d(patch)
        everything.append(P)
    if others is not None and len(others):
        O = np.asarray(others, dtype=float)
        ax.scatter(*O.T, color="0.6", s=4, depthshade=False)
        everything.append(O)
    for label, (origin, vector, colour) in (arrows or {}).items():
        origin, vector = np.asarray(origin, dtype=float), np.asarray(vector, dtype=float)
        ax.quiver(*origin, *vector, color=colour, arrow_length_ratio=0.15, lw=2, label=label)
        everything.append(np.array([origin, origin + vector]))
    A = np.vstack(everything)
    middle, half = (A.max(axis=0) + A.min(axis=0)) / 2, (A.max(axis=0) - A.min(axis=0)).max() / 2 * 1.05
    ax.set_xlim(middle[0] - half, middle[0] + half)
    ax.set_ylim(middle[1] - half, middle[1] + half)
    ax.set_zlim(middle[2] - half, middle[2] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=view[0], azim=view[1])
    ax.tick_params(labelsize=7)
    ax.legend(fontsize=7, loc="upper left")
    if title:
        ax.set_title(title, fontsize=10)
    return ax


def plot_side_view(groups, ax=None, horizontal=0, vertical=2, labels=("x'", "z'"), title=None):
    """A side view of levelled coordinates: one marker series per group, its mean height dashed.

    ``groups`` maps a label to points (n, 3); ``horizontal`` and ``vertical``
    are the coordinate indices drawn.  Returns the axes.
    """
    ax = _axes(ax, (6.0, 4.0))
    for k, (label, P) in enumerate(groups.items()):
        P = np.asarray(P, dtype=float)
        colour = f"C{k}"
        ax.plot(P[:, horizontal], P[:, vertical], "o", color=colour, ms=5, label=label)
        ax.axhline(P[:, vertical].mean(), color=colour, ls="--", lw=0.8)
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title, fontsize=10)
    return ax


def plot_section(groups, horizontal, arrows=None, ax=None, title=None, labels=("h", "z'")):
    """Points projected on the vertical section spanned by ``horizontal`` and the z axis of their frame.

    ``groups`` maps a label to points (n, 3) (drawn centred on their common
    mean); ``horizontal`` (3,) is made horizontal and unit; ``arrows`` maps a
    label to (vector (3,), colour), drawn from the centre.  Looking along a
    plane's trace (``horizontal`` = its horizontal normal) a vertical plane is
    a vertical segment; looking along its normal it is seen face-on.  Equal
    axis scales.  Returns the axes.
    """
    ax = _axes(ax, (4.5, 4.5))
    h = np.array([horizontal[0], horizontal[1], 0.0], dtype=float)
    if np.linalg.norm(h) < 1e-12:
        raise BookError("plot_section: the horizontal direction is vertical")
    h /= np.linalg.norm(h)
    everything = np.vstack([np.asarray(P, dtype=float) for P in groups.values()])
    centre = everything.mean(axis=0)
    extent = 0.0
    for k, (label, P) in enumerate(groups.items()):
        Q = np.asarray(P, dtype=float) - centre
        u, v = Q @ h, Q[:, 2]
        ax.plot(u, v, "o", color=f"C{k}", ms=5, label=label)
        extent = max(extent, np.abs(u).max(), np.abs(v).max())
    for label, (vector, colour) in (arrows or {}).items():
        vector = np.asarray(vector, dtype=float)
        a, b = vector @ h, vector[2]
        ax.annotate("", xy=(a, b), xytext=(0.0, 0.0),
                    arrowprops=dict(arrowstyle="-|>", color=colour, lw=2, shrinkA=0, shrinkB=0))
        ax.plot([], [], color=colour, lw=2, label=label)
        extent = max(extent, abs(a), abs(b))
    extent *= 1.15
    ax.set_xlim(-extent, extent)
    ax.set_ylim(-extent, extent)
    ax.set_aspect("equal")
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")
    if title:
        ax.set_title(title, fontsize=9)
    return ax
