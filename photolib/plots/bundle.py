"""Plots of the simultaneous system: datum tables, redundancy numbers, data snooping, error ellipses.

Every function draws on the axes given (or on new ones) and returns the
axes; figures are saved with :func:`photolib.plots.common.save_figure`.
"""
from matplotlib.colors import ListedColormap
import matplotlib.pyplot as plt
import numpy as np

from ..model import kinds
from ..model.geometry import confidence_radius, error_ellipses
from ..model.transformations import TRANSFORMATIONS
from .common import PLAIN_TEXT, axes_or_new as _axes, draw_ellipses

__all__ = ["plot_datum_table", "plot_redundancy_numbers", "plot_w_tests", "plot_plan", "KIND_COLOURS"]

#: the kinds' colours (photolib.model.kinds) and those of the other observations
KIND_COLOURS = {"photo coordinates": "tab:blue", **kinds.KIND_COLOURS,
                "approximate point": "tab:grey", "approximate photo": "tab:olive", "minimal constraint": "black"}


def plot_datum_table(cases, ax=None):
    """Cases (rows) x the seven similarity transformations: fixed, partly free or free.

    ``cases``: list of (name, photolib.simultaneous.datum.DatumAnalysis).
    """
    ax = _axes(ax, (9.0, 0.5 * len(cases) + 1.5))
    values = np.array([[0.0 if s == "fixed" else 1.0 if s == "free" else 0.5 for s in a.status.values()]
                       for _, a in cases])
    ax.imshow(values, cmap=ListedColormap(["#4c9a58", "#f2c14e", "#d1495b"]), vmin=0, vmax=1, aspect="auto")
    ax.set_xticks(range(7), [t.replace(" about ", "\nabout ").replace(" along ", "\nalong ") for t in TRANSFORMATIONS],
                  fontsize=8)
    ax.set_yticks(range(len(cases)), [f"{name} (defect {a.defect})" for name, a in cases], fontsize=8)
    for i, (_, a) in enumerate(cases):
        for j, s in enumerate(a.status.values()):
            ax.text(j, i, "fixed" if s == "fixed" else "free" if s == "free" else "partly", ha="center",
                    va="center", fontsize=7, color="white" if s != "partly free" and not s.startswith("partly")
                    else "black")
    ax.set_title("What the control fixes of the datum (similarity transformations, Eq. (1))")
    return ax


def _flat(statistics):
    t = statistics.table()
    return t, np.array(t["kind"])


def _control_part(statistics, key):
    """(labels, values, kinds) of the observed relative control (everything but photo coordinates)."""
    t, kinds = _flat(statistics)
    sel = np.flatnonzero(kinds != "photo coordinates")
    labels = [f"{t['label'][i]}" + (f" [{t['component'][i]}]" if t["kind"][i] in ("control_point",) else "")
              for i in sel]
    return labels, np.asarray(t[key])[sel], kinds[sel]


def plot_redundancy_numbers(statistics, fig=None):
    """Redundancy numbers of every observation: photo coordinates (left), relative control (right).

    Returns the two axes.
    """
    fig = fig or plt.figure(figsize=(10.0, 5.0))
    ax, bx = fig.subplots(1, 2, gridspec_kw={"width_ratios": (3, 1.4)})
    t, kinds = _flat(statistics)
    r = t["redundancy_number"]
    photo = kinds == "photo coordinates"
    comp = np.array(t["component"])
    index = np.arange(photo.sum())
    for c, colour in (("x", "tab:blue"), ("y", "tab:cyan")):
        sel = comp[photo] == c
        ax.scatter(index[sel], r[photo][sel], s=5, color=colour, label=f"photo coordinate {c}")
    mean = statistics.redundancy / len(r)
    ax.axhline(mean, color="black", lw=1, ls="--", label=f"r / n = {mean:.2f} (all observations)")
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("photo coordinate (component)")
    ax.set_ylabel("redundancy number r_i = (Q_vv P)_ii")
    ax.legend(fontsize=8, loc="lower left")
    labels, values, ck = _control_part(statistics, "redundancy_number")
    y = np.arange(len(values))
    bx.barh(y, values, color=[KIND_COLOURS.get(k, "black") for k in ck])
    bx.set_yticks(y, labels, fontsize=7)
    bx.yaxis.tick_right()
    bx.set_xlim(0, 1)
    bx.invert_yaxis()
    bx.set_xlabel("redundancy number")
    bx.set_title("observed relative control", fontsize=9)
    fig.suptitle(f"Redundancy numbers: their sum {statistics.redundancy_number_sum:.1f} is the redundancy "
                 f"{statistics.redundancy}")
    return ax, bx


def plot_w_tests(statistics, fig=None, mark=None):
    """|w| of every observation against Baarda's critical value: photo coordinates and relative control.

    ``mark`` a label to circle (a planted blunder).  Returns the two axes.
    """
    fig = fig or plt.figure(figsize=(10.0, 5.0))
    ax, bx = fig.subplots(1, 2, gridspec_kw={"width_ratios": (3, 1.4)}, sharey=False)
    t, kinds = _flat(statistics)
    photo = kinds == "photo coordinates"
    w = np.abs(t["w"])[photo]
    labels = np.array(t["label"])[photo]
    index = np.arange(len(w))
    ax.scatter(index, w, s=5, color=KIND_COLOURS["photo coordinates"], label="photo coordinates")
    critical = statistics.critical_w
    ax.axhline(critical, color="tab:red", lw=1, ls="--", label=f"critical value {critical:.2f} "
               f"(alpha0 = {statistics.alpha0})")
    if mark is not None and (labels == mark).any():
        hit = np.flatnonzero(labels == mark)
        i = hit[int(np.argmax(w[hit]))]
        ax.scatter([i], [w[i]], s=160, facecolors="none", edgecolors="black", lw=1.5, label=f"planted: {mark}")
    ax.set_xlabel("photo coordinate (component)")
    ax.set_ylabel("|w| (normalized residual)")
    ax.legend(fontsize=8, loc="best")
    names, values, ck = _control_part(statistics, "w")
    y = np.arange(len(values))
    bx.barh(y, np.abs(values), color=[KIND_COLOURS.get(k, "black") for k in ck])
    bx.axvline(critical, color="tab:red", lw=1, ls="--")
    bx.set_yticks(y, names, fontsize=7)
    bx.yaxis.tick_right()
    bx.invert_yaxis()
    bx.set_xlim(0, max(critical * 1.2, np.abs(values).max(initial=0) * 1.1))
    bx.set_xlabel("|w|")
    bx.set_title("observed relative control", fontsize=9)
    fig.suptitle("Data snooping: Baarda's w-test of every observation")
    return ax, bx


def plot_plan(result, ax=None, exaggeration=None, truth=None, confidence=0.95):
    """Plan view (X, Y) of points and camera stations with their error ellipses.

    The ellipses are the ``confidence`` regions of the a priori X, Y
    covariances, enlarged ``exaggeration`` times (default: to about 5 % of
    the extent); ``truth`` {id: xyz} is drawn as crosses.
    """
    ax = _axes(ax, (8.0, 7.0))
    ids = list(result.points)
    X = np.array([result.points[q] for q in ids])
    C = result.point_covariances()[:, :2, :2]
    std, angles = error_ellipses(C)
    axes = confidence_radius(confidence) * std
    extent = np.ptp(X[:, :2], axis=0).max()
    if exaggeration is None:                       # the typical ellipse about 1.5 % of the extent
        target = 0.015 * extent / max(np.percentile(axes[:, 1], 75), 1e-300)
        decade = 10 ** np.floor(np.log10(target))
        exaggeration = decade * max(m for m in (1, 2, 5) if m * decade <= target)
    draw_ellipses(ax, X, axes, angles, exaggeration, color="tab:blue", lw=0.8)
    ax.scatter(X[:, 0], X[:, 1], s=3, color="black", label="object points", zorder=3)
    stations = np.array([e[3:] for e in result.photos.values()])
    ax.scatter(stations[:, 0], stations[:, 1], marker="^", s=60, color="tab:red", label="camera stations")
    for pid, e in result.photos.items():
        ax.annotate(pid, e[3:5], textcoords="offset points", xytext=(4, 4), fontsize=8, **PLAIN_TEXT)
    if truth is not None:
        T = np.array([truth[q] for q in ids])
        ax.scatter(T[:, 0], T[:, 1], marker="x", s=12, color="tab:green", label="truth", lw=0.7)
    ax.set_aspect("equal")
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Y [m]")
    ax.set_title(f"Plan with {int(100 * confidence)} % error ellipses x {exaggeration:g} ({result.datum_method}, "
                 f"defect {result.datum.defect})")
    ax.legend(fontsize=8, loc="upper right")
    return ax
