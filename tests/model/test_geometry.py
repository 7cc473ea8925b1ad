"""The shared fits of photolib.model.geometry: exact on exact data, clear errors on bad data."""
import numpy as np
import pytest

from photolib.model import geometry
from photolib.model.rotation import rotation_opk


def test_fit_plane_and_line_recover_exact_geometry(rng):
    normal = np.array([1.0, -2.0, 0.5]) / np.linalg.norm([1.0, -2.0, 0.5])
    u = np.cross(normal, [0.0, 0.0, 1.0]); u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    points = np.array([3.0, 1.0, -2.0]) + rng.normal(size=(12, 1)) * u + rng.normal(size=(12, 1)) * v
    plane = geometry.fit_plane(points)
    assert abs(abs(plane.normal @ normal) - 1.0) < 1e-12
    assert np.max(np.abs((points - plane.centroid) @ plane.normal)) < 1e-12
    line_points = np.array([1.0, 2.0, 3.0]) + rng.normal(size=(8, 1)) * u
    line = geometry.fit_line(line_points)
    assert abs(abs(line.direction @ u) - 1.0) < 1e-12


def test_fit_sphere_and_circle_recover_centre_and_radius(rng):
    centre, radius = np.array([2.0, -1.0, 0.5]), 0.8
    directions = rng.normal(size=(10, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    sphere = geometry.fit_sphere(centre + radius * directions)
    assert np.allclose(sphere.centre, centre, atol=1e-10) and abs(sphere.radius - radius) < 1e-10
    a, b, c, d = sphere.coefficients                  # Eq. (50): r^2 = a^2 + b^2 + c^2 + d
    assert abs(a * a + b * b + c * c + d - radius ** 2) < 1e-10
    t = rng.uniform(0, 2 * np.pi, 9)
    R = rotation_opk(0.3, -0.2, 1.0)
    rim = centre + radius * (np.cos(t)[:, None] * R[0] + np.sin(t)[:, None] * R[1])
    circle = geometry.fit_circle(rim)
    assert np.allclose(circle.centre, centre, atol=1e-10) and abs(circle.radius - radius) < 1e-10
    assert abs(abs(circle.normal @ R[2]) - 1.0) < 1e-10


def test_best_similarity_inverts_eq_1(rng):
    x = rng.normal(size=(7, 3))
    R = rotation_opk(0.4, 0.1, -2.0)
    X = 1.7 * x @ R.T + np.array([5.0, -3.0, 2.0])
    similarity = geometry.best_similarity(x, X)
    assert abs(similarity.scale - 1.7) < 1e-12
    assert np.allclose(similarity.rotation, R, atol=1e-12)
    assert np.allclose(similarity.apply(x), X, atol=1e-12)
    rigid = geometry.best_similarity(x, X, scale=False)
    assert rigid.scale == 1.0


def test_best_similarity_refuses_bad_input():
    with pytest.raises(geometry.GeometryError, match="same shape"):
        geometry.best_similarity(np.zeros((3, 3)), np.zeros((4, 3)))
    with pytest.raises(geometry.GeometryError, match="non-finite"):
        geometry.best_similarity(np.full((3, 3), np.nan), np.zeros((3, 3)))
