"""Camera models of real photographs: Eq. (26) extended by lens distortion and pixels.

Each model keeps Eq. (26)'s camera frame [U V W] = M (X - Xc), M = R(dtheta) R0 (the local
rotation increment of photolib.symbolic.collinearity), and replaces its computed photo
coordinates.  F is observed minus computed, so that the observations enter linearly
(v + B Delta = F0 as for Eq. (26)); distortion is applied to the ideal image point.

Photogrammetric Brown (``brown_collinearity``), photo units (mm), about the principal point:
    xb = -f U/W,  yb = -f V/W,  r2 = xb^2 + yb^2,
    x = x0 + xb (1 + k1 r2 + k2 r2^2 + k3 r2^3) + p1 (r2 + 2 xb^2) + 2 p2 xb yb,
    y = y0 + yb (1 + k1 r2 + k2 r2^2 + k3 r2^3) + p2 (r2 + 2 yb^2) + 2 p1 xb yb.

OpenCV (``opencv_collinearity``), pixels (u right, v down), normalized coordinates of the
camera frame (x right, y down, z forward = U, -V, -W):
    xn = -U/W,  yn = V/W,  r2 = xn^2 + yn^2,  c = 1 + k1 r2 + k2 r2^2 + k3 r2^3,
    u = cx + fx (xn c + 2 p1 xn yn + p2 (r2 + 2 xn^2)),
    v = cy + fy (yn c + p1 (r2 + 2 yn^2) + 2 p2 xn yn).

Conversion OpenCV -> Brown (square pixels fx = fy, pitch s mm per pixel, principal distance
f = fx s; photo x = (u - cx) s, y = -(v - cy) s since pixel v runs down and photo y up):
    k1_B = k1 / f^2,  k2_B = k2 / f^4,  k3_B = k3 / f^6,  p1_B = p2 / f,  p2_B = -p1 / f,
    x0 = y0 = 0 about (cx, cy)  (tests/test_cameras.py checks it numerically).
The swap and sign of p1, p2 come from the y flip: OpenCV's x-row term 2 p1 xn yn becomes
Brown's 2 p2_B xb yb with yb = -f yn.

BAL (``bal_projection``, Agarwal et al. 2010): P = R X + t, p = -P / P_z,
r = f (1 + k1 |p|^2 + k2 |p|^4) p in pixels, R the Rodrigues matrix of the angle-axis vector
(BAL's convention, the rotation by |a| about a / |a|).  ``bal_projection_increment`` is the
same with R = R(dtheta) R0 (dtheta = 0 at linearization): the Rodrigues form has no
derivative written without 0/0 at a = 0, the increment has one at every attitude.
"""
import numpy as np
import sympy as sp

from .collinearity import Xc, Yc, Zc, attitude, attitude_matrix, exterior_increment, obj, photo
from .core import Block, Condition, point
from .instances import TINY, attitudes_at_gimbal_lock, collinearity_increment_args, nearly_observed, random_attitudes

f, x0, y0 = sp.symbols("f x_0 y_0", real=True)
k1, k2, k3, p1, p2 = sp.symbols("k_1 k_2 k_3 p_1 p_2", real=True)
fx, fy, cx, cy = sp.symbols("f_x f_y c_x c_y", real=True)
u, v = sp.symbols("u v", real=True)

brown = Block("camera", "camera", (f, x0, y0, k1, k2, k3, p1, p2))
opencv = Block("camera", "camera", (fx, fy, cx, cy, k1, k2, p1, p2, k3))
pixels = Block("pixel_coordinates", "observation", (u, v))
brown_observed = Block("camera_observed", "observation",
                       sp.symbols("f_o x_0o y_0o k_1o k_2o k_3o p_1o p_2o", real=True))

# BAL: a camera is the angle-axis vector a, the translation t, f, k1, k2 (BAL's order).
a1, a2, a3 = sp.symbols("a_1 a_2 a_3", real=True)
t1, t2, t3 = sp.symbols("t_1 t_2 t_3", real=True)
bal_camera = Block("camera", "camera", (a1, a2, a3, t1, t2, t3, f, k1, k2))
d_omega, d_phi, d_kappa = exterior_increment.symbols[:3]
bal_camera_increment = Block("camera", "camera", (d_omega, d_phi, d_kappa, t1, t2, t3, f, k1, k2))
bal_point = point("object_point", "j")
bal_image = Block("image_point", "observation", sp.symbols("x y", real=True))


def camera_frame():
    """[U V W] = R(dtheta) R0 (X - Xc) of Eq. (26)."""
    return attitude_matrix() * (sp.Matrix(obj.symbols) - sp.Matrix([Xc, Yc, Zc]))


def _radial(r2, *k):
    return 1 + sum(kn * r2 ** (n + 1) for n, kn in enumerate(k))


def _brown():
    U, V, W = camera_frame()
    xb, yb = -f * U / W, -f * V / W
    r2 = xb**2 + yb**2
    c = _radial(r2, k1, k2, k3)
    x, y = photo.symbols
    return sp.Matrix([x - (x0 + xb * c + p1 * (r2 + 2 * xb**2) + 2 * p2 * xb * yb),
                      y - (y0 + yb * c + p2 * (r2 + 2 * yb**2) + 2 * p1 * xb * yb)])


def _opencv():
    U, V, W = camera_frame()
    xn, yn = -U / W, V / W
    r2 = xn**2 + yn**2
    c = _radial(r2, k1, k2, k3)
    return sp.Matrix([u - (cx + fx * (xn * c + 2 * p1 * xn * yn + p2 * (r2 + 2 * xn**2))),
                      v - (cy + fy * (yn * c + p1 * (r2 + 2 * yn**2) + 2 * p2 * xn * yn))])


def rodrigues(a):
    """R = cos(t) I + sin(t) [n]x + (1 - cos(t)) n n^T, t = |a|, n = a / t (BAL, Ceres)."""
    a = sp.Matrix(a)
    theta = sp.sqrt(a.dot(a))
    n = a / theta
    cross = sp.Matrix([[0, -n[2], n[1]], [n[2], 0, -n[0]], [-n[1], n[0], 0]])
    return sp.cos(theta) * sp.eye(3) + sp.sin(theta) * cross + (1 - sp.cos(theta)) * n * n.T


def _bal(R):
    P = R * sp.Matrix(bal_point.symbols) + sp.Matrix([t1, t2, t3])
    p = -P[:2, 0] / P[2]
    r2 = p.dot(p)
    return sp.Matrix(bal_image.symbols) - f * _radial(r2, k1, k2) * p


# test data (photolib.symbolic.instances)

def _camera_args(rng, n, name, attitude=None):
    """Brown (mm), OpenCV (pixels) and BAL (pixels) cameras with points in front, distortion of a real lens."""
    if name.startswith("bal"):
        rotation = rng.uniform(-0.6, 0.6, (n, 3)) if attitude is None else TINY * rng.normal(size=(n, 3))
        camera = np.column_stack([rotation, rng.uniform(-1, 1, (n, 2)), rng.uniform(-12, -6, n),
                                  rng.uniform(300, 900, n), rng.uniform(-0.3, 0.3, n), rng.uniform(-0.1, 0.1, n)])
        point = rng.uniform(-3, 3, (n, 3))
        args = {"camera": camera, "object_point": point, "image_point": rng.uniform(-300, 300, (n, 2))}
        if name.endswith("increment"):
            args["attitude"] = random_attitudes(rng, n) if attitude is None else attitude
        return args
    args = collinearity_increment_args(rng, n, attitude)
    if name == "brown_collinearity":     # f = 50 mm, photo radius ~15 mm: k1 r^2 ~ 1e-2
        args["camera"] = np.column_stack([rng.uniform(45, 55, n), rng.uniform(-0.2, 0.2, (n, 2)),
                                          rng.uniform(-5e-5, 5e-5, n), rng.uniform(-1e-7, 1e-7, n),
                                          rng.uniform(-1e-10, 1e-10, n), rng.uniform(-1e-5, 1e-5, (n, 2))])
        args["photo_coordinates"] = rng.uniform(-15, 15, (n, 2))
    else:                                # fx, fy ~ 1500 px, principal point near (960, 540)
        args["camera"] = np.column_stack([rng.uniform(1400, 1600, (n, 2)), rng.uniform(900, 1000, n),
                                          rng.uniform(500, 580, n), rng.uniform(-0.2, 0.2, n),
                                          rng.uniform(-0.05, 0.05, n), rng.uniform(-1e-3, 1e-3, (n, 2)),
                                          rng.uniform(-0.01, 0.01, n)])
        args["pixel_coordinates"] = rng.uniform(0, 1900, (n, 2))
    return args


def _in_front(name):
    def modify(a, rng, n):
        a.update(_camera_args(rng, n, name))
    return modify


def _at_gimbal_lock(name):
    """R0 exactly at phi = pi/2, increments 1e-3 (BAL's angle-axis: |a| 1e-3, near its 0/0)."""
    def modify(a, rng, n):
        a.update(_camera_args(rng, n, name, attitudes_at_gimbal_lock(rng, n)))
        if "exterior_orientation" in a:
            a["exterior_orientation"][:, :3] = TINY * rng.normal(size=(n, 3))
    return modify


# the conditions

def _condition(name, title, blocks, expression, doc):
    return Condition(eq="26", name=name, family="cameras", kind="observed", title=title,
                     blocks=blocks, expression=expression, count="2 per observed image point",
                     independent=lambda n: 2 * n, min_points=1, shared=1, repeat=False, doc=doc,
                     well_conditioned=_in_front(name), near_degenerate=_at_gimbal_lock(name))


CONDITIONS = [
    _condition("brown_collinearity", "collinearity with Brown's radial and decentring distortion (photo units)",
               [exterior_increment, obj, photo, brown, attitude], _brown(),
               "Eq. (26) with x = x0 + xb (1 + k1 r^2 + k2 r^4 + k3 r^6) + p1 (r^2 + 2 xb^2) + 2 p2 xb yb "
               "(and y alike), xb = -f U/W, yb = -f V/W the ideal photo coordinates, r^2 = xb^2 + yb^2."),
    Condition(eq="26", name="observed_camera", family="cameras", kind="observed",
              title="observed (a priori) or held interior orientation and distortion of a Brown camera",
              blocks=[brown, brown_observed], expression=sp.Matrix(brown.symbols) - sp.Matrix(brown_observed.symbols),
              count="1 per observed parameter", independent=lambda n: 8, min_points=0,
              doc="F = (f, x0, y0, k1, k2, k3, p1, p2) - observed values: a camera parameter of "
                  "self-calibration with an a priori sigma, or, exact, a known parameter held at its value.",
              near_degenerate=nearly_observed("camera", "camera_observed")),
    _condition("opencv_collinearity", "collinearity with OpenCV's distortion on normalized coordinates (pixels)",
               [exterior_increment, obj, pixels, opencv, attitude], _opencv(),
               "Eq. (26) in OpenCV's camera frame (U, -V, -W): xn = -U/W, yn = V/W, u = cx + fx (xn c + "
               "2 p1 xn yn + p2 (r^2 + 2 xn^2)), v = cy + fy (yn c + p1 (r^2 + 2 yn^2) + 2 p2 xn yn), "
               "c = 1 + k1 r^2 + k2 r^4 + k3 r^6; pixel v runs down."),
    _condition("bal_projection", "BAL's camera: angle-axis, translation, f, k1, k2 (pixels)",
               [bal_camera, bal_point, bal_image], _bal(rodrigues((a1, a2, a3))),
               "P = R X + t, p = -P/P_z, r = f (1 + k1 |p|^2 + k2 |p|^4) p; R = Rodrigues(a) (BAL's file "
               "convention).  Eq. (26) with M = R, Xc = -R^T t, x0 = y0 = 0 and radial distortion."),
    _condition("bal_projection_increment", "BAL's camera with the rotation as a local increment (pixels)",
               [bal_camera_increment, bal_point, bal_image, attitude], _bal(attitude_matrix()),
               "bal_projection with R = R(dtheta) R0, R0 the camera's current rotation (row by row); "
               "evaluated at dtheta = 0, where the Jacobian has full rank at every attitude."),
]
