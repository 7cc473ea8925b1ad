"""BAL files ("Bundle Adjustment in the Large", Agarwal et al. 2010): read and write, plain or bz2.

The text format (https://grail.cs.washington.edu/projects/bal/)::

    <cameras> <points> <observations>
    <camera index> <point index> <x> <y>        one line per observation
    <9 numbers per camera>                       R as an angle-axis vector, t, f, k1, k2
    <3 numbers per point>

The parameters are read as whitespace-separated numbers (BAL writes one per line).  Every
defect -- a truncated file, counts that do not match, a non-number, an index out of range --
raises :class:`BALFileError` naming the line.  Rotations are returned as matrices (Rodrigues,
Eq. (5)) and written back as angle-axis vectors.
"""
import bz2
from pathlib import Path

import numpy as np

from ..model.rotation import axis_angle_from_matrix, rotation_about_line
from ..simultaneous.bal_bundle import BALProblem
from .files import write_outputs


class BALFileError(ValueError):
    """A BAL file that cannot be read; the message names the file and the line."""


def _text(path):
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as error:
        raise BALFileError(f"{path}: cannot read: {error.strerror or error}") from None
    try:
        if raw[:3] == b"BZh":
            raw = bz2.decompress(raw)
        return raw.decode("ascii")
    except (OSError, ValueError, EOFError) as error:      # bad bz2 stream, not ASCII text
        raise BALFileError(f"{path}: not a BAL text file (plain or bz2): {error}") from None


def _numbers(path, tokens, lines, what):
    """float array of tokens; the first non-number raises naming its line."""
    try:
        values = np.array(tokens, dtype=float)
    except ValueError:
        values = None
    if values is None or not np.all(np.isfinite(values)):
        for token, line in zip(tokens, lines):
            try:
                ok = np.isfinite(float(token))
            except ValueError:
                ok = False
            if not ok:
                raise BALFileError(f"{path}: line {line}: {what}: {token!r} is not a finite number") from None
    return values


def _header(path, lines):
    fields = lines[0].split() if lines else []
    if len(fields) != 3 or not all(f.isdigit() for f in fields):
        raise BALFileError(f"{path}: line 1: expected three counts (cameras points observations), "
                           f"found {lines[0][:60] if lines else 'an empty file'!r}")
    counts = [int(f) for f in fields]
    if min(counts) == 0:
        raise BALFileError(f"{path}: line 1: the counts of cameras, points and observations must be positive")
    return counts


def _observations(path, lines, n_cameras, n_points, n_observations):
    rows = [line.split() for line in lines[1:1 + n_observations]]
    if len(rows) < n_observations:
        raise BALFileError(f"{path}: line {len(lines) + 1}: file ends after {len(rows)} of "
                           f"{n_observations} observations (truncated)")
    for k, row in enumerate(rows):
        if len(row) != 4:
            raise BALFileError(f"{path}: line {k + 2}: observation {k + 1} needs 4 numbers "
                               f"(camera point x y), found {len(row)} (wrong counts in line 1?)")
    flat = [t for row in rows for t in row]
    values = _numbers(path, flat, np.repeat(np.arange(2, n_observations + 2), 4), "observation").reshape(-1, 4)
    for column, name, count in ((0, "camera", n_cameras), (1, "point", n_points)):
        index = values[:, column]
        bad = np.flatnonzero((index != np.round(index)) | (index < 0) | (index >= count))
        if len(bad):
            raise BALFileError(f"{path}: line {bad[0] + 2}: {name} index {rows[bad[0]][column]} is not "
                               f"an integer in 0..{count - 1}")
    return values[:, 0].astype(np.int64), values[:, 1].astype(np.int64), values[:, 2:].copy()


def _parameters(path, lines, start, n_cameras, n_points):
    rows = [line.split() for line in lines[start:]]
    counts = [len(r) for r in rows]
    line_of = np.repeat(np.arange(start + 1, start + 1 + len(rows)), counts)
    tokens = [t for r in rows for t in r]
    need = 9 * n_cameras + 3 * n_points
    if len(tokens) < need:
        cameras_done = min(len(tokens), 9 * n_cameras)
        where = (f"camera {cameras_done // 9 + 1} of {n_cameras}" if len(tokens) < 9 * n_cameras else
                 f"point {(len(tokens) - 9 * n_cameras) // 3 + 1} of {n_points}")
        raise BALFileError(f"{path}: line {len(lines) + 1}: file ends in {where}: {len(tokens)} of {need} "
                           f"parameter numbers (truncated)")
    if len(tokens) > need:
        raise BALFileError(f"{path}: line {line_of[need]}: {len(tokens) - need} numbers after the last "
                           f"point (the counts in line 1 are wrong)")
    values = _numbers(path, tokens, line_of, "camera or point parameter")
    return values[:9 * n_cameras].reshape(n_cameras, 9), values[9 * n_cameras:].reshape(n_points, 3)


def rotation_from_angle_axis(a):
    """Rodrigues: the rotation by |a| about a / |a| (identity for a = 0), Eq. (5)."""
    angle = float(np.linalg.norm(a))
    return np.eye(3) if angle == 0.0 else rotation_about_line(a, angle)


def angle_axis_from_rotation(R):
    axis, angle = axis_angle_from_matrix(R)
    return axis * angle


def read_bal(path):
    """The :class:`BALProblem` of a BAL file (plain text or bz2)."""
    lines = _text(path).splitlines()
    n_cameras, n_points, n_observations = _header(path, lines)
    camera_index, point_index, observations = _observations(path, lines, n_cameras, n_points, n_observations)
    cameras, points = _parameters(path, lines, 1 + n_observations, n_cameras, n_points)
    rotations = np.array([rotation_from_angle_axis(a) for a in cameras[:, :3]])
    return BALProblem(camera_index, point_index, observations, rotations, cameras[:, 3:].copy(), points)


def bal_text(problem):
    """The problem in BAL's text format: header, observations, then 9 numbers per camera, 3 per point."""
    n_cameras, n_points, n_observations = problem.sizes
    out = [f"{n_cameras} {n_points} {n_observations}"]
    out += [f"{c} {p} {x!r} {y!r}" for c, p, (x, y) in
            zip(problem.camera_index.tolist(), problem.point_index.tolist(), problem.observations.tolist())]
    angle_axis = np.array([angle_axis_from_rotation(R) for R in problem.rotations])
    parameters = np.concatenate([np.column_stack([angle_axis, problem.cameras]).ravel(), problem.points.ravel()])
    out += [f"{v:.16e}" for v in parameters]
    return "\n".join(out) + "\n"


def write_bal(path, problem):
    """Write ``problem`` completely or not at all in BAL's text format (bz2 when the name ends in .bz2)."""
    text = bal_text(problem)
    write_outputs({path: bz2.compress(text.encode("ascii")) if str(path).endswith(".bz2") else text})
