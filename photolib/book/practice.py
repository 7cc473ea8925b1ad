"""Helpers of chapter 30 (today's practice): plots only.

The numbers come from the numeric packages: the determinability of a
sensor's kind from photolib.sequential.determinability, the penalty and the
bordered solutions from photolib.simultaneous.penalty.  Every plot draws on
the axes given (or on new ones) and returns them.
"""
import numpy as np

from ..plots.common import BookError, axes_or_new as _axes

__all__ = ["plot_defect_by_sensor", "plot_penalty_bias", "plot_penalty_conditions"]


def plot_defect_by_sensor(labels, defects, ax=None, title=None):
    """The datum defect left as sensors are added (one bar per step, its value on top)."""
    defects = np.asarray(defects, dtype=int)
    if len(labels) != len(defects):
        raise BookError(f"plot_defect_by_sensor: {len(labels)} labels for {len(defects)} defects")
    ax = _axes(ax, (8.0, 4.0))
    x = np.arange(len(defects))
    ax.bar(x, defects, color="tab:blue", width=0.6)
    for k, d in zip(x, defects):
        ax.text(k, d + 0.1, str(d), ha="center", va="bottom", fontsize=9)
    ax.set_xticks(x, labels, fontsize=8)
    ax.set_ylim(0, 7.9)
    ax.set_ylabel("datum defect (of 7)")
    ax.grid(axis="y", alpha=0.3)
    if title:
        ax.set_title(title, fontsize=10)
    return ax


def plot_penalty_bias(sigmas, bias, fitted, slope, ax=None, unit="m", title=None):
    """log-log: the penalty's bias against sigma_hard, the points of the fit marked, its slope in the legend.

    ``fitted`` is the mask of the fit; nan biases (Cholesky broke down) are left out.
    """
    sigmas, bias, fitted = np.asarray(sigmas, float), np.asarray(bias, float), np.asarray(fitted, bool)
    ax = _axes(ax, (7.0, 4.5))
    ok = np.isfinite(bias)
    ax.loglog(sigmas[ok], bias[ok], "o-", color="tab:blue", ms=4, label="largest coordinate difference")
    ax.loglog(sigmas[fitted], bias[fitted], "o", color="tab:red", ms=8, mfc="none",
              label=f"fitted: slope {slope:.2f}")
    anchor = np.flatnonzero(fitted)[0]
    line = bias[anchor] * (sigmas / sigmas[anchor]) ** 2
    ax.loglog(sigmas, line, ":", color="grey", label=r"$\propto\sigma_{hard}^2$")
    ax.set_xlabel(rf"$\sigma_{{hard}}$ [{unit}]")
    ax.set_ylabel(f"penalty minus exact [{unit}]")
    ax.set_ylim(max(bias[ok].min() / 10, 1e-18), bias[ok].max() * 10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title, fontsize=10)
    return ax


def plot_penalty_conditions(sigmas, penalty, bordered, broken, ax=None, unit="m", title=None):
    """log-log: the condition number of the penalty normal matrix, the bordered one as a line, breakdowns marked."""
    sigmas, penalty, broken = np.asarray(sigmas, float), np.asarray(penalty, float), np.asarray(broken, bool)
    ax = _axes(ax, (7.0, 4.5))
    finite = np.isfinite(penalty)
    top = 10 * np.max(penalty[finite]) if finite.any() else 1e17
    ax.loglog(sigmas[finite], penalty[finite], "o-", color="tab:blue", ms=4, label="penalty normal matrix (Jacobi scaled)")
    ax.axhline(bordered, color="tab:green", label="bordered normal equations (equilibrated)")
    ax.axhline(1 / np.finfo(float).eps, color="grey", ls=":", label="1 / machine epsilon")
    if broken.any():
        ax.loglog(sigmas[broken], np.minimum(np.where(finite, penalty, top), top)[broken], "x", color="tab:red",
                  ms=9, mew=2, label="Cholesky breaks down")
    ax.set_xlabel(rf"$\sigma_{{hard}}$ [{unit}]")
    ax.set_ylabel("condition number")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title, fontsize=10)
    return ax
