"""Helpers of the book chapters on lines, angles and shapes, and the determinability summary (notebooks 13-15).

Plots (numpy and matplotlib only); they draw only.  The subspace tools
behind them, the fixed subspace of a control set and the gap between two
subspaces, are photolib.sequential.determinability.fixed_subspace and
subspace_gap.

Every plot function draws on the axes given (or on new ones) and returns
the axes; nothing here changes global matplotlib settings.  Figures are
saved with :func:`photolib.plots.common.save_figure`.
"""
import math

import matplotlib.pyplot as plt
from matplotlib.ticker import MaxNLocator
import numpy as np

from ..model.geometry import PARAMETER_SYMBOLS, PARAMETERS, fit_line
from ..model.rotation import rotation_kappa
from ..plots.common import BookError, axes_or_new as _axes, draw_standard_normal

__all__ = ["STATUS_COLOURS", "plot_lines_scene",
    "plot_residuals", "plot_normalised_errors", "plot_fixed_rotations", "plot_single_rotation",
    "plot_azimuth_roots", "plot_apex_frame", "plot_error_bars_by_seed", "plot_redundancy_panels",
    "plot_status_grid", "plot_directions"]

STATUS_COLOURS = {"determined": "#1f4e89", "conditional": "#9ecae1", "held": "#f4a259", "free": "#d9d9d9"}


# --------------------------------------------------------------------------- scenes and residuals

def _ordered_along_line(P):
    """Points (n, 3) ordered along their main direction (for drawing a polyline)."""
    c = P - P.mean(axis=0)
    direction = fit_line(P).direction if len(P) > 1 else np.zeros(3)
    return P[np.argsort(c @ direction)]


def plot_lines_scene(scene, items, ax=None, colours=None, elev=22, azim=-58):
    """3D view of the scene (object frame, Z up) with the points of each line item joined.

    ``items`` are ControlItems whose points lie on a line (vertical,
    horizontal or inclined); every other object point is drawn faint and the
    camera stations as black triangles.
    """
    ax = _axes(ax, (8.0, 6.0), projection="3d")
    coords = scene.coordinates
    if not items:
        raise BookError("plot_lines_scene: give at least one line item")
    C = np.array(list(scene.camera_stations.values()))
    used = np.vstack([np.array([coords[p] for i in items for p in i.points], dtype=float), C])
    low, high = used.min(axis=0) - 0.5, used.max(axis=0) + 0.5
    P = np.array(list(scene.object_points.values()))
    near = np.all((P >= low) & (P <= high), axis=1)
    ax.scatter(*P[near].T, s=4, color="0.75", depthshade=False, label="other object points")
    ax.scatter(*C.T, marker="^", s=40, color="black", depthshade=False, label="camera stations")
    for k, item in enumerate(items):
        Q = _ordered_along_line(np.array([coords[p] for p in item.points], dtype=float))
        colour = (colours or {}).get(item.name, f"C{k}")
        ax.plot(*Q.T, color=colour, lw=2.0, marker="o", ms=4, label=f"{item.name} ({item.kind.replace('_', ' ')})")
    ax.set_xlabel("X (m)")
    ax.set_ylabel("Y (m)")
    ax.set_zlabel("Z (m)")
    ax.set_xlim(low[0], high[0])
    ax.set_ylim(low[1], high[1])
    ax.set_zlim(low[2], high[2])
    ax.set_box_aspect(high - low, zoom=0.95)          # equal scale on X, Y and Z
    ax.view_init(elev=elev, azim=azim)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0.0, 1.0))
    return ax


def plot_residuals(residuals, point_ids, sigma=None, ax=None, title=None):
    """Grouped bars of the model-coordinate residuals (x, y, z) of each point.

    ``residuals`` maps point ids to (3,) residuals (``CaseResult.residuals``);
    with ``sigma`` the band +- sigma is shaded.
    """
    ax = _axes(ax, (8.0, 3.5))
    point_ids = list(point_ids)
    missing = [p for p in point_ids if p not in residuals]
    if missing:
        raise BookError(f"plot_residuals: no residuals for {', '.join(map(str, missing))}")
    V = np.array([np.asarray(residuals[p], dtype=float) for p in point_ids])
    x = np.arange(len(point_ids))
    for k, (axis, colour) in enumerate(zip("xyz", ("tab:red", "tab:green", "tab:blue"))):
        ax.bar(x + (k - 1) * 0.27, V[:, k], width=0.27, color=colour, label=f"v_{axis}")
    if sigma:
        ax.axhspan(-sigma, sigma, color="0.9", zorder=0, label="± σ of a model coordinate")
    ax.axhline(0.0, color="0.4", lw=0.8)
    ax.set_xticks(x, point_ids, fontsize=8, rotation=90 if len(point_ids) > 12 else 0)
    ax.set_ylabel("residual (model units)")
    ax.legend(fontsize=7, ncol=4, loc="upper right")
    if title:
        ax.set_title(title, fontsize=10)
    return ax


def plot_normalised_errors(z, labels, ax=None, bins=None, title=None):
    """Histograms of normalised errors (recovered - true) / std, one per parameter, with N(0, 1).

    ``z`` has shape (runs, parameters).  The legend gives the mean of z^2
    (1 when the standard deviations are right).
    """
    ax = _axes(ax, (6.5, 4.0))
    z = np.atleast_2d(np.asarray(z, dtype=float))
    if z.shape[1] != len(labels):
        raise BookError(f"plot_normalised_errors: {z.shape[1]} columns for {len(labels)} labels")
    bins = np.linspace(-4.0, 4.0, 17) if bins is None else bins
    for k, label in enumerate(labels):
        ax.hist(np.clip(z[:, k], -3.99, 3.99), bins=bins, density=True, histtype="step", lw=1.8,
                color=f"C{k}", label=f"{label}: mean z² = {np.mean(z[:, k] ** 2):.2f}")
    return draw_standard_normal(ax, "(recovered − true) / reported standard deviation", title=title, legend_size=7,
                                color="black", lw=1.0, ls="--")


# --------------------------------------------------------------------------- fixed rotations in plan

def plot_fixed_rotations(features, fixed_axes, ax=None, free_axes=(), title=None):
    """Plan view (X right, Y up) of control features and the rotation axes they fix.

    ``features``: list of dicts with ``label``, ``xy`` (n, 2) and ``style``:
    'line' (a horizontal line), 'plane' (the trace of a vertical plane) or
    'vertical' (a vertical line, seen end on).  ``fixed_axes`` / ``free_axes``:
    unit 3-vectors of rotation axes (object frame) drawn through the centre
    of the features: horizontal ones as double arrows (an axis has no
    sense; solid red: fixed, dashed grey: free), the vertical one as a
    circled dot.  The view spans all the
    features with a margin.
    """
    ax = _axes(ax, (4.0, 4.0))
    centres = []
    for k, f in enumerate(features):
        xy = np.atleast_2d(np.asarray(f["xy"], dtype=float))
        centres.append(xy.mean(axis=0))
        style = f.get("style", "line")
        if style == "line":
            ax.plot(*xy.T, color=f"C{k}", lw=2.5, marker="o", ms=4, label=f["label"])
        elif style == "plane":
            ax.plot(*xy.T, color=f"C{k}", lw=7, alpha=0.45, solid_capstyle="butt", label=f["label"])
        elif style == "vertical":
            ax.plot(*xy.mean(axis=0), color=f"C{k}", marker="o", ms=10, mfc="none", mew=2.5, ls="none",
                    label=f["label"])
        else:
            raise BookError(f"plot_fixed_rotations: unknown feature style {style!r}")
    if not centres:
        raise BookError("plot_fixed_rotations: no features to draw")
    every = np.vstack([np.atleast_2d(np.asarray(f["xy"], dtype=float)) for f in features])
    centre = 0.5 * (every.min(axis=0) + every.max(axis=0))
    extent = max(float(np.ptp(every, axis=0).max()), 1.0)
    half_length = 0.45 * extent

    def draw(axis, colour, ls, text):
        a = np.asarray(axis, dtype=float)
        a = a / np.linalg.norm(a)
        a = a * np.sign(a[np.argmax(np.abs(a))])          # an axis has no sense: one sign for all panels
        h = a[:2]
        if np.linalg.norm(h) > 0.2:
            tip = centre + half_length * h / np.linalg.norm(h)
            tail = centre - half_length * h / np.linalg.norm(h)
            ax.annotate("", xy=tip, xytext=tail,
                        arrowprops=dict(arrowstyle="<|-|>", color=colour, lw=1.8, ls=ls))
            ax.text(*(tip + 0.08 * extent * h / np.linalg.norm(h)), text, color=colour, fontsize=8,
                    ha="center", va="center")
        if abs(a[2]) > 0.2:
            ax.plot(*centre, marker="o", ms=14, mfc="none", mec=colour, ls="none")
            ax.plot(*centre, marker=".", ms=6, color=colour, ls="none")
            ax.text(centre[0] + 0.06 * extent, centre[1] - 0.1 * extent, text + " (Z)", color=colour, fontsize=8)

    for axis in free_axes:
        draw(axis, "0.55", "--", "free")
    for axis in fixed_axes:
        draw(axis, "tab:red", "-", "fixed")
    ax.set_aspect("equal")
    ax.set_xlim(centre[0] - 0.7 * extent, centre[0] + 0.7 * extent)
    ax.set_ylim(centre[1] - 0.7 * extent, centre[1] + 0.7 * extent)
    ax.set_xlabel("X (m)")
    ax.set_ylabel("Y (m)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower left")
    if title:
        ax.set_title(title, fontsize=9)
    return ax


# --------------------------------------------------------------------------- Eq. (22): the single rotation

def plot_single_rotation(model_line, rotation, trace_azimuth, object_vertical, axes=None):
    """Three views of one horizontal line and the single rotation of Eq. (22).

    ``model_line`` (n, 3) model coordinates of the line's points;
    ``rotation`` the active rotation x' = R x found for it; ``trace_azimuth``
    the azimuth beta_0 of the line's plan in the model; ``object_vertical``
    the object Z direction written in the model frame (R_true^t e_Z).

    (a) side view of the model (plan distance along beta_0 against z), (b)
    the same after the rotation (the line is level), (c) after the rotation,
    looking along the line: the z' axis and the object vertical, which
    differ by the rotation about the line that one line cannot fix.
    Returns the axes and the angle (degrees) between z' and the vertical.
    """
    if axes is None:
        _, axes = plt.subplots(1, 3, figsize=(12.0, 3.8))
    P = np.asarray(model_line, dtype=float)
    R = np.asarray(rotation, dtype=float)
    h_dir = np.array([math.cos(trace_azimuth), math.sin(trace_azimuth), 0.0])
    up = np.asarray(object_vertical, dtype=float)
    up = up / np.linalg.norm(up)
    span = 1.0
    for ax, pts, v, title in ((axes[0], P, up, "(a) model: the line is tilted"),
                              (axes[1], P @ R.T, R @ up, "(b) after the single rotation: z'_i = z'_1")):
        d = pts - pts[0]
        h, z = d @ h_dir, d[:, 2]
        order = np.argsort(h)
        ax.plot(h[order], z[order], color="tab:blue", marker="o", lw=2, label="the line")
        span = max(np.ptp(h), np.ptp(z), 1e-9)
        base = np.array([h.mean(), z.max() + 0.12 * span])
        vv = np.array([v @ h_dir, v[2]])
        vv = 0.3 * span * vv / max(np.linalg.norm(vv), 1e-12)
        ax.annotate("", xy=base + vv, xytext=base, arrowprops=dict(arrowstyle="-|>", color="tab:red", lw=1.8))
        ax.plot([base[0], base[0] + vv[0]], [base[1], base[1] + 1.15 * vv[1]], alpha=0.0)   # keep it in view
        ax.text(base[0] + 0.04 * span, base[1] + 0.5 * vv[1], "object Z", color="tab:red", fontsize=8)
        ax.axhline(0.0, color="0.6", lw=0.8)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("plan distance along the line (model units)")
        ax.set_ylabel("height above point 1 (model units)" if ax is axes[0] else "z' − z'_1")
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3)
    across = np.array([-math.sin(trace_azimuth), math.cos(trace_azimuth), 0.0])     # the rotation axis
    v = R @ up
    tilt = math.degrees(math.acos(float(np.clip(v[2], -1.0, 1.0))))
    ax = axes[2]
    ax.annotate("", xy=(0, 1), xytext=(0, 0), arrowprops=dict(arrowstyle="-|>", color="black", lw=1.8))
    ax.text(0.03, 1.02, "z'", fontsize=9)
    ax.annotate("", xy=(v @ across, v[2]), xytext=(0, 0), arrowprops=dict(arrowstyle="-|>", color="tab:red", lw=1.8))
    ax.text(v @ across + 0.03, v[2] - 0.1, "object Z", color="tab:red", fontsize=8)
    ax.plot(0, 0, marker="o", ms=9, color="tab:blue", ls="none", label="the line, seen end on")
    ax.set_xlim(-0.6, 0.6)
    ax.set_ylim(-0.15, 1.2)
    ax.set_aspect("equal")
    ax.set_xlabel("along the rotation axis")
    ax.set_title(f"(c) looking along the line: {tilt:.1f}° off level", fontsize=10)
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(alpha=0.3)
    return axes, tilt


# --------------------------------------------------------------------------- Eq. (23)-(25): the azimuth

def plot_azimuth_roots(levelled, roots, axis="Y", ax=None, labels=("apex", "2", "3")):
    """Plan of a levelled horizontal angle turned by each root of Eq. (25).

    ``levelled`` (3, 3): apex, point 2 and point 3 after levelling (x');
    ``roots``: the two values kappa and kappa + pi; each is applied as
    X' = R_kappa x' (Eq. (23)) about the apex.  The root that makes the side
    apex -> point 2 point along +axis is drawn solid, the other dashed.
    """
    ax = _axes(ax, (5.0, 5.0))
    L = np.asarray(levelled, dtype=float)
    if L.shape != (3, 3):
        raise BookError(f"plot_azimuth_roots: expected the three levelled points (3, 3), got {L.shape}")
    k = "XY".index(axis.upper())
    for j, kappa in enumerate(roots):
        Q = (L - L[0]) @ rotation_kappa(kappa).T
        good = Q[1, k] > 0
        style = dict(color="tab:green" if good else "tab:red", ls="-" if good else "--", lw=2.0)
        ax.plot(*Q[[1, 0, 2], :2].T, marker="o", **style,
                label=f"κ = {math.degrees(kappa):.1f}°: side along {'+' if good else '−'}{axis}")
        ax.annotate("", xy=Q[1, :2], xytext=Q[0, :2], arrowprops=dict(arrowstyle="-|>", color=style["color"], lw=2))
        for name, q in zip(labels, Q):
            ax.text(q[0] + 0.04, q[1] + 0.04, name, fontsize=8, color=style["color"])
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.axvline(0.0, color="0.5", lw=0.8)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("X' (model units, apex at the origin)")
    ax.set_ylabel("Y'")
    ax.legend(fontsize=8, loc="lower left")
    ax.grid(alpha=0.3)
    return ax


def plot_apex_frame(transformed, truth, ax=None, title=None):
    """Plan of points after the absolute orientation against their true object coordinates.

    ``transformed`` and ``truth`` map ids to (3,) coordinates; the object
    axes X and Y through the origin are drawn.
    """
    ax = _axes(ax, (5.0, 5.0))
    ids = [p for p in transformed if p in truth]
    if not ids:
        raise BookError("plot_apex_frame: no point is in both the transformed and the true coordinates")
    A = np.array([transformed[p] for p in ids], dtype=float)
    T = np.array([truth[p] for p in ids], dtype=float)
    ax.scatter(T[:, 0], T[:, 1], s=80, facecolor="none", edgecolor="black", label="true object coordinates")
    ax.scatter(A[:, 0], A[:, 1], s=18, color="tab:blue", label="transformed model points")
    for p, a in zip(ids, A):
        ax.text(a[0] + 0.05, a[1] + 0.05, p, fontsize=8)
    top = max(np.abs(T[:, :2]).max(), 1.0) * 1.15
    ax.annotate("", xy=(top, 0), xytext=(0, 0), arrowprops=dict(arrowstyle="-|>", color="tab:red", lw=1.5))
    ax.annotate("", xy=(0, top), xytext=(0, 0), arrowprops=dict(arrowstyle="-|>", color="tab:green", lw=1.5))
    ax.text(top, -0.07 * top, "X", color="tab:red", ha="center")
    ax.text(-0.07 * top, top, "Y", color="tab:green", va="center")
    low = min(T[:, :2].min(), 0.0) - 0.15 * top
    ax.set_xlim(low, 1.1 * top)
    ax.set_ylim(low, 1.1 * top)
    ax.set_aspect("equal")
    ax.set_xlabel("X (m)")
    ax.set_ylabel("Y (m)")
    ax.legend(fontsize=8, loc="center", bbox_to_anchor=(0.5, 0.75))
    ax.grid(alpha=0.3)
    if title:
        ax.set_title(title, fontsize=10)
    return ax


def plot_error_bars_by_seed(series, ax=None, ylabel="recovered − true", k=2.0):
    """Errors with +- k standard deviations, one point per seeded run, one colour per series.

    ``series``: {label: (errors (n,), stds (n,))}.  The title gives, per
    series, the share of runs whose error lies within k standard deviations.
    """
    ax = _axes(ax, (8.0, 3.8))
    width = 0.8 / max(len(series), 1)
    for j, (label, (err, std)) in enumerate(series.items()):
        err, std = np.asarray(err, dtype=float), np.asarray(std, dtype=float)
        if err.shape != std.shape:
            raise BookError(f"plot_error_bars_by_seed: {label}: {err.size} errors for {std.size} deviations")
        x = np.arange(len(err)) + (j - (len(series) - 1) / 2) * width
        inside = np.mean(np.abs(err) <= k * std)
        ax.errorbar(x, err, yerr=k * std, fmt="o", ms=3, lw=1, capsize=2, color=f"C{j}",
                    label=f"{label}: {100 * inside:.0f} % within ±{k:g}σ")
    ax.axhline(0.0, color="black", lw=0.8)
    ax.set_xlabel("seeded run")
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=8, loc="upper right")
    ax.grid(alpha=0.3)
    return ax


# --------------------------------------------------------------------------- the summary chapter

def plot_redundancy_panels(curves, groups, formulas=None, axes=None):
    """Redundancy (conditions minus unknowns) against points per item, one panel per group of cases.

    ``curves``: {case: [(points, conditions, unknowns, redundancy), ...]}
    (photolib.sequential.cases.redundancy_curves); ``groups``: {title:
    [case, ...]}; ``formulas``: optional {case: callable n -> redundancy}
    drawn as thin dashed lines over the range of n.
    """
    if axes is None:
        ncols = min(len(groups), 3)
        nrows = math.ceil(len(groups) / ncols)
        _, axes = plt.subplots(nrows, ncols, figsize=(4.2 * ncols, 3.4 * nrows), squeeze=False)
    flat = np.ravel(axes)
    markers = ("o", "s", "^", "D", "v", "P", "X", "*")
    for ax, (title, cases) in zip(flat, groups.items()):
        for j, case in enumerate(cases):
            if case not in curves:
                raise BookError(f"plot_redundancy_panels: no curve for case {case!r}")
            n, _, _, r = np.array(curves[case], dtype=float).T
            # coinciding curves stay visible: big hollow markers first, smaller ones on top
            ax.plot(n, r, marker=markers[j % len(markers)], ms=11 - 1.3 * j, mfc="none", mew=1.5, lw=1.2,
                    ls=("-", "--", ":", "-.")[j % 4], color=f"C{j}", label=case.replace("_", " "))
            if formulas and case in formulas:
                t = np.arange(n.min(), n.max() + 1)
                ax.plot(t, [formulas[case](int(v)) for v in t], color=f"C{j}", lw=3, alpha=0.25)
        ax.axhline(0.0, color="0.4", lw=0.8)
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("points per control item")
        ax.set_ylabel("redundancy")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6.5, loc="upper left")
    for ax in flat[len(groups):]:
        ax.set_visible(False)
    return axes


def plot_status_grid(rows, ax=None, parameters=PARAMETERS):
    """Control sets x the seven parameters, coloured by the general solver's status.

    ``rows``: list of (label, status dict name -> 'determined' | 'conditional'
    | 'held' | 'free').  Colours in ``STATUS_COLOURS``.
    """
    ax = _axes(ax, (8.0, 0.55 * len(rows) + 1.6))
    for i, (label, status) in enumerate(rows):
        for j, p in enumerate(parameters):
            st = status[p]
            if st not in STATUS_COLOURS:
                raise BookError(f"plot_status_grid: {label}: unknown status {st!r} of {p}")
            ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, facecolor=STATUS_COLOURS[st], edgecolor="white",
                                       lw=2))
            ax.text(j, i, {"determined": "✓", "conditional": "c", "held": "held", "free": "?"}[st],
                    ha="center", va="center", fontsize=8, color="white" if st == "determined" else "black")
    ax.set_xlim(-0.5, len(parameters) - 0.5)
    ax.set_ylim(len(rows) - 0.5, -0.5)
    ax.set_xticks(range(len(parameters)), PARAMETER_SYMBOLS[:len(parameters)])
    ax.xaxis.tick_top()
    ax.set_yticks(range(len(rows)), [label for label, _ in rows], fontsize=8)
    handles = [plt.Rectangle((0, 0), 1, 1, facecolor=c) for c in STATUS_COLOURS.values()]
    ax.legend(handles, list(STATUS_COLOURS), ncol=4, fontsize=8, loc="upper center",
              bbox_to_anchor=(0.5, -0.02), frameon=False)
    return ax


def plot_directions(directions, labels, ax=None, title=None):
    """Directions in the seven parameters, one row each, as a signed heat matrix with their components.

    ``directions`` (k, 7): e.g. the one fixed (or one free) direction of a
    control set, the right singular vector of its whitened Jacobian, in
    (ds, dω, dφ, dκ, dCx, dCy, dCz) (scaled units); each row is drawn with
    the sign that makes its largest component positive.
    """
    ax = _axes(ax, (6.5, 0.55 * len(labels) + 1.4))
    V = np.atleast_2d(np.asarray(directions, dtype=float))
    if V.shape != (len(labels), 7):
        raise BookError(f"plot_directions: expected {len(labels)} directions of 7 components, got {V.shape}")
    V = V / np.linalg.norm(V, axis=1, keepdims=True)
    V = V * np.sign(V[np.arange(len(V)), np.argmax(np.abs(V), axis=1)])[:, None]
    V = np.where(np.abs(V) < 5e-4, 0.0, V)
    ax.imshow(V, cmap="RdBu_r", vmin=-1, vmax=1, aspect="auto")
    for i in range(len(V)):
        for j in range(7):
            if V[i, j] != 0.0:
                ax.text(j, i, f"{V[i, j]:.2f}", ha="center", va="center", fontsize=8,
                        color="white" if abs(V[i, j]) > 0.6 else "black")
    ax.set_xticks(range(7), PARAMETER_SYMBOLS)
    ax.xaxis.tick_top()
    ax.set_yticks(range(len(labels)), labels, fontsize=8)
    if title:
        ax.set_title(title, fontsize=10, pad=20)
    return ax
