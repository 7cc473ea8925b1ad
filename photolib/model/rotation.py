"""Rotations of the paper, stated once.

Conventions (see notebooks/00_conventions.ipynb):

* Object space is right-handed with Z up.
* Each elementary matrix is the paper's *passive* (coordinate-axes) rotation:
  ``R_omega`` turns the axes by omega about x, ``R_phi`` by phi about y,
  ``R_kappa`` by kappa about z, exactly as printed in Eq. (13), (15), (23).
  Applied to coordinates, ``x' = R x``.
* The full sequential product is ``R = R_kappa @ R_phi @ R_omega`` (omega
  first, kappa last).  It is used both for the photos (collinearity,
  Eq. (26): photo ~ R (X - Xc)) and for absolute orientation
  (Eq. (1): X = s R x + C), so Eq. (13) is this product with phi = 0 and
  Eq. (15) with kappa = 0.
* The rotation by alpha about a directed line with direction cosines
  (lambda, mu, gamma), Eq. (5), is the *active* right-handed rotation of
  vectors (Rodrigues).  The printed Eq. (5) has a sign error in element
  (3, 1); the corrected matrix is used (see the catalogue's errata).
"""
import numpy as np

__all__ = ["rotation_omega", "rotation_phi", "rotation_kappa", "rotation_opk", "rotation_about_line",
    "opk_from_matrix", "axis_angle_from_matrix", "is_rotation", "apply_rotation_increment"]


def rotation_omega(omega):
    """Passive rotation by omega about the x-axis (right factor of Eq. (13), (15))."""
    c, s = np.cos(omega), np.sin(omega)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])


def rotation_phi(phi):
    """Passive rotation by phi about the y-axis (left factor of Eq. (15))."""
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


def rotation_kappa(kappa):
    """Passive rotation by kappa about the z-axis (Eq. (23), left factor of Eq. (13))."""
    c, s = np.cos(kappa), np.sin(kappa)
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_opk(omega, phi, kappa):
    """Sequential product R = R_kappa R_phi R_omega used in Eq. (1) and (26)."""
    return rotation_kappa(kappa) @ rotation_phi(phi) @ rotation_omega(omega)


def rotation_about_line(direction, alpha):
    """Rotation by alpha about a directed line, Eq. (5) (corrected element (3, 1)).

    ``direction`` holds (lambda, mu, gamma); it is normalised, Eq. (6).
    """
    d = np.asarray(direction, dtype=float)
    if d.shape != (3,):
        raise ValueError(f"rotation_about_line: direction must hold 3 direction cosines, got shape {d.shape}")
    norm = np.linalg.norm(d)
    if not np.isfinite(norm) or norm == 0.0:
        raise ValueError(f"rotation_about_line: direction {d} has no length")
    lam, mu, gam = d / norm
    c, s = np.cos(alpha), np.sin(alpha)
    v = 1.0 - c
    return np.array([
        [lam * lam * v + c, lam * mu * v - gam * s, lam * gam * v + mu * s],
        [lam * mu * v + gam * s, mu * mu * v + c, mu * gam * v - lam * s],
        [lam * gam * v - mu * s, mu * gam * v + lam * s, gam * gam * v + c],
    ])


def opk_from_matrix(R):
    """(omega, phi, kappa) with R = R_kappa R_phi R_omega; phi in [-pi/2, pi/2].

    kappa is taken from R R_omega^T = R_kappa R_phi, whose second column is
    (sin kappa, cos kappa, 0): elements of size one at every attitude, so
    that rotation_opk(omega, phi, kappa) reproduces R to round-off also
    near gimbal lock (phi -> +-pi/2, where omega and kappa alone are
    ill-defined and R[0, 0], R[1, 0] vanish).
    """
    R = np.asarray(R, dtype=float)
    phi = np.arctan2(R[2, 0], np.hypot(R[2, 1], R[2, 2]))
    # at gimbal lock, phi = +-pi/2, only omega -+ kappa is defined: take omega = 0 (cos(phi) below
    # 1e-15: R then differs from the product at omega = 0 by less than 1e-15)
    omega = np.arctan2(-R[2, 1], R[2, 2]) if np.hypot(R[2, 1], R[2, 2]) >= 1e-15 else 0.0
    c, s = np.cos(omega), np.sin(omega)
    kappa = np.arctan2(R[0, 1] * c + R[0, 2] * s, R[1, 1] * c + R[1, 2] * s)
    return float(omega), float(phi), float(kappa)


def axis_angle_from_matrix(R):
    """Direction cosines and angle alpha in [0, pi] with R = rotation_about_line(d, alpha)."""
    R = np.asarray(R, dtype=float)
    # R = cos(alpha) I + sin(alpha) [d]x + (1 - cos(alpha)) d d^T
    twice_sin_axis = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    cos_alpha = (np.trace(R) - 1.0) / 2.0
    sin_alpha = np.linalg.norm(twice_sin_axis) / 2.0
    alpha = float(np.arctan2(sin_alpha, cos_alpha))     # accurate near 0 and near pi
    if cos_alpha >= 0.0:
        # alpha <= pi/2: the antisymmetric part 2 sin(alpha) d is well conditioned
        if sin_alpha == 0.0:
            return np.array([0.0, 0.0, 1.0]), 0.0
        return twice_sin_axis / (2.0 * sin_alpha), alpha
    # alpha > pi/2: the symmetric part (1 - cos(alpha)) d d^T is well conditioned;
    # its largest column gives d up to sign, the antisymmetric part the sign.
    outer = (R + R.T) / 2.0 - cos_alpha * np.eye(3)
    axis = outer[:, np.argmax(np.diag(outer))]
    axis = axis / np.linalg.norm(axis)
    if axis @ twice_sin_axis < 0.0:
        axis = -axis
    return axis, alpha


def is_rotation(R, tol=1e-12):
    """True when R is orthogonal with determinant +1 (within tol)."""
    R = np.asarray(R, dtype=float)
    return bool(np.allclose(R @ R.T, np.eye(3), atol=tol) and abs(np.linalg.det(R) - 1.0) < tol * 10)


def apply_rotation_increment(R0, dtheta):
    """R = R(dtheta) R0, the local rotation increment of an adjustment (any attitude).

    ``R0`` (3, 3) or (N, 3, 3), ``dtheta`` (3,) or (N, 3) small angles
    (d_omega, d_phi, d_kappa) in the convention of :func:`rotation_opk`
    (photolib.symbolic.rotation.R_increment derives the Jacobians).  The
    product of two rotation matrices is a rotation, so R stays orthonormal
    whatever the step; no angle of R0 is ever differentiated.
    """
    R0 = np.asarray(R0, dtype=float)
    d = np.asarray(dtheta, dtype=float).reshape(-1, 3)
    c, s = np.cos(d), np.sin(d)
    one, zero = np.ones(len(d)), np.zeros(len(d))
    Rw = np.stack([one, zero, zero, zero, c[:, 0], s[:, 0], zero, -s[:, 0], c[:, 0]], axis=1).reshape(-1, 3, 3)
    Rp = np.stack([c[:, 1], zero, -s[:, 1], zero, one, zero, s[:, 1], zero, c[:, 1]], axis=1).reshape(-1, 3, 3)
    Rk = np.stack([c[:, 2], s[:, 2], zero, -s[:, 2], c[:, 2], zero, zero, zero, one], axis=1).reshape(-1, 3, 3)
    R = Rk @ Rp @ Rw @ R0.reshape(-1, 3, 3)
    return R.reshape(R0.shape)
