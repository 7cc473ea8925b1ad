"""A simulated BAL problem: cameras on a circle looking at a cloud of points, BAL's camera model."""
import numpy as np

from ..model.rotation import rotation_opk
from ..simultaneous.bal_bundle import BALProblem, evaluate


def simulated_bal_problem(cameras=6, points=150, seed=0, f=500.0, k1=-0.1, k2=0.02, noise=0.0):
    """(truth, observed) BALProblems: the exact scene, and observations with ``noise`` pixels added.

    Cameras stand on a circle of radius 10 around a cloud of points within 2 of the origin and
    look at it (BAL's convention: the camera looks down its -z axis, P = R X + t).
    """
    rng = np.random.default_rng(seed)
    azimuth = np.linspace(0, 1.2, cameras)
    rotations, translations = [], []
    for a in azimuth:
        centre = 10.0 * np.array([np.sin(a), 0.0, np.cos(a)])
        R = rotation_opk(0.0, a, 0.0) @ rotation_opk(*rng.normal(0, 0.01, 3))
        rotations.append(R)
        translations.append(-R @ centre)
    rotations = np.array(rotations)
    intrinsics = np.column_stack([np.full(cameras, f), np.full(cameras, k1), np.full(cameras, k2)])
    intrinsics *= 1 + 0.01 * rng.normal(size=intrinsics.shape)
    xyz = rng.uniform(-2, 2, (points, 3))
    camera_index = np.repeat(np.arange(cameras), points)
    point_index = np.tile(np.arange(points), cameras)
    truth = BALProblem(camera_index, point_index, np.zeros((len(camera_index), 2)), rotations,
                       np.column_stack([translations, intrinsics]), xyz)
    F, _, _ = evaluate(truth)
    truth.observations = -F                                 # F = observed - computed, observed 0
    observed = BALProblem(camera_index, point_index, truth.observations + noise * rng.normal(size=F.shape),
                          rotations, truth.cameras.copy(), xyz.copy())
    return truth, observed
