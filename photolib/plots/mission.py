"""Plots for the chapters on angles, shapes and the surface mission (numpy and matplotlib only).

Each function draws on the axes given (or on new ones) and returns the
axes; the numbers behind a plot are computed by the caller (the notebook
asserts on them), so these helpers only draw.  Figures are saved with
:func:`photolib.plots.common.save_figure`.

* :func:`plot_mission_plan` -- plan of a simulated mission (photolib.simulation.mission):
  terrain, the points of each control item, camera stations and their views;
* :func:`plot_angle_sensitivity` -- dF/dtheta of Eq. (47) and the error of
  its linearization against theta;
* :func:`plot_reliability_sweep` -- redundancy number and minimal detectable
  bias of one observation against its standard deviation;
* :func:`plot_off_plane` -- heights of points above a plane (the circle of
  Eq. (53)-(54)), several solutions side by side;
* :func:`plot_monte_carlo` -- histogram of repeated estimates against the
  normal density of the predicted standard deviation;
* :func:`plot_control_precision` -- median point standard deviation per
  control set, annotated with the datum defect left;
* :func:`plot_error_comparison` -- sorted point errors of several solutions;
* :func:`plot_error_vectors` -- plan of point errors, exaggerated;
* :func:`plot_point_redundancy` -- plan of the points coloured by the
  redundancy numbers of their photo coordinates.
"""
from matplotlib.lines import Line2D
import matplotlib.pyplot as plt
import numpy as np

from ..model.kinds import KIND_COLOURS
from ..simultaneous.rays import rotation_matrices
from .common import axes_or_new as _axes

__all__ = ["plot_mission_plan", "plot_angle_sensitivity", "plot_reliability_sweep",
    "plot_off_plane", "plot_monte_carlo", "plot_control_precision", "plot_error_comparison",
    "plot_error_vectors", "plot_point_redundancy"]


def _check_same_length(name, *arrays):
    lengths = {len(a) for a in arrays}
    if len(lengths) != 1:
        raise ValueError(f"{name}: the arrays differ in length ({sorted(lengths)})")


# ----------------------------------------------------------------------------
# the scene


def plot_mission_plan(mission, items=None, ax=None, view_length=2.0, annotate_items=True):
    """Plan (X, Y) of a simulated mission with its relative control.

    Terrain points grey; the points of each control item (all of
    ``mission.control``, or ``items``) in the colour of its kind, joined
    in their order (an angle drawn as its two sides from the apex, point 1);
    camera stations as triangles with a line of ``view_length`` metres along
    the viewing direction (the camera's -z axis, the third row of R).
    Control items that join two camera stations are drawn between them.
    """
    ax = _axes(ax, (9.0, 7.5))
    items = mission.control if items is None else list(items)
    control_ids = {p for item in items for p in item.points}
    xyz = mission.object_points
    terrain = np.array([x for q, x in xyz.items() if q not in control_ids]).reshape(-1, 3)
    ax.scatter(terrain[:, 0], terrain[:, 1], s=6, color="lightgrey", label="other object points", zorder=1)
    stations = {p: mission.photos[p].exterior[3:] for p in mission.photo_ids}
    lookup = {**xyz, **stations}
    handles, stacked = {}, {}
    for item in items:
        colour = KIND_COLOURS[item.kind]
        P = np.array([lookup[p] for p in item.points])
        if item.kind.endswith("angle"):
            for side in (1, 2):
                ax.plot(P[[0, side], 0], P[[0, side], 1], color=colour, lw=1.2, zorder=2)
        elif item.kind in ("sphere", "circle") or item.kind.endswith("plane"):
            d = P[:, :2] - P[:, :2].mean(axis=0)            # points in the order of their azimuth
            order = np.argsort(np.arctan2(d[:, 1], d[:, 0]))
            ring = np.r_[order, order[:1]] if item.kind in ("sphere", "circle") else order
            ax.plot(P[ring, 0], P[ring, 1], color=colour, lw=0.8, alpha=0.6, zorder=2)
        else:
            ax.plot(P[:, 0], P[:, 1], color=colour, lw=1.2, zorder=2)
        ax.scatter(P[:, 0], P[:, 1], s=18, color=colour, zorder=3)
        handles.setdefault(item.kind, Line2D([], [], color=colour, marker="o", ms=4, lw=1,
                                             label=item.kind.replace("_", " ")))
        if annotate_items:
            at = P[0, :2] if item.kind.endswith("angle") else P[:, :2].mean(axis=0)
            key = tuple(np.round(at, 1))
            stacked[key] = stacked.get(key, -1) + 1            # labels at one place go one under the other
            left = item.kind.endswith("angle")                 # an angle's name left of its apex
            ax.annotate(item.name, at, textcoords="offset points", ha="right" if left else "left",
                        xytext=(-6 if left else 6, (4 if left else -10) - 9 * stacked[key]), fontsize=7, color=colour,
                        bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.7})
    R = rotation_matrices(mission.exteriors())
    for k, p in enumerate(mission.photo_ids):
        c = stations[p]
        view = -R[k, 2]
        ax.plot([c[0], c[0] + view_length * view[0]], [c[1], c[1] + view_length * view[1]],
                color="tab:red", lw=0.8, ls=":")
        ax.annotate(p, c[:2], textcoords="offset points", xytext=(5, -12), fontsize=8)
    C = np.array(list(stations.values()))
    ax.scatter(C[:, 0], C[:, 1], marker="^", s=70, color="tab:red", zorder=4)
    legend = [Line2D([], [], color="lightgrey", marker="o", ls="", ms=4, label="other object points"),
              Line2D([], [], color="tab:red", marker="^", ls=":", ms=7, label="camera station, view")]
    ax.legend(handles=legend + list(handles.values()), fontsize=7, loc="upper right", ncol=2)
    ax.set_aspect("equal")
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Y [m]")
    ax.set_title(f"Mission plan: {len(mission.photo_ids)} photos, {len(xyz)} object points, "
                 f"{len(items)} control items")
    return ax


# ----------------------------------------------------------------------------
# angles


def plot_angle_sensitivity(theta, sensitivity, relative_error, ax=None, threshold=0.1):
    """|dF/dtheta| of Eq. (47) (left axis) and the relative error of its linearization (right, log).

    ``theta`` (n,) radians, drawn in degrees; ``sensitivity`` (n,) values of
    dF/dtheta; ``relative_error`` (n,) of the first-order term; where it
    exceeds ``threshold`` the angles are shaded.
    """
    _check_same_length("plot_angle_sensitivity", theta, sensitivity, relative_error)
    ax = _axes(ax, (8.0, 4.5))
    degrees = np.degrees(theta)
    relative_error = np.asarray(relative_error, float)
    ax.plot(degrees, np.abs(sensitivity), color="tab:blue", lw=2, label="|dF/dθ| = 2 L12 L13 |sin θ|")
    ax.set_xlabel("angle θ [degrees]")
    ax.set_ylabel("|dF/dθ| [m²/rad]", color="tab:blue")
    ax.set_xlim(0, 180)
    ax.set_ylim(0, 1.25 * np.abs(sensitivity).max())
    bx = ax.twinx()
    bx.semilogy(degrees, relative_error, color="tab:red", lw=1.5, ls="--",
                label="relative error of the linear term")
    bx.set_ylabel("|F - (F0 + A δθ)| / |A δθ|", color="tab:red")
    handles = ax.get_lines() + bx.get_lines()
    bad = relative_error > threshold
    edges = np.flatnonzero(np.diff(np.r_[0, bad.astype(int), 0]))
    for lo, hi in zip(edges[::2], edges[1::2] - 1):
        span = ax.axvspan(degrees[lo], degrees[hi], color="tab:red", alpha=0.15, lw=0,
                          label=f"linear term wrong by more than {100 * threshold:.0f} %")
    if len(edges):
        handles.append(span)
    ax.legend(handles, [h.get_label() for h in handles], fontsize=8, loc="upper center", ncol=2)
    ax.set_title("The cosine law, Eq. (47), loses its grip on θ near 0 and π")
    return ax


def plot_reliability_sweep(sigmas, redundancy_numbers, mdb, ax=None, label="observation", unit="rad"):
    """Redundancy number (left) and minimal detectable bias in units of sigma (right) against sigma.

    ``sigmas``, ``redundancy_numbers``, ``mdb`` (n,): the observation's
    standard deviation, its r_i and its MDB (same unit as sigma).
    """
    _check_same_length("plot_reliability_sweep", sigmas, redundancy_numbers, mdb)
    ax = _axes(ax, (8.0, 4.5))
    sigmas = np.asarray(sigmas, float)
    ax.semilogx(sigmas, redundancy_numbers, "o-", color="tab:green", label="redundancy number r")
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel(f"standard deviation of the {label} [{unit}]")
    ax.set_ylabel("redundancy number r = (Q_vv P)_ii", color="tab:green")
    ax.grid(alpha=0.3)
    bx = ax.twinx()
    bx.loglog(sigmas, np.asarray(mdb, float) / sigmas, "s--", color="tab:purple", label="MDB / σ")
    bx.set_ylabel("minimal detectable bias / σ", color="tab:purple")
    lines = ax.get_lines() + bx.get_lines()
    ax.legend(lines, [line.get_label() for line in lines], fontsize=8, loc="center left")
    ax.set_title(f"Reliability of the {label}: checked by the photos when it is imprecise")
    return ax


# ----------------------------------------------------------------------------
# shapes


def plot_off_plane(azimuth, heights, ax=None, highlight=None, unit_scale=1000.0, unit="mm"):
    """Heights of points above a plane against their azimuth about its centre.

    ``azimuth`` (n,) radians; ``heights`` {solution name: (n,) heights in
    metres}; ``highlight`` an index to ring.  One marker style per solution.
    """
    ax = _axes(ax, (8.0, 4.5))
    azimuth = np.degrees(np.asarray(azimuth, float))
    markers = ("o", "s", "^", "D", "v")
    for k, (name, h) in enumerate(heights.items()):
        _check_same_length("plot_off_plane", azimuth, h)
        ax.scatter(azimuth, unit_scale * np.asarray(h, float), marker=markers[k % len(markers)], s=40,
                   facecolors="none" if k else f"C{k}", edgecolors=f"C{k}", label=name, zorder=3 + k)
    if highlight is not None:
        top = max(unit_scale * np.asarray(h, float)[highlight] for h in heights.values())
        ax.annotate("lifted point", (azimuth[highlight], top), textcoords="offset points", xytext=(10, 8),
                    fontsize=8, arrowprops={"arrowstyle": "->", "lw": 0.8})
    ax.axhline(0.0, color="black", lw=0.8)
    ax.set_xlabel("azimuth about the centre [degrees]")
    ax.set_ylabel(f"height above the circle's plane [{unit}]")
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(alpha=0.3)
    return ax


def plot_monte_carlo(samples, predicted_sigma, true_value=None, ax=None, label="estimate", unit_scale=1000.0,
                     unit="mm", bins=16):
    """Histogram of repeated estimates and the normal density with the predicted sigma.

    ``samples`` (n,) in metres (shown times ``unit_scale``), centred on
    ``true_value`` (or on their mean) so the horizontal axis is the error.
    """
    samples = np.asarray(samples, float)
    if samples.ndim != 1 or len(samples) < 2:
        raise ValueError("plot_monte_carlo: needs a 1-D array of at least two samples")
    ax = _axes(ax, (6.0, 4.0))
    centre = samples.mean() if true_value is None else true_value
    errors = unit_scale * (samples - centre)
    s = unit_scale * predicted_sigma
    ax.hist(errors, bins=bins, range=(-4 * s, 4 * s), density=True, color="tab:blue", alpha=0.5,
            label=f"{len(samples)} runs")
    x = np.linspace(-4 * s, 4 * s, 200)
    ax.plot(x, np.exp(-0.5 * (x / s) ** 2) / (s * np.sqrt(2 * np.pi)), color="black",
            label=f"predicted σ = {s:.2f} {unit}")
    ax.set_xlabel(f"{label} - {'truth' if true_value is not None else 'mean'} [{unit}]")
    ax.set_ylabel("density")
    ax.set_title(f"{label}: empirical std {np.std(errors, ddof=1):.2f} {unit}", fontsize=10)
    ax.legend(fontsize=7, loc="upper left")
    return ax


# ----------------------------------------------------------------------------
# the mission


def plot_control_precision(cases, sigmas, defects, free, ax=None, unit_scale=1000.0, unit="mm", log=True):
    """Bars: the median point standard deviation of each control set, with its datum defect.

    ``cases`` (n,) names; ``sigmas`` (n,) median point sigma in metres;
    ``defects`` (n,) the defect left by the control; ``free`` (n,) short
    words for the free transformations (written after the bar).  ``log``:
    a logarithmic axis (the bars start at half the smallest value).
    """
    _check_same_length("plot_control_precision", cases, sigmas, defects, free)
    ax = _axes(ax, (9.0, 0.55 * len(cases) + 1.5))
    y = np.arange(len(cases))
    values = unit_scale * np.asarray(sigmas, float)
    colours = plt.get_cmap("viridis")(np.asarray(defects, float) / 7.0)
    floor = 0.5 * values.min() if log else 0.0
    ax.barh(y, values - floor, left=floor, color=colours)
    for k, (v, d, f) in enumerate(zip(values, defects, free)):
        ax.text(v * 1.04 if log else v, k, f"  defect {d}: {f}", va="center", fontsize=7)
    ax.set_yticks(y, cases, fontsize=8)
    ax.invert_yaxis()
    if log:
        ax.set_xscale("log")
        ax.set_xlim(floor, values.max() * 8)
    else:
        ax.set_xlim(0, 1.9 * values.max())
    ax.grid(axis="x", alpha=0.3, which="both")
    ax.set_xlabel(f"median point standard deviation sqrt(trace C_XX) [{unit}] (inner constraints)")
    ax.set_title("How each kind of control changes the datum and the precision", fontsize=10)
    return ax


def plot_error_comparison(errors, ax=None, unit_scale=1000.0, unit="mm"):
    """Sorted point errors of several solutions (one curve each, rms in the legend).

    ``errors`` {solution name: (n,) error lengths in metres}.
    """
    ax = _axes(ax, (6.0, 4.5))
    for name, e in errors.items():
        e = unit_scale * np.sort(np.asarray(e, float))
        fraction = (np.arange(len(e)) + 0.5) / len(e)
        ax.plot(e, fraction, lw=2, label=f"{name}: rms {np.sqrt(np.mean(e ** 2)):.1f} {unit}")
    ax.set_xscale("log")
    ax.set_xlabel(f"point error against the truth [{unit}]")
    ax.set_ylabel("fraction of points")
    ax.set_ylim(0, 1)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="lower right")
    return ax


def plot_error_vectors(xy, errors, ax=None, exaggeration=100.0, title=None, height_limit=None):
    """Plan of point errors: arrows of the plan error times ``exaggeration``, colour the height error.

    ``xy`` (n, 2) positions; ``errors`` (n, 3) estimate minus truth in metres;
    ``height_limit`` (metres) the colour range +- (default: the largest
    height error), so that several panels can share one scale.
    """
    xy, errors = np.asarray(xy, float), np.asarray(errors, float)
    _check_same_length("plot_error_vectors", xy, errors)
    ax = _axes(ax, (6.0, 6.0))
    dz = 1000.0 * errors[:, 2]
    limit = 1000.0 * height_limit if height_limit is not None else max(np.abs(dz).max(), 1e-9)
    ax.scatter(xy[:, 0], xy[:, 1], s=3, color="black", zorder=1)
    q = ax.quiver(xy[:, 0], xy[:, 1], exaggeration * errors[:, 0], exaggeration * errors[:, 1], dz,
                  cmap="turbo", clim=(-limit, limit), angles="xy", scale_units="xy", scale=1.0, width=0.005, zorder=2)
    ax.figure.colorbar(q, ax=ax, fraction=0.046, pad=0.02, label="height error [mm]")
    ax.set_aspect("equal")
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Y [m]")
    ax.set_title(title or f"point errors in plan (x {exaggeration:g})", fontsize=10)
    return ax


def plot_point_redundancy(xy, redundancy, rays, stations=None, ax=None):
    """Plan of the object points coloured by the mean redundancy number of their photo coordinates.

    ``xy`` (n, 2); ``redundancy`` (n,) in [0, 1]; ``rays`` (n,) number of
    photos that observe each point (marker size); ``stations`` (k, 2)
    camera stations, drawn as triangles.
    """
    xy = np.asarray(xy, float)
    _check_same_length("plot_point_redundancy", xy, redundancy, rays)
    ax = _axes(ax, (7.0, 6.5))
    rays = np.asarray(rays, int)
    sc = ax.scatter(xy[:, 0], xy[:, 1], c=redundancy, cmap="RdYlGn", vmin=0, vmax=1, s=10 + 8 * rays,
                    edgecolors="black", linewidths=0.3)
    ax.figure.colorbar(sc, ax=ax, fraction=0.046, pad=0.02, label="mean redundancy number of its photo coordinates")
    if stations is not None:
        stations = np.asarray(stations, float)
        ax.scatter(stations[:, 0], stations[:, 1], marker="^", s=60, color="tab:red", label="camera stations")
    for n in sorted(set(rays.tolist())):
        ax.scatter([], [], s=10 + 8 * n, color="white", edgecolors="black", linewidths=0.5, label=f"seen on {n} photos")
    ax.legend(fontsize=7, loc="upper right")
    ax.set_aspect("equal")
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Y [m]")
    ax.set_title("Which points the photos check: redundancy numbers in plan", fontsize=10)
    return ax
