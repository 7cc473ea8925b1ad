"""Held parameters and repeated conditions of the general absolute orientation (photolib.sequential.holding)."""
import numpy as np

from photolib.leastsquares import dense
from photolib.leastsquares.linalg import independent_rows
from photolib.commands.simulate import MODEL_SURFACE_CONTROL
from photolib.sequential import holding
from photolib.sequential.object_terms import build_conditions
from photolib.simulation.stereo import stereo_model, surface_scene


def test_repeated_conditions_are_found_block_by_block_as_in_one_test():
    """Lines of 50 points: over 700 conditions, of which the deck edge and the deck corner's side repeat one."""
    model = stereo_model(0, 1e-3, scene=surface_scene(0, line_points=50))
    names = set(MODEL_SURFACE_CONTROL) | {"deck_edge_x", "deck_edge_y", "leg_2", "leg_3", "leg_4"}
    items = [i for i in model.items if i.name in names]
    obs = dense.Observations(model.model_points | model.camera_stations, 1e-3, model.camera_stations)
    terms, _, values = build_conditions(items, obs, dense.Chain.full(0),
                                        lambda ids: np.array([model.model_points[p] for p in ids]))
    F, A, B, rows = dense.assemble(terms, np.concatenate([[1.2, 0.1, 0.2, 0.3, 0.0, 0.0, 0.0], values]),
                                   obs.values)
    assert len(A) > holding.BLOCKWISE_ROWS
    keep = holding.independent_conditions(A, obs.variances)
    np.testing.assert_array_equal(keep, independent_rows(A, obs.variances))
    assert 0 < (~keep).sum() < 5
    assert {rows[k].name for k in np.flatnonzero(~keep)} <= {"deck_edge_y", "deck_corner_along_Y", "deck_edge_x"}
