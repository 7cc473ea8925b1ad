"""Shape parameters read from the table of kinds (photolib.simultaneous.shapes) and their scaling in the kernel."""
import numpy as np
import pytest

from photolib import conditions
from photolib.leastsquares import terms
from photolib.leastsquares.iterate import _unknown_scales, shape_scales
from photolib.model.control import ControlError
from photolib.model.kinds import KIND_TABLE
from photolib.simultaneous import shapes
from photolib.simultaneous.bundle_terms import fit_circle, fit_sphere


def _sphere_points(rng, centre, r, n=9):
    u = rng.normal(size=(n, 3))
    return centre + r * u / np.linalg.norm(u, axis=1, keepdims=True)


def _circle_points(rng, centre, r, n=7):
    t = rng.uniform(0, 2 * np.pi, n)
    e1, e2 = np.array([1.0, 0.2, 0.1]), np.array([-0.1, 0.3, 1.0])
    e1 /= np.linalg.norm(e1)
    e2 -= (e2 @ e1) * e1
    e2 /= np.linalg.norm(e2)
    return centre + r * (np.outer(np.cos(t), e1) + np.outer(np.sin(t), e2))


def test_the_generic_rule_fits_a_sphere_and_a_circle_like_their_closed_forms(rng):
    """fit_conditions (least squares of the kind's own conditions) agrees with fit_sphere and fit_circle on
    noise-free points: the generic start of a new kind is the same fit, not a different one."""
    centre = np.array([3.0, -2.0, 40.0])
    P = _sphere_points(rng, centre, 0.7)
    np.testing.assert_allclose(shapes.fit_conditions("sphere", P, "boulder"), fit_sphere(P), atol=1e-9)
    C = _circle_points(rng, centre, 2.5)
    np.testing.assert_allclose(shapes.fit_conditions("circle", C, "rim"), fit_circle(C), atol=1e-9)


def test_start_values_follow_the_fit_the_row_names(rng):
    P = _sphere_points(rng, np.zeros(3), 1.0)
    assert KIND_TABLE["sphere"].shape.fit == "fit_sphere"
    np.testing.assert_array_equal(shapes.start_values("sphere", P, "b"), fit_sphere(P, "b"))
    with pytest.raises(ControlError, match="'distance' has no shape parameters"):
        shapes.start_values("distance", P, "d")


def test_the_generic_rule_names_the_item_on_bad_points(rng):
    flat = np.column_stack([rng.normal(size=(6, 2)), np.zeros(6)])
    with pytest.raises(ControlError, match="boulder: the points lie on a plane: they determine no sphere"):
        shapes.fit_conditions("sphere", flat, "boulder")
    with pytest.raises(ControlError, match="rim: the points lie on a line: they determine no circle"):
        shapes.fit_conditions("circle", np.outer(np.arange(5.0), [1, 2, 3]), "rim")
    with pytest.raises(ControlError, match="boulder: a sphere needs at least 5 points, got 4"):
        shapes.fit_conditions("sphere", rng.normal(size=(4, 3)), "boulder")


def test_radius_and_its_gradient_from_the_known_radius_condition(rng):
    abcd = fit_sphere(_sphere_points(rng, np.array([1.0, 2.0, 3.0]), 0.5))
    r = shapes.radius("sphere", abcd)
    assert abs(r - 0.5) < 1e-12
    g = shapes.radius_gradient("sphere", abcd, r)
    h = 1e-6
    numeric = [(shapes.radius("sphere", abcd + h * e) - shapes.radius("sphere", abcd - h * e)) / (2 * h)
               for e in np.eye(4)]
    np.testing.assert_allclose(g, numeric, rtol=1e-7)
    circle = np.array([1.0, 2.0, 3.0, 4.0])
    assert shapes.radius("circle", circle) == 4.0
    np.testing.assert_array_equal(shapes.radius_gradient("circle", circle, 4.0), [0, 0, 0, 1])


def test_the_generic_onto_rule_puts_points_on_the_shape(rng):
    abcd = fit_sphere(_sphere_points(rng, np.array([1.0, 2.0, 3.0]), 0.5))
    X = _sphere_points(rng, np.array([1.0, 2.0, 3.0]), 0.5) + rng.normal(0, 0.01, (9, 3))
    moved = shapes._onto_conditions(KIND_TABLE["sphere"].shape, X, abcd)
    F, _ = conditions.evaluate("sphere", moved, np.broadcast_to(abcd, (9, 4)))
    assert np.abs(F).max() < 1e-12
    np.testing.assert_allclose(moved, shapes.geometry.onto_sphere(X, abcd[:3], 0.5), atol=1e-9)


def test_correction_scales_by_the_units_of_the_shape_parameters():
    """A length: L; a squared length (the sphere's d): 2 L (L + |its lengths|), the rule the sphere always had;
    a pure number (a direction): 1."""
    L = 7.0
    abcd = np.array([3.0, 4.0, 0.0, 1.0])
    np.testing.assert_allclose(shape_scales(KIND_TABLE["sphere"].shape.units, abcd, L), [L, L, L, 2 * L * (L + 5)])
    np.testing.assert_allclose(shape_scales(("length",) * 3 + ("1",) * 3 + ("length",), np.arange(7.0), L),
                               [L, L, L, 1, 1, 1, L])
    P = terms.Parameters(np.zeros((0, 6)), np.zeros((0, 3)), terms.Parameters.stack_shapes([abcd, np.arange(7.0)]),
                         shape_units=[("length",) * 3 + ("length^2",), ("length",) * 3 + ("1",) * 3 + ("length",)])
    _, _, scales, _ = _unknown_scales(P, L)
    assert scales.shape == (2, 7) and scales[0, 3] == 2 * L * (L + 5) and list(scales[1, 3:6]) == [1, 1, 1]


def test_parameters_hold_shapes_of_different_sizes():
    P = terms.Parameters(np.zeros((0, 6)), np.zeros((0, 3)), terms.Parameters.stack_shapes([np.ones(4), np.ones(7)]),
                         shape_units=[("length",) * 4, ("length",) * 7])
    assert P.shapes.shape == (2, 7) and list(P.shape_sizes) == [4, 7] and P.n_unknowns == 11
    assert P.block("shape", [1]).columns == (0, 7) and P.block("shape", [0]).size == 4
    assert np.all(P.shapes[0, 4:] == 0)
    with pytest.raises(ValueError, match="different sizes"):
        P.block("shape", [0, 1])
    with pytest.raises(ValueError, match="shape units"):
        terms.Parameters(np.zeros((0, 6)), np.zeros((0, 3)), np.zeros((1, 4)), shape_units=[("length",) * 5])


def test_a_held_radius_parameter_has_sigma_zero():
    """A circle of exact known radius: R is held, its variance 0 +- the round-off of the shape's covariance block
    (not refused as negative because that block's other elements are many orders larger)."""
    from dataclasses import replace
    from photolib.simulation.mission import simulate_mission
    from photolib.simultaneous.bundle import Bundle
    m = simulate_mission(25, n_photos=4, n_points=40)
    rim = next(i for i in m.control if i.name == "crater rim")
    R = float(fit_circle(np.array([m.object_points[q] for q in rim.points]))[3])
    result = Bundle.from_mission(m, control=[replace(rim, value=R)], approximations="truth").adjust(statistics=False)
    radius, sigma = result.shape_radius("crater rim")        # refused before: "negative beyond round-off"
    assert abs(radius - R) < 1e-12 and 0.0 <= sigma < 1e-9
