"""The paper's rotations and their conventions (photolib/model/rotation.py)."""
import numpy as np
import pytest
import sympy as sp

from photolib.model import rotation
from photolib.model.rotation import (axis_angle_from_matrix, is_rotation, opk_from_matrix,
                                     rotation_about_line, rotation_kappa, rotation_omega, rotation_opk,
                                     rotation_phi)
from photolib.symbolic import rotation as symbolic

TOL = 1e-13


def random_direction(rng):
    d = rng.normal(size=3)
    return d / np.linalg.norm(d)


def assert_rotation(R):
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=TOL)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=TOL)
    assert is_rotation(R)


def numeric(matrix, values):
    """A sympy matrix evaluated at {symbol: value}."""
    return np.array(matrix.subs(values).evalf(20), dtype=float)


w, p, k, a = sp.symbols("omega phi kappa alpha", real=True)
lam, mu, gam = sp.symbols("lambda mu gamma", real=True)


# --------------------------------------------------------------------------
# every constructor is a rotation
# --------------------------------------------------------------------------

@pytest.mark.parametrize("constructor", [rotation_omega, rotation_phi, rotation_kappa])
def test_elementary_rotations_are_orthogonal(constructor, rng):
    for angle in rng.uniform(-2 * np.pi, 2 * np.pi, 10):
        assert_rotation(constructor(angle))


def test_rotation_opk_is_orthogonal(rng):
    for angles in rng.uniform(-np.pi, np.pi, (10, 3)):
        assert_rotation(rotation_opk(*angles))


def test_rotation_about_line_is_orthogonal(rng):
    for _ in range(10):
        assert_rotation(rotation_about_line(rng.normal(size=3) * 3.0, rng.uniform(-np.pi, np.pi)))


def test_is_rotation_rejects_reflections_and_non_orthogonal():
    assert not is_rotation(np.diag([1.0, 1.0, -1.0]))
    assert not is_rotation(np.eye(3) * 1.001)


# --------------------------------------------------------------------------
# conventions: passive elementary rotations, active rotation about a line
# --------------------------------------------------------------------------

@pytest.mark.parametrize("constructor, axis", [(rotation_omega, [1, 0, 0]), (rotation_phi, [0, 1, 0]),
                                               (rotation_kappa, [0, 0, 1])])
def test_elementary_rotations_are_passive(constructor, axis, rng):
    """Turning the axes by +angle turns coordinates by -angle: R(angle) = rotation_about_line(axis, -angle)."""
    for angle in rng.uniform(-np.pi, np.pi, 5):
        np.testing.assert_allclose(constructor(angle), rotation_about_line(axis, -angle), atol=TOL)


def test_rotation_about_line_is_active_and_right_handed(rng):
    d, alpha = random_direction(rng), 0.7
    R = rotation_about_line(d, alpha)
    np.testing.assert_allclose(R @ d, d, atol=TOL)                 # the axis stays
    v = np.cross(d, rng.normal(size=3))
    turned = R @ v
    assert np.cross(v, turned) @ d > 0                              # right-handed about d
    cos = v @ turned / (v @ v)
    assert np.arccos(cos) == pytest.approx(alpha, abs=1e-12)


def test_rotation_about_line_normalises_the_direction(rng):
    d, alpha = rng.normal(size=3), 1.1
    np.testing.assert_allclose(rotation_about_line(5 * d, alpha),
                               rotation_about_line(d / np.linalg.norm(d), alpha), atol=TOL)


def test_opk_order_omega_first_kappa_last(rng):
    omega, phi, kappa = rng.uniform(-1, 1, 3)
    np.testing.assert_allclose(rotation_opk(omega, phi, kappa),
                               rotation_kappa(kappa) @ rotation_phi(phi) @ rotation_omega(omega), atol=TOL)


# --------------------------------------------------------------------------
# numeric matrices equal the sympy ones (photolib/symbolic/rotation.py)
# --------------------------------------------------------------------------

def test_numeric_equals_symbolic(rng):
    for omega, phi, kappa, alpha in rng.uniform(-np.pi, np.pi, (3, 4)):
        values = {w: omega, p: phi, k: kappa, a: alpha}
        np.testing.assert_allclose(rotation_omega(omega), numeric(symbolic.R_omega(w), values), atol=TOL)
        np.testing.assert_allclose(rotation_phi(phi), numeric(symbolic.R_phi(p), values), atol=TOL)
        np.testing.assert_allclose(rotation_kappa(kappa), numeric(symbolic.R_kappa(k), values), atol=TOL)
        np.testing.assert_allclose(rotation_opk(omega, phi, kappa),
                                   numeric(symbolic.R_opk(w, p, k), values), atol=TOL)
        d = random_direction(rng)
        np.testing.assert_allclose(rotation_about_line(d, alpha),
                                   numeric(symbolic.R_line(lam, mu, gam, a),
                                           {lam: d[0], mu: d[1], gam: d[2], a: alpha}), atol=TOL)


# --------------------------------------------------------------------------
# the printed matrices of Eq. (8), (13), (15) and the erratum of Eq. (5)
# --------------------------------------------------------------------------

def eq13(omega, kappa):
    """Eq. (13) as printed: R = R_kappa R_omega multiplied out."""
    sw, cw, sk, ck = np.sin(omega), np.cos(omega), np.sin(kappa), np.cos(kappa)
    return np.array([[ck, cw * sk, sw * sk], [-sk, cw * ck, sw * ck], [0, -sw, cw]])


def eq15(omega, phi):
    """Eq. (15) as printed: R = R_phi R_omega multiplied out."""
    sw, cw, sp_, cp = np.sin(omega), np.cos(omega), np.sin(phi), np.cos(phi)
    return np.array([[cp, sw * sp_, -cw * sp_], [0, cw, sw], [sp_, -sw * cp, cw * cp]])


def eq8(alpha, beta):
    """Eq. (8) as printed: Eq. (5) with lambda = cos(beta), mu = sin(beta), gamma = 0."""
    ca, sa, cb, sb = np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta)
    return np.array([[cb**2 * (1 - ca) + ca, sb * cb * (1 - ca), sa * sb],
                     [sb * cb * (1 - ca), sb**2 * (1 - ca) + ca, -sa * cb],
                     [-sa * sb, sa * cb, ca]])


def test_eq13_is_opk_without_phi(rng):
    for omega, kappa in rng.uniform(-np.pi, np.pi, (5, 2)):
        np.testing.assert_allclose(eq13(omega, kappa), rotation_opk(omega, 0.0, kappa), atol=TOL)


def test_eq15_is_opk_without_kappa(rng):
    for omega, phi in rng.uniform(-np.pi, np.pi, (5, 2)):
        np.testing.assert_allclose(eq15(omega, phi), rotation_opk(omega, phi, 0.0), atol=TOL)


def test_eq8_agrees_with_corrected_eq5(rng):
    """Eq. (8) is consistent with the corrected sign of element (3, 1) of Eq. (5)."""
    for alpha, beta in rng.uniform(-np.pi, np.pi, (5, 2)):
        np.testing.assert_allclose(eq8(alpha, beta),
                                   rotation_about_line([np.cos(beta), np.sin(beta), 0.0], alpha), atol=TOL)


@pytest.mark.parametrize("d", [[0.48, -0.6, 0.64], [0.0, 0.6, 0.8], [0.8, 0.36, 0.48]])
def test_printed_eq5_is_not_orthogonal(d):
    """Erratum: the printed Eq. (5) (element (3, 1) with + mu sin(alpha)) is no rotation."""
    d, alpha = np.array(d), 0.8          # unit directions with mu != 0 and gamma != 0
    values = {lam: d[0], mu: d[1], gam: d[2], a: alpha}
    printed = numeric(symbolic.R_line_printed(lam, mu, gam, a), values)
    corrected = numeric(symbolic.R_line(lam, mu, gam, a), values)
    assert np.max(np.abs(printed @ printed.T - np.eye(3))) > 0.1
    assert not is_rotation(printed)
    assert is_rotation(corrected)
    differs = np.abs(printed - corrected) > 1e-12
    assert differs[2, 0] and differs.sum() == 1                       # only element (3, 1)
    assert printed[2, 0] - corrected[2, 0] == pytest.approx(2 * d[1] * np.sin(alpha))


# --------------------------------------------------------------------------
# conversions
# --------------------------------------------------------------------------

def test_opk_from_matrix_inverts_rotation_opk(rng):
    for omega, phi, kappa in zip(rng.uniform(-np.pi, np.pi, 50),
                                 rng.uniform(-np.pi / 2 + 1e-3, np.pi / 2 - 1e-3, 50),
                                 rng.uniform(-np.pi, np.pi, 50)):
        np.testing.assert_allclose(opk_from_matrix(rotation_opk(omega, phi, kappa)),
                                   [omega, phi, kappa], atol=1e-11)


def test_axis_angle_from_matrix_inverts_rotation_about_line(rng):
    for _ in range(50):
        d, alpha = random_direction(rng), rng.uniform(1e-3, np.pi - 1e-3)
        axis, angle = axis_angle_from_matrix(rotation_about_line(d, alpha))
        np.testing.assert_allclose(axis, d, atol=1e-12)
        assert angle == pytest.approx(alpha, abs=1e-12)


@pytest.mark.parametrize("alpha", [np.pi - 1e-3, np.pi - 1e-6, np.pi - 1e-9, np.pi - 1e-12, np.pi,
                                   1e-9, 1e-14, 0.0])
def test_axis_angle_near_pi_and_near_zero(alpha, rng):
    """Round trip to round-off also where the trace or the antisymmetric part is ill-conditioned."""
    for _ in range(20):
        d = random_direction(rng)
        R = rotation_about_line(d, alpha)
        axis, angle = axis_angle_from_matrix(R)
        np.testing.assert_allclose(rotation_about_line(axis, angle), R, atol=1e-13)
        assert angle == pytest.approx(alpha, abs=1e-13)
        if alpha > 1e-6:
            sign = 1.0 if alpha < np.pi else np.sign(axis @ d)        # at pi, d and -d agree
            np.testing.assert_allclose(sign * axis, d, atol=1e-13)


@pytest.mark.parametrize("direction", [[0.0, 0.0, 0.0], [np.nan, 1.0, 0.0], [1.0, 0.0], [[1.0, 0.0, 0.0]]])
def test_rotation_about_line_rejects_bad_directions(direction):
    with pytest.raises(ValueError, match="rotation_about_line: direction"):
        rotation_about_line(direction, 0.5)


def test_module_states_its_conventions():
    doc = rotation.__doc__
    assert "passive" in doc and "R_kappa @ R_phi @ R_omega" in doc and "active" in doc
