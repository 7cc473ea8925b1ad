"""The seven transformations of Eq. (1) in words (photolib.model.transformations), one wording for both systems."""
import math

import numpy as np

from photolib.model.transformations import TRANSFORMATIONS, in_words
from photolib.sequential import determinability
from photolib.simultaneous import datum

E = np.eye(7)


def test_elementary_transformations_are_named_as_the_datum_status():
    free, fixed = in_words(E)
    assert free == list(TRANSFORMATIONS) and fixed == []
    free, fixed = in_words(np.zeros((7, 0)))
    assert free == [] and fixed == list(TRANSFORMATIONS)


def test_free_in_the_order_of_eq_1_and_fixed_the_complement():
    free, fixed = in_words(E[:, [6, 3, 0, 4, 5]])
    assert free == ["scale", "rotation about Z", "translation along X", "translation along Y", "translation along Z"]
    assert fixed == ["rotation about X", "rotation about Y"]
    free, fixed = in_words(E[:, [4]])
    assert free == ["translation along X"] and "translation along Y" in fixed and "scale" in fixed


def test_a_rotation_about_another_axis_is_named_by_its_axis_and_point():
    axis = np.array([1.0, 1.0, 0.0]) / math.sqrt(2)
    free, fixed = in_words(np.r_[0.0, axis, 0, 0, 0][:, None], centre=np.array([1.0, 2.0, 3.0]))
    assert free == ["rotation about the axis (0.707, 0.707, 0.000) through (1.000, 2.000, 3.000)"]
    assert "rotation about the axis (0.707, -0.707, 0.000)" in fixed and "rotation about Z" in fixed


def test_the_point_of_an_axis_follows_the_passive_rotation_and_the_size():
    v = np.zeros(7)
    v[3], v[4] = 1.0, -2.0       # kappa (passive: turns points by -1 about Z) + translation along X (units of L)
    assert in_words(v[:, None])[0] == ["rotation about Z through (0.000, 2.000, 0.000)"]
    assert in_words(v[:, None], centre=np.array([1.0, 0.0, 0.0]), size=3.0)[0] == \
        ["rotation about Z through (1.000, 6.000, 0.000)"]
    v[6] = 0.5                   # and along the axis: a screw
    assert in_words(v[:, None])[0] == ["rotation about Z through (0.000, 2.000, 0.000) (with a translation along it)"]


def test_no_point_where_free_translations_make_it_arbitrary():
    v = np.zeros(7)
    v[3], v[4] = 1.0, -2.0
    free, _ = in_words(np.column_stack([v, E[:, 4], E[:, 5]]))
    assert free == ["rotation about Z", "translation along X", "translation along Y"]
    free, _ = in_words(np.column_stack([v, E[:, 4]]))       # Y fixed: the axis lies in a plane, named by a point
    assert free[0].startswith("rotation about Z through")


def test_a_scale_is_about_a_point_unless_every_translation_is_free():
    v = np.zeros(7)
    v[0], v[4] = 1.0, -0.5       # displacement (X - c) + L t vanishes at c - L t
    assert in_words(v[:, None], centre=np.zeros(3), size=2.0)[0] == ["scale about the point (1.000, 0.000, 0.000)"]
    assert in_words(np.column_stack([v, E[:, 4:7]]))[0][0] == "scale"


def test_a_rotation_that_changes_the_scale_is_written_as_its_combination():
    v = np.zeros(7)
    v[0], v[1] = 0.5, 1.0
    free, fixed = in_words(v[:, None])
    assert free == ["0.500 scale + 1.000 rotation about X"] and "scale" not in fixed


def test_the_words_do_not_depend_on_the_basis_chosen():
    rng = np.random.default_rng(0)
    basis = E[:, [0, 3, 4, 5, 6]]
    mixed = basis @ np.linalg.qr(rng.normal(size=(5, 5)))[0]
    assert in_words(mixed) == in_words(basis)


def test_both_systems_use_these_words():
    """The datum analysis and the determinability have no wording of their own any more."""
    assert not hasattr(datum, "describe") and not hasattr(determinability, "describe")
    assert datum.TRANSFORMATIONS is TRANSFORMATIONS
