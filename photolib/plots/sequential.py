"""Plots for the sequential system: determinability heatmap, singular values, redundancy, the scene.

Each function draws into a given matplotlib Axes (or a new figure) and
returns the Axes; the data behind each plot comes from
photolib.sequential.determinability / photolib.sequential so notebooks can assert on it.
"""
import numpy as np

from ..model.geometry import PARAMETER_SYMBOLS, PARAMETERS
from .common import axes_or_new as _axes



def determinability_heatmap(rows, ax=None):
    """Cases x the seven parameters: the fraction of each parameter the control fixes.

    ``rows`` as from photolib.sequential.paper.paper_cases().  1 (dark) = the
    parameter is determined; 0 = free; between = it enters a fixed
    combination (e.g. one vertical plane fixes a rotation about a horizontal
    axis that is not an object axis).  The rank is written on the right.
    """
    ax = _axes(ax, (7.5, 0.32 * len(rows) + 1.5))
    F = np.array([r["fixed_fraction"] for r in rows])
    im = ax.imshow(F, cmap="Blues", vmin=0.0, vmax=1.0, aspect="auto")
    for i, r in enumerate(rows):
        for j, p in enumerate(PARAMETERS):
            mark = "✓" if p in r["determined"] else ("~" if F[i, j] > 1e-6 else "")
            ax.text(j, i, mark, ha="center", va="center", fontsize=9,
                    color="white" if F[i, j] > 0.6 else "black")
        ax.text(len(PARAMETERS) - 0.3, i, f"rank {r['rank']}", va="center", fontsize=8)
    ax.set_xticks(range(len(PARAMETERS)), PARAMETER_SYMBOLS)
    ax.set_yticks(range(len(rows)), [r["case"] for r in rows], fontsize=8)
    ax.xaxis.tick_top()
    ax.set_xlim(-0.5, len(PARAMETERS) + 0.6)
    ax.figure.colorbar(im, ax=ax, fraction=0.04, pad=0.02, label="fraction fixed by the control")
    ax.set_title("Determinability of the seven parameters of Eq. (1)", fontsize=10, pad=22)
    return ax


def singular_values_plot(rows, ax=None, floor=1e-17, rtol=1e-8):
    """Singular values of each case's whitened Jacobian (log scale), the free directions spread out.

    Values below ``rtol`` times the largest are the free directions. Their values are round-off (or exact
    zeros), so they are drawn side by side across the grey band, one cross each, with their count, instead of
    on top of one another at the floor (as ``book.bundle_chapters.plot_singular_values`` gives each its own
    index): the number of free directions can be read off.
    """
    ax = _axes(ax, (7.5, 0.32 * len(rows) + 1.2))
    band = (floor * 3, 1e-9)                   # where the free directions are drawn, inside the grey band
    for i, r in enumerate(rows):
        sv = np.asarray(r["singular_values"], float)
        top = max(sv.max(), 1.0)
        kept = sv > rtol * top
        ax.scatter(sv[kept], [i] * kept.sum(), color="tab:blue", s=18, zorder=3)
        n_free = int((~kept).sum())
        if n_free:
            spread = np.geomspace(band[1], band[0], n_free) if n_free > 1 else [np.sqrt(band[0] * band[1])]
            ax.scatter(spread, [i] * n_free, color="tab:red", marker="x", s=18, zorder=3)
            ax.text(band[1] * 4, i, str(n_free), color="tab:red", fontsize=7, va="center", ha="left")
    ax.set_xscale("log")
    ax.set_yticks(range(len(rows)), [r["case"] for r in rows], fontsize=8)
    ax.invert_yaxis()
    ax.axvspan(floor / 3, 1e-8, color="0.92", zorder=0)
    ax.text(1e-12, 0.01, "free (numerically zero): one cross each", fontsize=8, ha="center", va="bottom",
            transform=ax.get_xaxis_transform())  # x in data units, y at the foot of the axes, below the last row
    ax.set_xlabel("singular value (per unit coordinate sigma, control-size units)")
    ax.grid(axis="x", alpha=0.3)
    return ax


def redundancy_plot(curves, ax=None):
    """Redundancy (conditions minus unknowns) against the number of points per item."""
    ax = _axes(ax, (6, 4))
    for case, rows in curves.items():
        n, _, _, r = np.array(rows).T
        ax.plot(n, r, marker="o", label=case)
    ax.axhline(0, color="0.5", lw=0.8)
    ax.set_xlabel("points per control item")
    ax.set_ylabel("redundancy")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    return ax


def scene_plot(scene, items=None, ax=None):
    """The object-space scene in plan (X, Y), the points of ``items`` highlighted by item."""
    ax = _axes(ax, (6, 6))
    P = np.array(list(scene.object_points.values()))
    ax.scatter(P[:, 0], P[:, 1], s=6, color="0.7", label="object points")
    C = np.array(list(scene.camera_stations.values()))
    ax.scatter(C[:, 0], C[:, 1], marker="^", color="k", label="camera stations")
    for item in items or []:
        Q = np.array([scene.coordinates[p] for p in item.points])
        ax.plot(Q[:, 0], Q[:, 1], marker="o", ms=4, lw=0.8, label=item.name)
    ax.set_aspect("equal")
    ax.set_xlabel("X (m)")
    ax.set_ylabel("Y (m)")
    ax.legend(fontsize=7, loc="best")
    return ax
