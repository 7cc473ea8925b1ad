"""The chapter 10-12 drawing helpers run on their own (photolib/book/planes_and_scale.py)."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

from photolib.book.planes_and_scale import plot_planes_3d  # noqa: E402


def test_plot_planes_3d_draws_one_patch_for_each_set_of_points():
    tilted = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.5], [1.0, 1.0, 0.5], [0.0, 1.0, 0.0], [0.5, 0.4, 0.25]])
    fig = plt.figure()
    try:
        ax = plot_planes_3d({"deck": tilted, "level": tilted * [1, 1, 0] + [0, 0, 2]}, ax=fig.add_subplot(projection="3d"))
        patches = [c for c in ax.collections if isinstance(c, Poly3DCollection)]
        assert len(patches) == 2
    finally:
        plt.close(fig)
