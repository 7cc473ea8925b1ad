"""Every generated function against sympy and against finite differences.

For each catalogue entry, N random instances are evaluated in ONE call of
the generated function; its misclosure F and every Jacobian block must equal
sympy's own evaluation of :attr:`Condition.expression` and
:meth:`Condition.jacobian` (lambdified without common-subexpression
elimination, so an independent evaluation path), and central finite
differences of the generated F.  Two families of instances: well-conditioned
ones, and near-degenerate ones (nearly coincident or collinear points, angles
1e-3 from a singular value, points nearly coplanar, a line nearly parallel to
the YZ-plane, ...), each entry's own (Condition.near_degenerate, written next
to its model in photolib/symbolic/; the numeric helpers in
photolib.symbolic.instances).
"""
import functools

import numpy as np
import pytest
import sympy as sp

from photolib import conditions
from photolib.symbolic import CATALOGUE, entry
from photolib.symbolic.instances import random_attitudes

NAMES = [c.name for c in CATALOGUE]
N = 20                # instances per generated call
STEP = 1e-6           # central-difference step
SYMPY_RTOL = 1e-10
# Near gimbal lock (phi' 1e-3 from pi/2) an angle's derivative divides by
# 1 - sin(phi')^2 ~ 1e-6: any evaluation order loses ~1e6 eps ~ 1e-10.
SYMPY_RTOL_DEGENERATE = 1e-8
FD_RTOL = 1e-6
# Near-degenerate instances put some lengths at TINY = 1e-3 (photolib.symbolic.
# instances).  The central difference then has a truncation error ~ (STEP / TINY)^2 = 1e-6 relative, and 1/d-type
# conditions (scale from a distance) amplify it: allow 1e-4.
FD_RTOL_DEGENERATE = 1e-4


# --------------------------------------------------------------------------
# sympy reference
# --------------------------------------------------------------------------

@functools.lru_cache(maxsize=None)
def sympy_function(name):
    """lambdify F and every Jacobian block of the entry, once per entry."""
    condition = entry(name)
    symbols = [s for b in condition.blocks for s in b.symbols]
    expressions = list(condition.expression)
    for block in condition.differentiated:
        expressions += list(condition.jacobian(block.name))
    return sp.lambdify(symbols, expressions, modules="numpy", cse=False)


def sympy_reference(name, args):
    """(F, J) of the entry evaluated by sympy, same layout as the generated code."""
    condition = entry(name)
    n = np.broadcast_shapes(*(np.shape(a)[:1] for a in args))[0]
    columns = []
    for block, array in zip(condition.blocks, args):
        array = np.asarray(array, dtype=float)
        columns += [array] if block.size == 1 else [array[..., k] for k in range(block.size)]
    values = [np.broadcast_to(np.asarray(v, dtype=float), (n,))
              for v in sympy_function(name)(*columns)]
    rows = condition.rows
    F = np.stack(values[:rows], axis=-1)
    J, k = {}, rows
    for block in condition.differentiated:
        size = rows * block.size
        J[block.name] = np.stack(values[k:k + size], axis=-1).reshape(n, rows, block.size)
        k += size
    return F, J


# --------------------------------------------------------------------------
# comparisons
# --------------------------------------------------------------------------

def first_order_scale(name, args, J):
    """Per instance and row: sum |dF/dx| |x| + 1e-300, the size of F's terms."""
    condition = entry(name)
    scale = 1e-300
    for block, array in zip(condition.blocks, args):
        if block.role == "constant":
            continue
        x = np.abs(np.asarray(array, dtype=float)).reshape(len(array), 1, block.size)
        scale = scale + np.sum(np.abs(J[block.name]) * x, axis=-1)
    return scale


def row_scale(J):
    """Per instance and row: the largest |Jacobian entry| over all blocks."""
    return np.max(np.concatenate([np.abs(v) for v in J.values()], axis=-1), axis=-1) + 1e-300


def assert_close(what, actual, expected, scale, rtol):
    """|actual - expected| <= rtol (|expected| + scale), reporting the worst entry."""
    error = np.abs(actual - expected) / (np.abs(expected) + scale)
    worst = np.unravel_index(np.argmax(error), error.shape)
    assert error[worst] <= rtol, (
        f"{what}: relative error {error[worst]:.2e} > {rtol:.0e} at {worst}: "
        f"got {actual[worst]!r}, expected {expected[worst]!r}")


def central_differences(name, args, block_index):
    """d F / d block by central differences of the generated F (vectorized over instances)."""
    function = conditions.function(name)
    array = np.asarray(args[block_index], dtype=float)
    size = 1 if array.ndim == 1 else array.shape[-1]
    columns = []
    for c in range(size):
        shifted = []
        for sign in (+1.0, -1.0):
            moved = array.copy()
            if array.ndim == 1:
                moved += sign * STEP
            else:
                moved[:, c] += sign * STEP
            call = list(args)
            call[block_index] = moved
            shifted.append(function(*call)[0])
        columns.append((shifted[0] - shifted[1]) / (2 * STEP))
    return np.stack(columns, axis=-1)


def check_entry(name, args, fd_rtol, sympy_rtol=SYMPY_RTOL):
    condition = entry(name)
    F, J = conditions.function(name)(*args)
    F_ref, J_ref = sympy_reference(name, args)
    assert F.shape == (N, condition.rows)
    assert sorted(J) == sorted(b.name for b in condition.differentiated)
    f_scale = first_order_scale(name, args, J_ref)
    assert_close(f"{name}: F vs sympy", F, F_ref, f_scale, sympy_rtol)
    j_scale = row_scale(J_ref)[..., None]
    for k, block in enumerate(condition.blocks):
        if block.role == "constant":
            continue
        assert J[block.name].shape == (N, condition.rows, block.size)
        assert_close(f"{name}: J[{block.name}] vs sympy", J[block.name], J_ref[block.name],
                     j_scale, sympy_rtol)
        fd = central_differences(name, args, k)
        assert_close(f"{name}: J[{block.name}] vs central differences", J[block.name], fd,
                     j_scale, fd_rtol)


# --------------------------------------------------------------------------
# random instances
# --------------------------------------------------------------------------

# Block defaults. Photo and similarity angles stay within +-0.6 rad, far from gimbal
# lock; other blocks U(-5, 5); one-symbol observations positive; an attitude R0 of the
# increment forms any rotation.
def _block_default(block, rng, n):
    if block.name == "attitude":
        return random_attitudes(rng, n)
    if block.name in ("sphere", "circle"):        # centre U(-3, 3); d in [1, 10] or R in [1, 5]
        last = rng.uniform(1, 10, n) if block.name == "sphere" else rng.uniform(1, 5, n)
        return np.column_stack([rng.uniform(-3, 3, (n, 3)), last])
    if block.role == "exterior_orientation":      # omega, phi, kappa, Xc, Yc, Zc
        return np.column_stack([rng.uniform(-0.6, 0.6, (n, 3)), rng.uniform(-5, 5, (n, 3))])
    if block.role == "orientation" and block.size == 7:   # s, omega, phi, kappa, Cx, Cy, Cz
        return np.column_stack([rng.uniform(0.5, 2, n), rng.uniform(-0.5, 0.5, (n, 3)),
                                rng.uniform(-10, 10, (n, 3))])
    if block.size == 1:
        if block.role == "observation":           # lengths, radii, angles: positive
            return rng.uniform(1, 10, n) if block.name != "theta" else rng.uniform(0.3, 2.8, n)
        if block.role == "constant":
            return rng.uniform(-np.pi, np.pi, n)
        return rng.uniform(0.5, 2.0, n)
    return rng.uniform(-5, 5, (n, block.size))


def well_conditioned(name, rng, n=N):
    """{block name: array} of n generic instances of the entry: the block defaults, then the entry's own."""
    args = {b.name: _block_default(b, rng, n) for b in entry(name).blocks}
    if entry(name).well_conditioned:
        entry(name).well_conditioned(args, rng, n)
    return args


def near_degenerate(name, rng, n=N):
    """n instances of the entry near its singular cases (Condition.near_degenerate, next to its model)."""
    args = well_conditioned(name, rng, n)
    entry(name).near_degenerate(args, rng, n)
    return args


def ordered(name, args):
    return [args[b.name] for b in entry(name).blocks]


# --------------------------------------------------------------------------
# tests
# --------------------------------------------------------------------------

def test_every_entry_has_near_degenerate_instances():
    missing = [c.name for c in CATALOGUE if not callable(c.near_degenerate)]
    assert not missing, f"give these catalogue entries near_degenerate instances in photolib/symbolic/: {missing}"


@pytest.mark.parametrize("name", NAMES)
def test_well_conditioned_instances(name, rng):
    check_entry(name, ordered(name, well_conditioned(name, rng)), FD_RTOL)


@pytest.mark.parametrize("name", NAMES)
def test_near_degenerate_instances(name, rng):
    check_entry(name, ordered(name, near_degenerate(name, rng)), FD_RTOL_DEGENERATE,
                SYMPY_RTOL_DEGENERATE)


@pytest.mark.parametrize("name", NAMES)
def test_leading_axes_broadcast(name, rng):
    """Instances laid out (4, 5) give the same numbers as 20 in a row."""
    args = ordered(name, well_conditioned(name, rng))
    F, J = conditions.function(name)(*args)
    F2, J2 = conditions.function(name)(*(np.reshape(a, (4, 5) + np.shape(a)[1:]) for a in args))
    assert F2.shape == (4, 5) + F.shape[1:]
    np.testing.assert_array_equal(F2.reshape(F.shape), F)
    for block in J:
        np.testing.assert_array_equal(J2[block].reshape(J[block].shape), J[block])


def test_checker_detects_a_wrong_jacobian(rng):
    """The comparisons above are not vacuous: an error of 1e-5 of the row scale is caught."""
    name = "general_plane"
    args = ordered(name, well_conditioned(name, rng))
    F, J = conditions.function(name)(*args)
    scale = row_scale(J)[..., None]
    wrong = J["point_3"].copy()
    wrong[7, 0, 1] += 1e-5 * scale[7, 0, 0]
    with pytest.raises(AssertionError, match="central differences"):
        assert_close("general_plane: J[point_3] vs central differences", wrong,
                     central_differences(name, args, 2), scale, FD_RTOL)
