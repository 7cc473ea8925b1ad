"""Plot helpers shared by the notebooks and the tour (numpy and matplotlib only).

Conventions follow :mod:`photolib.model.rotation`: a rotation matrix R is passive,
``x' = R X``, so the axes of the rotated frame, written in object
coordinates, are the *rows* of R.  Object space is right-handed with Z up.

Every function takes the axes to draw on (or makes its own figure) and
returns what it drew; nothing here changes global matplotlib settings.
Figures are written by :func:`save_figure` at a fixed size and dpi.
"""
import os
from pathlib import Path

from matplotlib.patches import Ellipse
import matplotlib.pyplot as plt
import numpy as np

from ..model.rotation import rotation_about_line, rotation_kappa, rotation_omega, rotation_phi

__all__ = ["FIGURE_DPI", "FIGURE_SIZE", "AXIS_COLOURS", "FIGURES_DIR_VARIABLE", "PlottingError",
    "book_figures_dir", "save_figure", "draw_axes", "draw_angle_arc", "plot_rotation_axes", "draw_points",
    "draw_circle", "draw_sphere", "draw_ellipses", "plot_error_bars", "draw_standard_normal"]

FIGURE_DPI = 150
FIGURE_SIZE = (8.0, 6.0)          # inches, the default size of a saved figure
AXIS_COLOURS = ("tab:red", "tab:green", "tab:blue")
FIGURES_DIR_VARIABLE = "PHOTOLIB_FIGURES_DIR"   # set by `make book-figures` to the tracked figures/
#: text properties for ids and other user text: drawn as written, never read as mathtext or TeX ("$P_{3$")
PLAIN_TEXT = {"parse_math": False, "usetex": False}


class PlottingError(ValueError):
    """A plot helper was given something it cannot draw."""


class BookError(PlottingError):
    """A book helper (photolib.plot_*_book) was given something it cannot use; the message says what."""


def axes_or_new(ax, size=FIGURE_SIZE, projection=None):
    """``ax`` itself, or the axes of a new figure of ``size`` inches (``projection='3d'`` for 3-D)."""
    if ax is None:
        ax = plt.figure(figsize=size).add_subplot(1, 1, 1, projection=projection)
    return ax


def book_figures_dir(root=".."):
    """The folder the book's figures go to: ``$PHOTOLIB_FIGURES_DIR`` when set, else ``<root>/build/figures``.

    ``root`` is the repository root as the notebook sees it (notebooks run in notebooks/).  Only a
    deliberate re-execution of the book (``make book-figures``) sets the variable and rewrites the
    tracked figures/; nbval and the tests write into the ignored build/ folder.
    """
    chosen = os.environ.get(FIGURES_DIR_VARIABLE, "").strip()
    return Path(chosen) if chosen else Path(root) / "build" / "figures"


def save_figure(fig, name, figures_dir=None, size=FIGURE_SIZE, dpi=FIGURE_DPI):
    """Save ``fig`` as ``<figures_dir>/<name>.png`` at a fixed size and dpi.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    name : str
        File name without folder; ``.png`` is appended when missing.
    figures_dir : str or Path or None
        Folder, created when missing (relative to the working directory); None is
        ``book_figures_dir(".")``: build/figures, never the tracked figures/ unless asked for.
    size : (float, float)
        Width and height in inches; the saved PNG is ``size * dpi`` pixels.
    dpi : int

    Returns
    -------
    Path of the written file.
    """
    name = str(name)
    if not name or Path(name).name != name:
        raise PlottingError(f"save_figure: name {name!r} must be a plain file name, without folders")
    if not name.endswith(".png"):
        name += ".png"
    width, height = (float(v) for v in size)
    if not (width > 0 and height > 0):
        raise PlottingError(f"save_figure {name}: size {size} must be positive")
    directory = book_figures_dir(".") if figures_dir is None else Path(figures_dir)
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / name
    fig.set_size_inches(width, height)
    fig.savefig(path, dpi=dpi, format="png", metadata={"Software": None})
    return path


def _as_rotation(R):
    R = np.eye(3) if R is None else np.asarray(R, dtype=float)
    if R.shape != (3, 3):
        raise PlottingError(f"expected a 3x3 rotation matrix, got shape {R.shape}")
    return R


def draw_axes(ax, R=None, origin=(0.0, 0.0, 0.0), length=1.0, labels=("X", "Y", "Z"),
              colours=AXIS_COLOURS, linestyle="-", alpha=1.0, linewidth=2.0):
    """Draw the frame whose axes are the rows of the passive rotation R.

    Parameters
    ----------
    ax : 3D axes (``projection='3d'``)
    R : (3, 3) array or None
        Passive rotation ``x' = R X``; None draws the object axes.
    origin : 3-vector, the frame's origin in object coordinates.
    length : float, drawn length of each axis.
    labels : three strings written at the axis tips (None for no labels, or
        None for one axis to leave that axis unlabelled).

    Returns
    -------
    (3, 3) array of the axis tips (one row per axis).
    """
    R = _as_rotation(R)
    origin = np.asarray(origin, dtype=float)
    tips = origin + length * R
    for k in range(3):
        ax.plot(*np.column_stack([origin, tips[k]]), color=colours[k], linestyle=linestyle,
                alpha=alpha, linewidth=linewidth)
        if labels is not None and labels[k] is not None:
            ax.text(*(origin + 1.12 * length * R[k]), labels[k], color=colours[k],
                    alpha=alpha, fontsize=11, ha="center", va="center")
    return tips


def draw_angle_arc(ax, axis, start, angle, radius=0.6, label=None, colour="black", n=40):
    """Draw the arc swept by ``start`` turned by ``angle`` about ``axis`` (right hand).

    ``axis`` and ``start`` are 3-vectors in object coordinates (``start`` is
    made orthogonal to ``axis``).  The label is written just beyond the middle
    of the arc; an arrowhead marks the sense.  Returns the (n, 3) arc points.
    """
    axis = np.asarray(axis, dtype=float)
    start = np.asarray(start, dtype=float)
    start = start - axis * (start @ axis) / (axis @ axis)
    if np.linalg.norm(start) < 1e-12:
        raise PlottingError("draw_angle_arc: start vector lies along the rotation axis")
    start = start / np.linalg.norm(start)
    steps = np.linspace(0.0, angle, n)
    arc = np.array([radius * rotation_about_line(axis, t) @ start for t in steps])
    ax.plot(*arc.T, color=colour, linewidth=1.5)
    head = arc[-1] - arc[-4]
    ax.quiver(*arc[-4], *head, color=colour, arrow_length_ratio=1.0, linewidth=1.5)
    if label is not None:
        middle = arc[n // 2]
        ax.text(*(1.25 * middle), label, color=colour, fontsize=13, ha="center", va="center")
    return arc


def _frame_axes(ax, title, limit=0.85):
    ax.set_title(title, fontsize=11)
    ax.set_xlim(-limit, limit)
    ax.set_ylim(-limit, limit)
    ax.set_zlim(-limit, limit)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=20, azim=30)
    ax.set_axis_off()


def plot_rotation_axes(omega, phi, kappa, fig=None):
    """Four 3D panels: the turns omega, phi, kappa and the product R = R_kappa R_phi R_omega.

    Each of the first three panels shows the frame before the turn (faint)
    and after it (full), with the arc of the angle about the axis that the
    turn keeps: omega about X, phi about the once-turned y', kappa about the
    twice-turned z''.  The last panel shows the object axes X, Y, Z (Z up)
    and the final frame x, y, z whose axes are the rows of R.  Angles in
    radians.  Returns the figure.
    """
    fig = fig or plt.figure(figsize=(10.0, 9.0))
    R1 = rotation_omega(omega)
    R2 = rotation_phi(phi) @ R1
    R3 = rotation_kappa(kappa) @ R2
    steps = [
        (np.eye(3), R1, 0, 1, "\u03c9", ("X", "Y", "Z"), ("x'", "y'", "z'"),
         "1. \u03c9 about X:  R\u03c9(\u03c9)"),
        (R1, R2, 1, 2, "\u03c6", ("x'", "y'", "z'"), ("x''", "y''", "z''"),
         "2. \u03c6 about y':  R\u03c6(\u03c6) R\u03c9(\u03c9)"),
        (R2, R3, 2, 0, "\u03ba", ("x''", "y''", "z''"), ("x", "y", "z"),
         "3. \u03ba about z'':  R\u03ba(\u03ba) R\u03c6(\u03c6) R\u03c9(\u03c9)"),
    ]
    angles = (omega, phi, kappa)
    for k, (before, after, kept, swept, symbol, old, new, title) in enumerate(steps):
        ax = fig.add_subplot(2, 2, k + 1, projection="3d")
        old = [None if j == kept else name for j, name in enumerate(old)]
        new = [f"{steps[k][5][j]} = {name}" if j == kept else name for j, name in enumerate(new)]
        draw_axes(ax, before, labels=old, linestyle="--", alpha=0.35)
        draw_axes(ax, after, labels=new)
        draw_angle_arc(ax, before[kept], before[swept], angles[k], radius=0.7, label=symbol)
        _frame_axes(ax, title)
    ax = fig.add_subplot(2, 2, 4, projection="3d")
    draw_axes(ax, None, labels=("X", "Y", "Z"), linestyle="--", alpha=0.45)
    draw_axes(ax, R3, labels=("x", "y", "z"))
    _frame_axes(ax, "object axes X, Y, Z (Z up) and the frame of R = R\u03ba R\u03c6 R\u03c9\n"
                    "(rows of R = x, y, z axes;  x' = R X)")
    fig.suptitle("passive sequential rotations, \u03c9 = %.0f\u00b0, \u03c6 = %.0f\u00b0, \u03ba = %.0f\u00b0"
                 % tuple(np.degrees(angles)), fontsize=13)
    fig.subplots_adjust(left=0.02, right=0.98, bottom=0.02, top=0.91, wspace=0.05, hspace=0.1)
    return fig


def draw_points(ax, points, label=None, colour="black", marker="o", size=30, annotate=None):
    """Scatter (n, 3) object points on 3D axes; ``annotate`` gives a name per point."""
    points = np.atleast_2d(np.asarray(points, dtype=float))
    if points.shape[-1] != 3:
        raise PlottingError(f"draw_points: points must have shape (n, 3), got {points.shape}")
    ax.scatter(*points.T, color=colour, marker=marker, s=size, label=label, depthshade=False)
    for name, p in zip(annotate or (), points):
        ax.text(*p, f"  {name}", color=colour, fontsize=10)
    return points


def draw_circle(ax, centre, normal, radius, colour="tab:blue", n=120, **kwargs):
    """The circle of ``radius`` about ``centre`` in the plane with ``normal``; returns its points."""
    centre = np.asarray(centre, dtype=float)
    normal = np.asarray(normal, dtype=float)
    normal = normal / np.linalg.norm(normal)
    helper = np.eye(3)[np.argmin(np.abs(normal))]
    u = np.cross(normal, helper)
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    t = np.linspace(0.0, 2.0 * np.pi, n)
    circle = centre + radius * (np.outer(np.cos(t), u) + np.outer(np.sin(t), v))
    ax.plot(*circle.T, color=colour, **kwargs)
    return circle


def draw_sphere(ax, centre, radius, colour="grey", alpha=0.25, n=24):
    """Wireframe of the sphere of ``radius`` about ``centre``."""
    u, v = np.meshgrid(np.linspace(0.0, 2.0 * np.pi, n), np.linspace(0.0, np.pi, n // 2))
    X = centre[0] + radius * np.cos(u) * np.sin(v)
    Y = centre[1] + radius * np.sin(u) * np.sin(v)
    Z = centre[2] + radius * np.cos(v)
    return ax.plot_wireframe(X, Y, Z, color=colour, alpha=alpha, linewidth=0.6)


def plot_error_bars(labels, series, tolerance=None, ax=None, floor=1e-18):
    """Horizontal log-scale bars, one group per label, one bar per series.

    Parameters
    ----------
    labels : list of str (one per row, e.g. catalogue entries)
    series : dict {legend: sequence of non-negative errors, one per label}
    tolerance : dict {legend: float} or None, drawn as dashed vertical lines
        in the colour of their series
    floor : errors below it (exact zeros) are drawn at it, and the axis says so

    Returns the axes; the legend sits above the plot.
    """
    labels = list(labels)
    if ax is None:
        _, ax = plt.subplots(figsize=(8.0, 0.3 * len(labels) + 1.5))
    height = 0.8 / max(len(series), 1)
    y = np.arange(len(labels))
    floored = False
    for k, (legend, values) in enumerate(series.items()):
        values = np.asarray(values, dtype=float)
        if values.shape != (len(labels),):
            raise PlottingError(f"plot_error_bars: series {legend!r} has {values.size} values "
                                f"for {len(labels)} labels")
        if np.any(values < 0) or not np.all(np.isfinite(values)):
            raise PlottingError(f"plot_error_bars: series {legend!r} holds negative or non-finite errors")
        floored = floored or bool(np.any(values < floor))
        colour = f"C{k}"
        ax.barh(y + (k - (len(series) - 1) / 2) * height, np.maximum(values, floor), height=height,
                color=colour, label=legend)
        if tolerance and legend in tolerance:
            ax.axvline(tolerance[legend], color=colour, linestyle="--", linewidth=1)
    ax.set_xscale("log")
    ax.set_xlim(left=floor / 3)
    ax.set_yticks(y, labels, fontsize=8)
    ax.set_ylim(len(labels) - 0.5, -0.5)
    ax.grid(axis="x", alpha=0.3)
    ax.legend(fontsize=8, loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=min(2, len(series)), frameon=False)
    if floored:
        ax.text(1.0, -0.06, f"errors below {floor:.0e} (exact zeros) drawn at {floor:.0e}",
                transform=ax.transAxes, ha="right", va="top", fontsize=7)
    return ax


def draw_ellipses(ax, centres, half_axes, angles, exaggeration=1.0, **style):
    """Unfilled ellipses at ``centres`` (M, >= 2) with (minor, major) ``half_axes`` (M, 2) and major-axis
    ``angles`` (degrees; photolib.model.geometry.error_ellipses), enlarged ``exaggeration`` times."""
    for centre, half, angle in zip(centres, half_axes, angles):
        ax.add_patch(Ellipse(centre[:2], 2 * exaggeration * half[1], 2 * exaggeration * half[0], angle=angle,
                             fill=False, **style))


def draw_standard_normal(ax, xlabel, label="N(0, 1)", title=None, legend_size=8, **style):
    """The standard normal density over [-4, 4] on a histogram of normalized errors, with the axis
    labels, the legend and the title (``style``: the line's colour, width, ...)."""
    t = np.linspace(-4.0, 4.0, 200)
    ax.plot(t, np.exp(-t * t / 2) / np.sqrt(2 * np.pi), label=label, **style)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("density")
    ax.legend(fontsize=legend_size)
    if title:
        ax.set_title(title, fontsize=10)
    return ax
