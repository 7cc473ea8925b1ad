"""The determinability plots show what they claim (photolib/plots/sequential.py)."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from photolib.plots.sequential import singular_values_plot  # noqa: E402


def test_the_free_directions_are_drawn_side_by_side_with_their_count():
    rows = [{"case": "five free", "singular_values": [2.0, 0.5, 0.0, 0.0, 0.0, 1e-17, 3e-16]},
            {"case": "none free", "singular_values": [3.0, 2.0, 1.0, 1.0, 1.0, 1.0, 0.5]}]
    fig, ax = plt.subplots()
    try:
        singular_values_plot(rows, ax=ax)
        crosses = [c.get_offsets() for c in ax.collections if len(c.get_offsets()) and c.get_offsets()[0][0] < 1e-8]
        assert len(crosses) == 1 and len(crosses[0]) == 5
        assert len(np.unique(np.round(np.log10(crosses[0][:, 0]), 6))) == 5      # five distinct marks, no stack
        assert np.all(crosses[0][:, 1] == 0)                                      # on the row of "five free"
        assert [t.get_text() for t in ax.texts if t.get_text().isdigit()] == ["5"]
    finally:
        plt.close(fig)
