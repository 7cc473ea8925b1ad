"""The camera models of photolib/symbolic/cameras.py against each other (generated code, numbers).

The OpenCV form converts to the Brown form as the module docstring says; BAL's Rodrigues
form and its local-increment form give the same projection.
"""
import numpy as np

from photolib.generated.cameras import (bal_projection, bal_projection_increment, brown_collinearity,
                                        opencv_collinearity)
from photolib.model.rotation import rotation_about_line

PITCH = 0.004       # mm per pixel


def scene(rng, n=50):
    """Increments 0, random attitudes, points 8-12 m in front of the camera."""
    Q, T = np.linalg.qr(rng.normal(size=(n, 3, 3)))
    Q = Q * np.sign(np.diagonal(T, axis1=1, axis2=2))[:, None, :]
    Q[np.linalg.det(Q) < 0] *= -1.0
    station = rng.uniform(-5, 5, (n, 3))
    frame = np.column_stack([rng.uniform(-3, 3, (n, 2)), rng.uniform(-12, -8, n)])
    point = station + np.einsum("nji,nj->ni", Q, frame)
    exterior = np.column_stack([np.zeros((n, 3)), station])
    return exterior, point, Q.reshape(n, 9)


def test_opencv_converts_to_brown_exactly(rng):
    exterior, point, attitude = scene(rng)
    fx, cx, cy = 1500.0, 960.0, 540.0
    k1, k2, p1, p2, k3 = -0.21, 0.05, 1.2e-3, -8e-4, -0.01
    opencv = [fx, fx, cx, cy, k1, k2, p1, p2, k3]
    F, _ = opencv_collinearity(exterior, point, np.zeros(2), opencv, attitude)
    u, v = -F[:, 0], -F[:, 1]                  # computed pixel coordinates (observed 0)
    f = fx * PITCH
    brown = [f, 0.0, 0.0, k1 / f**2, k2 / f**4, k3 / f**6, p2 / f, -p1 / f]
    G, _ = brown_collinearity(exterior, point, np.zeros(2), brown, attitude)
    x, y = -G[:, 0], -G[:, 1]
    np.testing.assert_allclose(x, (u - cx) * PITCH, rtol=0, atol=1e-12)
    np.testing.assert_allclose(y, -(v - cy) * PITCH, rtol=0, atol=1e-12)
    # not vacuous: the unswapped p1, p2 are wrong by more than 0.1 um
    wrong = brown[:6] + [p1 / f, p2 / f]
    H, _ = brown_collinearity(exterior, point, np.zeros(2), wrong, attitude)
    assert np.max(np.abs(-H[:, 0] - (u - cx) * PITCH)) > 1e-4


def test_distortion_moves_the_image_point(rng):
    exterior, point, attitude = scene(rng)
    base = [50.0, 0.01, -0.02, 0, 0, 0, 0, 0]
    ideal, _ = brown_collinearity(exterior, point, np.zeros(2), base, attitude)
    radial, _ = brown_collinearity(exterior, point, np.zeros(2), base[:3] + [1e-4, 0, 0, 0, 0], attitude)
    xb = -ideal - [0.01, -0.02]
    r2 = np.sum(xb**2, axis=1, keepdims=True)
    np.testing.assert_allclose(-radial - [0.01, -0.02], xb * (1 + 1e-4 * r2), rtol=1e-12)


def test_bal_rodrigues_and_increment_forms_agree(rng):
    n = 30
    axis_angle = rng.uniform(-1, 1, (n, 3))
    angle = np.linalg.norm(axis_angle, axis=1)
    R = np.array([rotation_about_line(a / t, t) for a, t in zip(axis_angle, angle)])
    camera = np.column_stack([axis_angle, rng.uniform(-1, 1, (n, 2)), rng.uniform(-12, -8, n),
                              np.full(n, 500.0), np.full(n, -0.2), np.full(n, 0.05)])
    point = rng.uniform(-2, 2, (n, 3))
    F, _ = bal_projection(camera, point, np.zeros(2))
    increment = camera.copy()
    increment[:, :3] = 0.0
    G, _ = bal_projection_increment(increment, point, np.zeros(2), R.reshape(n, 9))
    np.testing.assert_allclose(F, G, rtol=1e-12, atol=1e-9)
    # BAL's own projection, written out: P = R X + t, p = -P / P_z, r = f (1 + k1 |p|^2 + k2 |p|^4) p
    P = np.einsum("nij,nj->ni", R, point) + camera[:, 3:6]
    p = -P[:, :2] / P[:, 2:]
    r2 = np.sum(p**2, axis=1, keepdims=True)
    np.testing.assert_allclose(-F, 500.0 * (1 - 0.2 * r2 + 0.05 * r2**2) * p, rtol=1e-12)
