"""The chapter 30 drawing helpers run on their own (photolib/book/practice.py)."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from photolib.book.practice import plot_defect_by_sensor, plot_penalty_bias, plot_penalty_conditions  # noqa: E402
from photolib.plots.common import BookError  # noqa: E402


def test_the_defect_bars_carry_their_values():
    fig, ax = plt.subplots()
    try:
        plot_defect_by_sensor(["none", "+ IMU", "+ base"], [7, 5, 4], ax=ax)
        assert [p.get_height() for p in ax.patches] == [7, 5, 4]
        assert [t.get_text() for t in ax.texts] == ["7", "5", "4"]
        with pytest.raises(BookError, match="2 labels for 3 defects"):
            plot_defect_by_sensor(["a", "b"], [7, 5, 4], ax=ax)
    finally:
        plt.close(fig)


def test_the_bias_plot_leaves_out_broken_factorizations_and_marks_the_fit():
    sigmas = np.array([1e-2, 1e-3, 1e-4, 1e-5])
    bias = np.array([1e-3, 1e-5, 1e-7, np.nan])
    fig, ax = plt.subplots()
    try:
        plot_penalty_bias(sigmas, bias, [False, True, True, False], 2.0, ax=ax)
        measured, fitted = ax.lines[0], ax.lines[1]
        assert len(measured.get_xdata()) == 3 and list(fitted.get_xdata()) == [1e-3, 1e-4]
        assert "slope 2.00" in fitted.get_label()
    finally:
        plt.close(fig)


def test_the_condition_plot_marks_each_breakdown():
    sigmas = np.array([1e-2, 1e-8, 1e-12])
    fig, ax = plt.subplots()
    try:
        plot_penalty_conditions(sigmas, np.array([1e4, 1e12, np.inf]), 3e4, [False, False, True], ax=ax)
        crosses = [line for line in ax.lines if line.get_label() == "Cholesky breaks down"]
        assert len(crosses) == 1 and list(crosses[0].get_xdata()) == [1e-12]
    finally:
        plt.close(fig)
