"""The paper's rotation matrices as sympy matrices (conventions: photolib.rotation)."""
import sympy as sp


def R_omega(w):
    """Passive rotation about x, right factor of Eq. (13) and (15)."""
    return sp.Matrix([[1, 0, 0], [0, sp.cos(w), sp.sin(w)], [0, -sp.sin(w), sp.cos(w)]])


def R_phi(p):
    """Passive rotation about y, left factor of Eq. (15)."""
    return sp.Matrix([[sp.cos(p), 0, -sp.sin(p)], [0, 1, 0], [sp.sin(p), 0, sp.cos(p)]])


def R_kappa(k):
    """Passive rotation about z, Eq. (23) and left factor of Eq. (13)."""
    return sp.Matrix([[sp.cos(k), sp.sin(k), 0], [-sp.sin(k), sp.cos(k), 0], [0, 0, 1]])


def R_opk(w, p, k):
    """R = R_kappa R_phi R_omega, used in Eq. (1) and Eq. (26)."""
    return R_kappa(k) * R_phi(p) * R_omega(w)


def R_line(lam, mu, gam, alpha):
    """Rotation by alpha about the directed line (lam, mu, gam), Eq. (5) corrected."""
    c, s = sp.cos(alpha), sp.sin(alpha)
    v = 1 - c
    return sp.Matrix([
        [lam**2 * v + c, lam * mu * v - gam * s, lam * gam * v + mu * s],
        [lam * mu * v + gam * s, mu**2 * v + c, mu * gam * v - lam * s],
        [lam * gam * v - mu * s, mu * gam * v + lam * s, gam**2 * v + c],
    ])


def R_line_printed(lam, mu, gam, alpha):
    """Eq. (5) exactly as printed: element (3, 1) reads + mu sin(alpha)."""
    R = R_line(lam, mu, gam, alpha)
    R[2, 0] = lam * gam * (1 - sp.cos(alpha)) + mu * sp.sin(alpha)
    return R


def R_increment(d_omega, d_phi, d_kappa):
    """The local rotation increment R(dtheta) of R <- R(dtheta) R0 (any attitude, no gimbal lock).

    The same product as R_opk, taken at small angles about the current
    attitude R0: its Jacobian at dtheta = 0 exists for every R0, where the
    Jacobian of R_opk with respect to (omega, phi, kappa) loses rank at
    phi = +-pi/2.  Conditions are derived with R(dtheta) R0, R0 a constant
    block of nine elements, and linearized at dtheta = 0.
    """
    return R_opk(d_omega, d_phi, d_kappa)
