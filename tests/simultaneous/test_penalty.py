"""A hard condition held exactly (bordered normal equations) or as a penalty (photolib.simultaneous.penalty)."""
from dataclasses import replace

import numpy as np
import pytest

from photolib.leastsquares.layout import Layout
from photolib.leastsquares.reduction import DenseSolution
from photolib.leastsquares.terms import linearize, zero_residuals
from photolib.simulation.mission import simulate_mission
from photolib.simultaneous import datum, penalty
from photolib.simultaneous.bundle import Bundle
from photolib.simultaneous.bundle_terms import BundleError

HELD = [datum.hold_photo("P1")]


@pytest.fixture(scope="module")
def network():
    """Chapter 21's mission: the base observed, the gnomon's length the hard condition, photo P1 held."""
    mission = simulate_mission(2021, n_photos=5, n_points=40)
    by_name = {item.name: item for item in mission.control}
    rng = np.random.default_rng(7)
    approx = {"photos": {p: mission.photos[p].exterior + rng.normal(0, [1e-3] * 3 + [1e-2] * 3)
                         for p in mission.photo_ids},
              "points": {q: x + rng.normal(0, 1e-2, 3) for q, x in mission.object_points.items()}}
    base, gnomon = by_name["base P1-P2"], by_name["gnomon length"]
    exact = Bundle.from_mission(mission, control=[base, replace(gnomon, sigma=None)],
                                approximations=approx).adjust(datum=HELD, statistics=False)
    at = {"photos": exact.photos, "points": exact.points}
    system = penalty.hard_condition_system(Bundle.from_mission(mission, control=[base, gnomon], approximations=at),
                                           gnomon.name, "P1")
    return {"mission": mission, "base": base, "gnomon": gnomon, "approx": approx, "exact": exact, "at": at,
            "system": system}


def test_exact_step_is_the_bundles_bordered_step(network):
    """From the same approximations, the bordered step equals the bundle's own (DenseSolution, P1 held)."""
    m, base, gnomon, approx = network["mission"], network["base"], network["gnomon"], network["approx"]
    system = penalty.hard_condition_system(Bundle.from_mission(m, control=[base, gnomon], approximations=approx),
                                           gnomon.name, "P1")
    ours = penalty.exact_step(system)
    held = Bundle.from_mission(m, control=[base, replace(gnomon, sigma=None)], approximations=approx)
    params, terms, _ = held.build(HELD)
    layout = Layout(params, terms)
    photos, points, *_ = DenseSolution(linearize(params, layout, zero_residuals(layout.terms)), []).corrections()
    theirs = np.array([(photos if kind == "photo" else points)[
        (params.photo_ids if kind == "photo" else params.point_ids).index(name), c] for kind, name, c in system.names])
    assert np.abs(ours - theirs).max() < 1e-8 * np.abs(theirs).max()
    assert np.abs(photos[params.photo_ids.index("P1")]).max() < 1e-12          # the held photo does not move
    held_condition = system.condition @ ours + system.misclosure               # C dx = -w exactly
    assert abs(held_condition[0]) < 1e-9 * abs(system.misclosure[0])


def test_the_bundles_exact_solution_is_the_bordered_fixed_point(network):
    system = network["system"]
    assert np.abs(penalty.exact_step(system)[system.lengths]).max() < 1e-7


def test_penalty_bias_falls_as_sigma_hard_squared(network):
    system = network["system"]
    sigmas = np.array([float(f"1e-{k}") for k in range(1, 9)])
    bias, why = penalty.penalty_bias(system, sigmas)
    fitted = penalty.slope_range(system, sigmas, bias)
    assert fitted.sum() >= 3 and all(w == "ok" for w in why)
    assert abs(penalty.loglog_slope(sigmas[fitted], bias[fitted]) - 2.0) < 0.05
    assert np.all(sigmas[fitted] <= penalty.STIFF * penalty.condition_sigma(system))
    assert bias[0] / bias[1] < 1.1                         # a loose penalty: the bias saturates at the misfit


def test_one_step_bias_is_the_converged_penalty_adjustment(network):
    """The bundle with the gnomon observed with sigma 1e-4 m, iterated, moves by the one-step bias."""
    m, exact = network["mission"], network["exact"]
    observed = Bundle.from_mission(m, control=[network["base"], replace(network["gnomon"], sigma=1e-4)],
                                   approximations=network["at"]).adjust(datum=HELD, statistics=False)
    moved = max(max(np.abs(observed.points[q] - exact.points[q]).max() for q in m.point_ids),
                max(np.abs(observed.photos[p][3:] - exact.photos[p][3:]).max() for p in m.photo_ids))
    one_step = penalty.penalty_bias(network["system"], [1e-4])[0][0]
    assert abs(moved - one_step) < 0.01 * one_step


def test_cholesky_breaks_down_at_a_stiff_penalty_the_bordered_system_does_not(network):
    system = network["system"]
    assert penalty.penalty_step(system, 1e-6)[0] is not None
    dx, why = penalty.penalty_step(system, 1e-14)
    assert dx is None and why
    bias, _ = penalty.penalty_bias(system, [1e-14])
    assert np.isnan(bias[0])
    conditions, bordered = penalty.condition_numbers(system, [1e-2, 1e-6, 1e-8])
    assert bordered < 1e8 and conditions[1] > 10 * conditions[0] and conditions[2] > 50 * conditions[1]
    assert np.isfinite(penalty.exact_step(system)).all()


def test_cholesky_trial_rejects_a_factor_that_lost_the_reference():
    """A positive definite matrix whose penalty swamps the reference: L exists, but L L^T misses the reference."""
    rng = np.random.default_rng(3)
    v = rng.normal(size=(6, 1))
    reference = np.eye(6)
    L, why = penalty.cholesky_trial(reference + 1e14 * v @ v.T, reference)
    assert L is None and "misses" in why
    L, why = penalty.cholesky_trial(reference + v @ v.T, reference)
    assert L is not None and why == "ok"


def test_bad_input_is_named(network):
    m, base, gnomon = network["mission"], network["base"], network["gnomon"]
    bundle = Bundle.from_mission(m, control=[base, gnomon], approximations=network["at"])
    with pytest.raises(BundleError, match="held photo 'P9'"):
        penalty.hard_condition_system(bundle, gnomon.name, "P9")
    with pytest.raises(BundleError, match="'no such item' must be one observed control item"):
        penalty.hard_condition_system(bundle, "no such item", "P1")
    exact = Bundle.from_mission(m, control=[base, replace(gnomon, sigma=None)], approximations=network["at"])
    with pytest.raises(BundleError, match="must be one observed control item"):
        penalty.hard_condition_system(exact, gnomon.name, "P1")
    with pytest.raises(ValueError, match="sigma_hard must be positive"):
        penalty.penalty_normal(network["system"], 0.0)
    with pytest.raises(ValueError, match="finite, positive biases"):
        penalty.loglog_slope([1e-3, 1e-4], [1e-6, np.nan])


def test_the_other_instances_of_the_conditions_term_stay_observations(network):
    """A second observed point-point distance (the same generated term as the gnomon's) stays in N."""
    m, base, gnomon = network["mission"], network["base"], network["gnomon"]
    other = replace(gnomon, points=(m.point_ids[0], m.point_ids[1]), value=float(np.linalg.norm(
        network["at"]["points"][m.point_ids[0]] - network["at"]["points"][m.point_ids[1]])), name="tape")
    with_other = penalty.hard_condition_system(
        Bundle.from_mission(m, control=[base, gnomon, other], approximations=network["at"]), gnomon.name, "P1")
    assert np.trace(with_other.normal) > np.trace(network["system"].normal) * (1 + 1e-9)
    assert len(with_other.condition) == 1
