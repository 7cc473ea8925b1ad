"""The solvers of benchmarks/peers.py: photolib and its peers on one stored network.

Each ``solve_<name>(net)`` takes the network dict of peers.make_network (arrays
in photolib's conventions, metres) and returns a dict with the adjusted photos
(``rotations`` R (P, 3, 3) and ``stations`` (P, 3) in photolib's convention:
[U V W] = R (X - Xc), x = x0 - f U/W), ``points`` (M, 3), ``iterations``,
``solve_s`` (the solver call alone, wall clock), ``solve_cpu_s`` (its CPU
seconds, all threads: comparable on a shared machine) and ``conversion_error``: the largest
difference (metres on the photo) between the peer's projection of the true
network and photolib's noise-free photo coordinates, checked before timing.

Peer conventions: pycolmap and GTSAM cameras look along +z with y down.
With D = diag(1, -1, -1) their camera-from-world rotation is D R and the
translation -D R Xc; the photo coordinates in pixels of size PIXEL are
u = x / PIXEL, v = -y / PIXEL, the principal point (x0, -y0) / PIXEL.
Photos 1 and 2 are held (constant) in every solver (in GTSAM by priors
of sigma 1e-9 (rad, m): with NonlinearEquality its LM finds every step infinite).  Relative control
(GTSAM only among the peers): observed distances as range factors with their
sigma; the plane conditions as custom factors whose residual and Jacobian
are photolib's generated Eq. (33) and Eq. (35), with a penalty sigma of
PENALTY metres (Eq. (33) is divided by the plan length of points 1-2 to make
it a length).
"""
import time

import numpy as np

D = np.diag([1.0, -1.0, -1.0])
PIXEL = 5e-6          # metres per pixel on the photo (the simulated sensor)
PENALTY = 1e-6        # metres: the sigma of a hard condition in the penalty peers


def _project(rotations, stations, interior, points, photo_index, point_index):
    """Photo coordinates (N, 2) of Eq. (26), x = x0 - f U/W (photolib's convention)."""
    UVW = np.einsum("nij,nj->ni", rotations[photo_index], points[point_index] - stations[photo_index])
    f, x0, y0 = interior
    return np.column_stack([x0 - f * UVW[:, 0] / UVW[:, 2], y0 - f * UVW[:, 1] / UVW[:, 2]])


def truth_rotations(net):
    from photolib.model.rotation import rotation_opk
    return np.array([rotation_opk(*e[:3]) for e in net["true_exteriors"]])


def approx_rotations(net):
    from photolib.model.rotation import rotation_opk
    return np.array([rotation_opk(*e[:3]) for e in net["exteriors"]])


# ----------------------------------------------------------------------------
# photolib


def solve_photolib(net, dense=None):
    from photolib.model.control import ControlItem
    from photolib.simultaneous.bundle import Bundle
    from photolib.simultaneous.datum import hold_photo

    photo_ids = [f"P{k + 1}" for k in range(len(net["exteriors"]))]
    point_ids = [f"Q{j}" for j in range(len(net["points"]))]
    f, x0, y0 = net["interior"]
    b = Bundle()
    for k, pid in enumerate(photo_ids):
        b.add_photo(pid, f, (x0, y0), exterior=net["exteriors"][k])
    for j, qid in enumerate(point_ids):
        b.add_point(qid, net["points"][j])
    b.add_observations([photo_ids[k] for k in net["photo_index"]], [point_ids[j] for j in net["point_index"]],
                       net["xy"], float(net["sigma"]))
    for (a, c), value, sigma in zip(net["distance_pairs"], net["distance_values"], net["distance_sigmas"]):
        b.add_control(ControlItem("distance", (point_ids[a], point_ids[c]), value=float(value), sigma=float(sigma)))
    for kind in ("horizontal_plane", "vertical_plane"):
        for members in net.get(kind, []):
            b.add_control(ControlItem(kind, [point_ids[j] for j in members]))
    start, cpu = time.perf_counter(), time.process_time()
    result = b.adjust(datum=[hold_photo(photo_ids[0]), hold_photo(photo_ids[1])], statistics=False)
    solve, cpu = time.perf_counter() - start, time.process_time() - cpu
    return {"rotations": np.array([result.rotations[p] for p in photo_ids]),
            "stations": np.array([result.photos[p][3:] for p in photo_ids]),
            "points": np.array([result.points[q] for q in point_ids]),
            "iterations": result.iterations + result.approach.get("iterations", 0),
            "solve_s": solve, "solve_cpu_s": cpu,
            "conversion_error": 0.0}


# ----------------------------------------------------------------------------
# scipy least_squares with the analytic sparse Jacobian of photolib's generated Eq. (26)


def solve_scipy(net):
    from scipy.optimize import least_squares
    from scipy.sparse import coo_matrix

    from photolib.generated.collinearity import collinearity

    if len(net["distance_pairs"]) or net.get("horizontal_plane") or net.get("vertical_plane"):
        raise ValueError("scipy peer: the pure bundle only")
    P, M = len(net["exteriors"]), len(net["points"])
    held = np.zeros(P, bool)
    held[:2] = True
    free = np.cumsum(~held) - 1                         # column block of each free photo
    k, j = net["photo_index"], net["point_index"]
    n_obs = len(k)
    sigma = float(net["sigma"])
    n_photo_cols = 6 * int((~held).sum())

    def unpack(x):
        ext = net["exteriors"].copy()
        ext[~held] = x[:n_photo_cols].reshape(-1, 6)
        return ext, x[n_photo_cols:].reshape(M, 3)

    def residuals(x):
        ext, pts = unpack(x)
        F, _ = collinearity(ext[k], pts[j], net["xy"], net["interior"])
        return F.reshape(-1) / sigma

    # the sparsity structure once: each row 6 photo columns (none for a held photo) and 3 point columns
    rows = np.repeat(np.arange(2 * n_obs), 9).reshape(n_obs, 2, 9)
    photo_cols = 6 * free[k][:, None] + np.arange(6)[None, :]
    cols = np.concatenate([np.broadcast_to(photo_cols[:, None, :], (n_obs, 2, 6)),
                           np.broadcast_to((n_photo_cols + 3 * j[:, None] + np.arange(3))[:, None, :],
                                           (n_obs, 2, 3))], axis=2)
    keep = np.concatenate([np.broadcast_to(~held[k][:, None, None], (n_obs, 2, 6)),
                           np.ones((n_obs, 2, 3), bool)], axis=2).reshape(-1)
    shape = (2 * n_obs, n_photo_cols + 3 * M)
    pattern = coo_matrix((np.arange(1, keep.sum() + 1, dtype=float),
                          (rows.reshape(-1)[keep], cols.reshape(-1)[keep])), shape=shape).tocsr()
    order = pattern.data.astype(int) - 1

    def jacobian(x):
        ext, pts = unpack(x)
        _, J = collinearity(ext[k], pts[j], net["xy"], net["interior"])
        values = np.concatenate([J["exterior_orientation"], J["object_point"]], axis=2).reshape(-1)[keep]
        out = pattern.copy()
        out.data = values[order] / sigma
        return out

    x0 = np.concatenate([net["exteriors"][~held].reshape(-1), net["points"].reshape(-1)])
    F, _ = collinearity(net["true_exteriors"][k], net["true_points"][j], np.zeros(2), net["interior"])
    conversion = float(np.max(np.abs(-F - net["xy_true"])))
    start, cpu = time.perf_counter(), time.process_time()
    result = least_squares(residuals, x0, jac=jacobian, method="trf", x_scale="jac", tr_solver="lsmr",
                           ftol=1e-12, xtol=1e-12, gtol=1e-12, max_nfev=200,
                           tr_options={"atol": 1e-14, "btol": 1e-14})     # LSMR to convergence: the same cost
    solve, cpu = time.perf_counter() - start, time.process_time() - cpu
    from photolib.model.rotation import rotation_opk
    ext, pts = unpack(result.x)
    return {"rotations": np.array([rotation_opk(*e[:3]) for e in ext]), "stations": ext[:, 3:], "points": pts,
            "iterations": int(result.njev), "solve_s": solve, "solve_cpu_s": cpu, "conversion_error": conversion}


# ----------------------------------------------------------------------------
# pycolmap (Ceres)


def _peer_pose(R, station):
    """Camera-from-world (rotation, translation) of a +z-looking, y-down camera."""
    Rc = D @ R
    return Rc, -Rc @ station


def _photolib_pose(Rc, t):
    R = D @ Rc
    return R, -Rc.T @ t


def _pixels(xy):
    return np.column_stack([xy[:, 0], -xy[:, 1]]) / PIXEL


def _calibration(net):
    f, x0, y0 = net["interior"]
    return f / PIXEL, x0 / PIXEL, -y0 / PIXEL


def solve_pycolmap(net):
    import pycolmap

    if len(net["distance_pairs"]) or net.get("horizontal_plane") or net.get("vertical_plane"):
        raise ValueError("pycolmap peer: the pure bundle only")

    def build(rotations, stations, points):
        rec = pycolmap.Reconstruction()
        fpx, cx, cy = _calibration(net)
        camera = pycolmap.Camera(camera_id=1, model="PINHOLE", width=7200, height=4800, params=[fpx, fpx, cx, cy])
        rec.add_camera_with_trivial_rig(camera)
        uv = _pixels(net["xy"])
        k, j = net["photo_index"], net["point_index"]
        order = np.argsort(k, kind="stable")
        slot = np.empty(len(k), int)
        for p in range(len(rotations)):
            mine = order[k[order] == p]
            slot[mine] = np.arange(len(mine))
            image = pycolmap.Image(name=f"P{p + 1}", keypoints=uv[mine], camera_id=1, image_id=p + 1)
            Rc, t = _peer_pose(rotations[p], stations[p])
            rec.add_image_with_trivial_frame(image, pycolmap.Rigid3d(pycolmap.Rotation3d(Rc), t))
        by_point = np.argsort(j, kind="stable")
        starts = np.searchsorted(j[by_point], np.arange(len(points) + 1))
        ids = []
        for q in range(len(points)):
            obs = by_point[starts[q]:starts[q + 1]]
            track = pycolmap.Track([pycolmap.TrackElement(int(k[o]) + 1, int(slot[o])) for o in obs])
            ids.append(rec.add_point3D(points[q], track))
        return rec, ids

    # the conversion, checked on the true network
    rec, ids = build(truth_rotations(net), net["true_exteriors"][:, 3:], net["true_points"])
    k, j = net["photo_index"], net["point_index"]
    worst = 0.0
    for p in range(len(net["exteriors"])):
        image = rec.image(p + 1)
        mine = np.flatnonzero(k == p)
        uv = np.array([image.project_point(net["true_points"][q]) for q in j[mine]])
        xy = np.column_stack([uv[:, 0], -uv[:, 1]]) * PIXEL
        worst = max(worst, float(np.max(np.abs(xy - net["xy_true"][mine]))))

    rec, ids = build(approx_rotations(net), net["exteriors"][:, 3:], net["points"])
    options = pycolmap.BundleAdjustmentOptions()
    options.refine_focal_length = options.refine_principal_point = options.refine_extra_params = False
    solver = options.ceres.solver_options
    solver.num_threads = 1
    solver.function_tolerance, solver.gradient_tolerance, solver.parameter_tolerance = 1e-12, 1e-12, 1e-12
    solver.max_num_iterations = 100
    config = pycolmap.BundleAdjustmentConfig()
    for p in range(len(net["exteriors"])):
        config.add_image(p + 1)
    config.set_constant_cam_intrinsics(1)
    config.set_constant_rig_from_world_pose(1)
    config.set_constant_rig_from_world_pose(2)
    adjuster = pycolmap.create_default_bundle_adjuster(options, config, rec)
    start, cpu = time.perf_counter(), time.process_time()
    summary = adjuster.solve()
    solve, cpu = time.perf_counter() - start, time.process_time() - cpu
    ceres = summary.ceres_summary
    rotations, stations = [], []
    for p in range(len(net["exteriors"])):
        pose = rec.image(p + 1).cam_from_world()
        R, c = _photolib_pose(pose.rotation.matrix(), np.asarray(pose.translation))
        rotations.append(R)
        stations.append(c)
    return {"rotations": np.array(rotations), "stations": np.array(stations),
            "points": np.array([rec.point3D(i).xyz for i in ids]),
            "iterations": int(ceres.num_successful_steps + ceres.num_unsuccessful_steps),
            "solve_s": solve, "solve_cpu_s": cpu,
            "conversion_error": worst}


# ----------------------------------------------------------------------------
# GTSAM


def _plane_factor(gtsam, name, keys, scale):
    """A custom factor of photolib's generated plane condition (residual and Jacobian), sigma PENALTY."""
    from photolib import conditions

    function = conditions.function(name)
    noise = gtsam.noiseModel.Isotropic.Sigma(1, PENALTY)

    def error(this, values, H):
        points = [values.atPoint3(key) for key in this.keys()]
        F, J = function(*points)
        if H is not None:
            for h, block in enumerate(b for b, _, _ in conditions.spec(name)["blocks"]):
                H[h] = np.asarray(J[block], float).reshape(1, 3) / scale
        return np.asarray(F, float).reshape(1) / scale
    return gtsam.CustomFactor(noise, keys, error)


def solve_gtsam(net):
    import gtsam

    P, M = len(net["exteriors"]), len(net["points"])
    X = [gtsam.symbol("x", p) for p in range(P)]
    L = [gtsam.symbol("l", q) for q in range(M)]
    fpx, cx, cy = _calibration(net)
    K = gtsam.Cal3_S2(fpx, fpx, 0.0, cx, cy)

    def pose(R, station):
        Rc, _ = _peer_pose(R, station)
        return gtsam.Pose3(gtsam.Rot3(Rc.T), gtsam.Point3(*station))     # world-from-camera

    # the conversion, checked on the true network
    R_true, k, j = truth_rotations(net), net["photo_index"], net["point_index"]
    cameras = [gtsam.PinholeCameraCal3_S2(pose(R_true[p], net["true_exteriors"][p, 3:]), K) for p in range(P)]
    uv = np.array([cameras[kk].project(net["true_points"][jj]) for kk, jj in zip(k, j)])
    worst = float(np.max(np.abs(np.column_stack([uv[:, 0], -uv[:, 1]]) * PIXEL - net["xy_true"])))

    graph = gtsam.NonlinearFactorGraph()
    noise = gtsam.noiseModel.Isotropic.Sigma(2, float(net["sigma"]) / PIXEL)
    measured = _pixels(net["xy"])
    for n in range(len(k)):
        graph.add(gtsam.GenericProjectionFactorCal3_S2(measured[n], noise, X[k[n]], L[j[n]], K))
    R0 = approx_rotations(net)
    initial = gtsam.Values()
    for p in range(P):
        initial.insert(X[p], pose(R0[p], net["exteriors"][p, 3:]))
    for q in range(M):
        initial.insert(L[q], gtsam.Point3(*net["points"][q]))
    held = gtsam.noiseModel.Isotropic.Sigma(6, 1e-9)         # NonlinearEquality: LM cannot step (cost inf)
    for p in (0, 1):
        graph.add(gtsam.PriorFactorPose3(X[p], initial.atPose3(X[p]), held))
    for (a, c), value, sigma in zip(net["distance_pairs"], net["distance_values"], net["distance_sigmas"]):
        graph.add(gtsam.RangeFactor3(L[a], L[c], float(value), gtsam.noiseModel.Isotropic.Sigma(1, float(sigma))))
    for members in net.get("horizontal_plane", []):
        for i in members[1:]:
            graph.add(_plane_factor(gtsam, "horizontal_plane", [L[members[0]], L[i]], 1.0))
    for members in net.get("vertical_plane", []):
        base = float(np.linalg.norm(net["points"][members[1], :2] - net["points"][members[0], :2]))
        for i in members[2:]:
            graph.add(_plane_factor(gtsam, "vertical_plane", [L[members[0]], L[members[1]], L[i]], base))
    for linear_solver in ("MULTIFRONTAL_CHOLESKY", "MULTIFRONTAL_QR"):
        params = gtsam.LevenbergMarquardtParams()
        params.setRelativeErrorTol(1e-12)
        params.setAbsoluteErrorTol(1e-12)
        params.setMaxIterations(100)
        params.setLinearSolverType(linear_solver)
        optimizer = gtsam.LevenbergMarquardtOptimizer(graph, initial, params)
        start, cpu = time.perf_counter(), time.process_time()
        values = optimizer.optimize()
        solve, cpu = time.perf_counter() - start, time.process_time() - cpu
        if optimizer.iterations() > 0:        # Cholesky may call the 1e-6 m penalties indeterminate: QR then
            break
    rotations, stations = [], []
    for p in range(P):
        wTc = values.atPose3(X[p])
        rotations.append(D @ wTc.rotation().matrix().T)
        stations.append(np.asarray(wTc.translation()))
    return {"rotations": np.array(rotations), "stations": np.array(stations),
            "points": np.array([values.atPoint3(L[q]) for q in range(M)]),
            "iterations": int(optimizer.iterations()), "solve_s": solve, "solve_cpu_s": cpu, "conversion_error": worst}


SOLVERS = {"photolib": solve_photolib, "pycolmap": solve_pycolmap, "gtsam": solve_gtsam, "scipy": solve_scipy}


def cost(net, solution):
    """v^T P v of a solution: photo coordinates and observed distances (the conditions' misclosures apart)."""
    xy = _project(solution["rotations"], solution["stations"], net["interior"], solution["points"],
                  net["photo_index"], net["point_index"])
    v = (net["xy"] - xy) / float(net["sigma"])
    total = float(np.sum(v ** 2))
    photo_rms = float(np.sqrt(np.mean((net["xy"] - xy) ** 2)))
    for (a, c), value, sigma in zip(net["distance_pairs"], net["distance_values"], net["distance_sigmas"]):
        d = np.linalg.norm(solution["points"][a] - solution["points"][c])
        total += float(((d - value) / sigma) ** 2)
    return total, photo_rms
