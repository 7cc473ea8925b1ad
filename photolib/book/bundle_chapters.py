"""Helpers of the book chapters on the simultaneous system (notebooks 20-23).

Plots (numpy and matplotlib only) that the chapters on the bundle without
control, distances, planes and lines share.  They draw only: the best
similarity between two point sets is photolib.model.geometry.best_similarity,
the small simulated networks photolib.simulation.networks.small_network.

Every plot function draws on the axes given (or on new ones) and returns the
axes; nothing here changes global matplotlib settings.  Figures are saved
with :func:`photolib.plots.common.save_figure`.
"""
import matplotlib.pyplot as plt
import numpy as np

from ..model.geometry import confidence_radius, error_ellipses
from ..plots.common import BookError, axes_or_new as _axes, draw_ellipses

__all__ = ["FLOOR", "plot_singular_values", "plot_defect_bars",
    "plot_datum_spectrum", "plot_plan_ellipses", "plot_redundancy_groups", "plot_bordered_spy",
    "plot_precision_curves"]

FLOOR = 1e-18            # singular values below it (exact zeros) are drawn at it on log axes


# ----------------------------------------------------------------------------
# plots


def plot_singular_values(values, n_small, ax=None, title=None, floor=FLOOR):
    """Singular values (descending) of a Jacobian on a log axis, the ``n_small`` smallest in red."""
    ax = _axes(ax, (8.0, 4.0))
    s = np.sort(np.asarray(values, dtype=float))[::-1]
    index = np.arange(1, len(s) + 1)
    big = index <= len(s) - n_small
    ax.semilogy(index[big], np.maximum(s[big], floor), ".", color="tab:blue", ms=4,
                label=f"{big.sum()} singular values of the Jacobian")
    ax.semilogy(index[~big], np.maximum(s[~big], floor), "o", color="tab:red", ms=6,
                label=f"the {n_small} smallest: the datum defect")
    ax.set_xlabel("index (descending)")
    ax.set_ylabel("singular value (columns scaled)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="lower left")
    if title:
        ax.set_title(title, fontsize=10)
    return ax


def plot_defect_bars(names, series, ax=None, floor=FLOOR, xlabel="size (scaled)"):
    """Horizontal log-scale bars: one group per transformation ``names``, one bar per series {legend: values}.

    Values below ``floor`` (exact zeros) are drawn at it; the legend says so.
    """
    names = list(names)
    ax = _axes(ax, (7.0, 0.45 * len(names) + 1.5))
    height = 0.8 / max(len(series), 1)
    y = np.arange(len(names))
    floored = False
    for k, (legend, values) in enumerate(series.items()):
        values = np.abs(np.asarray(values, dtype=float))
        if values.shape != (len(names),):
            raise BookError(f"plot_defect_bars: series {legend!r} has {values.size} values for {len(names)} names")
        floored = floored or bool(np.any(values < floor))
        ax.barh(y + (k - (len(series) - 1) / 2) * height, np.maximum(values, floor), height=height, color=f"C{k}",
                label=legend)
    ax.set_xscale("log")
    ax.set_xlim(left=floor / 3)
    ax.set_yticks(y, names, fontsize=8)
    ax.set_ylim(len(names) - 0.5, -0.5)
    ax.set_xlabel(xlabel)
    ax.grid(axis="x", alpha=0.3)
    ax.legend(fontsize=8, loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=1, frameon=False,
              title=f"(values below {floor:.0e}, exact zeros, drawn at {floor:.0e})" if floored else None,
              title_fontsize=7)
    return ax


def plot_datum_spectrum(cases, ax=None, floor=FLOOR):
    """The seven singular values of the scaled J G of each case, free (red) below its tolerance.

    ``cases``: list of (name, photolib.simultaneous.datum.DatumAnalysis).  The count of red
    dots in a column is the datum defect the control leaves.
    """
    ax = _axes(ax, (1.6 * len(cases) + 2.5, 4.5))
    for c, (name, a) in enumerate(cases):
        s = np.maximum(np.asarray(a.singular_values, dtype=float), floor)
        free = np.asarray(a.singular_values) < a.tolerance
        offsets = np.linspace(-0.18, 0.18, len(s))
        ax.scatter(c + offsets[free], s[free], color="#d1495b", s=28, zorder=3,
                   label="free (below the tolerance)" if c == 0 else None)
        ax.scatter(c + offsets[~free], s[~free], color="#4c9a58", s=28, zorder=3,
                   label="fixed by the control" if c == 0 else None)
        ax.hlines(a.tolerance, c - 0.3, c + 0.3, color="black", lw=1, ls="--",
                  label="tolerance" if c == 0 else None)
    ax.set_yscale("log")
    ax.set_ylim(floor / 3, 10.0)
    ax.set_xlim(-0.6, len(cases) - 0.4)
    ax.set_xticks(range(len(cases)), [f"{name}\ndefect {a.defect}" for name, a in cases], fontsize=8)
    ax.set_ylabel("singular values of J G (scaled rows)")
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.0, 0.5), frameon=False)
    ax.text(1.02, 0.02, f"exact zeros drawn at {floor:.0e};\nthe tolerance follows the\nmisclosures of the conditions",
            transform=ax.transAxes, ha="left", va="bottom", fontsize=7)
    return ax


def plot_plan_ellipses(xy, covariances, exaggeration, ax=None, confidence=0.95, colour="tab:blue", label=None,
                       marker_size=4, zero_label="held (zero covariance)", zero_below=1e-8):
    """Plan-view points (M, 2) with the ``confidence`` ellipses of their (M, 2, 2) covariances.

    The ellipse half-axes are k sqrt(eigenvalue), k the 2-D chi-square
    radius, enlarged ``exaggeration`` times.  A covariance whose largest
    standard deviation is below ``zero_below`` (a held point; units of xy)
    draws no ellipse but a square marker, labelled ``zero_label``.
    """
    ax = _axes(ax, (7.0, 7.0))
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    C = np.asarray(covariances, dtype=float).reshape(-1, 2, 2)
    if len(C) != len(xy):
        raise BookError(f"plot_plan_ellipses: {len(xy)} points but {len(C)} covariances")
    std, angles = error_ellipses(C)
    held = std[:, 1] < zero_below
    draw_ellipses(ax, xy[~held], confidence_radius(confidence) * std[~held], angles[~held], exaggeration,
                  color=colour, lw=0.9)
    ax.scatter(xy[~held, 0], xy[~held, 1], s=marker_size, color="black", zorder=3)
    if held.any():
        ax.scatter(xy[held, 0], xy[held, 1], marker="s", s=90, facecolors="none", edgecolors="tab:red", lw=1.5,
                   zorder=4, label=zero_label)
    if label:
        ax.plot([], [], color=colour, lw=0.9, label=label)
    ax.set_aspect("equal")
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Y [m]")
    return ax


def plot_redundancy_groups(groups, ax=None, title=None):
    """Redundancy numbers per group of observations {label: values}: strip plot and group means.

    The strip offsets are deterministic (no random jitter).
    """
    ax = _axes(ax, (1.5 * len(groups) + 3.0, 4.5))
    for g, (label, values) in enumerate(groups.items()):
        v = np.asarray(values, dtype=float).reshape(-1)
        if not len(v):
            continue
        order = np.argsort(np.argsort(v))
        offsets = 0.3 * ((order * 0.6180339887) % 1.0 - 0.5)
        ax.scatter(g + offsets, v, s=8, color=f"C{g}", alpha=0.7)
        ax.hlines(v.mean(), g - 0.35, g + 0.35, color="black", lw=2)
        ax.text(g + 0.38, v.mean(), f"{v.mean():.2f}", va="center", fontsize=8)
    ax.set_xticks(range(len(groups)), [f"{label}\n({np.size(v)})" for label, v in groups.items()], fontsize=8)
    ax.set_ylim(-0.03, 1.03)
    ax.set_xlim(-0.6, len(groups) - 0.2)
    ax.set_ylabel("redundancy number r_i = (Q_vv P)_ii")
    ax.grid(axis="y", alpha=0.3)
    if title:
        ax.set_title(title, fontsize=10)
    return ax


def plot_bordered_spy(matrix, blocks, ax=None, title=None, marker_size=2.0):
    """Non-zero pattern of a bordered normal matrix with its blocks outlined.

    ``blocks``: list of (label, size) along the diagonal, in order (e.g.
    ("points", 18), ("photos", 12), ("constraints", 3)); the sizes must add
    up to the order of the matrix.
    """
    M = np.asarray(matrix, dtype=float)
    sizes = [int(s) for _, s in blocks]
    if M.ndim != 2 or M.shape[0] != M.shape[1] or sum(sizes) != M.shape[0]:
        raise BookError(f"plot_bordered_spy: block sizes {sizes} do not add up to the matrix order {M.shape}")
    ax = _axes(ax, (6.0, 6.0))
    nonzero = np.abs(M) > 1e-12 * np.abs(M).max()
    ax.spy(nonzero, markersize=marker_size, color="black")
    edges = np.concatenate([[0], np.cumsum(sizes)]) - 0.5
    for e in edges[1:-1]:
        ax.axhline(e, color="tab:red", lw=0.8)
        ax.axvline(e, color="tab:red", lw=0.8)
    centres = 0.5 * (edges[:-1] + edges[1:])
    ax.set_xticks(centres, [label for label, _ in blocks], fontsize=8, rotation=30, ha="right")
    ax.set_yticks(centres, [label for label, _ in blocks], fontsize=8)
    ax.tick_params(top=False, labeltop=False, bottom=True, labelbottom=True)
    if title:
        ax.set_title(title, fontsize=10)
    return ax


def plot_precision_curves(x, series, ax=None, xlabel="", ylabel="", logy=True):
    """One line with markers per series {legend: values (len(x),)} against ``x``."""
    ax = _axes(ax, (7.0, 4.5))
    for legend, values in series.items():
        values = np.asarray(values, dtype=float)
        if values.shape != (len(x),):
            raise BookError(f"plot_precision_curves: series {legend!r} has {values.size} values for {len(x)} x")
        ax.plot(x, values, "o-", label=legend)
    if logy:
        ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    return ax

