"""The dense Gauss-Helmert engine (photolib.leastsquares.dense): the batched assembly against a per-instance reference.

:func:`dense.assemble` evaluates all instances of all terms of one condition in
one generated call and scatters their rows back term by term.  The reference
here does the opposite: one generated call per instance, Eq. (1) per model
point, the chain rule and the placement of every Jacobian entry written out.
The two must agree on every system the sequential solvers assemble.
"""
import numpy as np
import pytest

from photolib import conditions
from photolib.leastsquares import dense
from photolib.commands.simulate import MODEL_SURFACE_CONTROL
from photolib.generated.sequential import absolute_control
from photolib.model.kinds import KIND_TABLE
from photolib.sequential import absolute_orientation as ao
from photolib.sequential import cases
from photolib.sequential.object_terms import build_conditions
from photolib.simulation.stereo import case_scene, stereo_model, surface_scene


def _instance_count(term):
    """Instances of a term: the longest point block (the others hold one instance, shared)."""
    return max([len(np.asarray(src)) for kind, src in term.blocks.values() if kind == "points"] or [1])


def _per_instance(terms, x, l, rows=None, rotation=None):
    """(F, A, B, items) with one generated call per instance and the chain rule by hand.

    With ``rotation`` (the local increment of omega, phi, kappa) Eq. (1) goes one point at a time
    through :meth:`dense.Chain.apply` and a term in increment form through its generated increment form.
    """
    u, n = len(x), len(l)
    F_rows, A_rows, B_rows, items = [], [], [], []
    for term in terms:
        for i in range(_instance_count(term)):
            args, d_x, d_l = [], [], []          # each argument, its derivative by x and by l
            for bname, _, size in term.spec["blocks"]:
                kind, src = term.blocks[bname]
                if kind == "points":
                    src = np.asarray(src)
                    index = src[i if len(src) > 1 else 0]
                    pick = np.zeros((3, n))
                    pick[[0, 1, 2], index] = 1.0
                    if term.chain is None:
                        args.append(l[index])
                        d_x.append(np.zeros((3, u)))
                        d_l.append(pick)
                    elif term.chain.local(rotation):
                        X, dX_dx, dX_dm = term.chain.apply(x, l[index][None], u, rotation)
                        args.append(X[0])
                        d_x.append(dX_dx[0])
                        d_l.append(dX_dm[0] @ pick)
                    else:                       # X = s R x + C, Eq. (1), of this one model point
                        X, J = absolute_control(term.chain.orientation(x), l[index], np.zeros(3))
                        select = np.zeros((7, u))
                        for k, (what, c) in enumerate(term.chain.sources):
                            if what == "x":
                                select[k, c] = 1.0
                        args.append(X)
                        d_x.append(J["orientation"] @ select)
                        d_l.append(J["model_point"] @ pick)
                elif kind == "vector":
                    values, dx, dl = [], np.zeros((size, u)), np.zeros((size, n))
                    for k, (what, c) in enumerate(src):
                        values.append(x[c] if what == "x" else l[c] if what == "l" else c)
                        if what == "x":
                            dx[k, c] = 1.0
                        elif what == "l":
                            dl[k, c] = 1.0
                    args.append(np.array(values) if size > 1 else values[0])
                    d_x.append(dx)
                    d_l.append(dl)
                else:
                    const = np.asarray(src, float)
                    args.append(const[i] if const.ndim == (2 if size > 1 else 1) else const)
                    d_x.append(None)
                    d_l.append(None)
            F, J = (dense._generated(term.name, True, args) if term.local(rotation)
                    else conditions.evaluate(term.name, *args))
            keep = list(range(len(F))) if term.rows is None else list(term.rows)
            A_i, B_i = np.zeros((len(F), n)), np.zeros((len(F), u))
            for (bname, _, size), dx, dl in zip(term.spec["blocks"], d_x, d_l):
                if dx is None:
                    continue
                Jb = np.asarray(J[bname]).reshape(len(F), size)
                A_i += Jb @ dl
                B_i += Jb @ dx
            F_rows.append(F[keep])
            A_rows.append(A_i[keep])
            B_rows.append(B_i[keep])
            items += [term.item] * len(keep)
    F, A, B = np.concatenate(F_rows), np.vstack(A_rows), np.vstack(B_rows)
    if rows is not None:
        keep = np.flatnonzero(rows)
        return F[keep], A[keep], B[keep], [items[k] for k in keep]
    return F, A, B, items


def _agree(batched, reference):
    """True when (F, A, B, items) agree to 1e-12 of each matrix's largest entry, item by item."""
    for got, want in zip(batched[:3], reference[:3]):
        scale = max(np.max(np.abs(want), initial=0.0), 1.0)
        if got.shape != want.shape or not np.allclose(got, want, rtol=0.0, atol=1e-12 * scale):
            return False
    return [i.name for i in batched[3]] == [i.name for i in reference[3]]


@pytest.fixture
def recorded(monkeypatch):
    """Every (terms, x, l, rows, rotation) the sequential solvers assemble, with the batched result."""
    calls = []
    original = dense.Assembly.at

    def spy(self, x, l, rows=None):
        out = original(self, x, l, rows)
        calls.append((self.terms, np.array(x), np.array(l), rows, self.rotation, out))
        return out

    monkeypatch.setattr(dense.Assembly, "at", spy)
    return calls


def _every_kind():
    """A stereo model of the lander scene: its control (MODEL_SURFACE_CONTROL) and every further item of a kind
    with object-space conditions of the sequential system (read from the kinds table, photolib.model.kinds),
    but none on the points of a chosen one with a value alike (the scene's one corner angle written three ways):
    the sphere and the circle come with and without radius."""
    scene = surface_scene(2, line_points=5)
    model = stereo_model(2, 1e-3, scene=scene)
    sequential = {name for name, kind in KIND_TABLE.items() if kind.sequential}
    def key(item):
        return frozenset(item.points), item.value is None
    seen = {key(i) for i in model.items if i.name in MODEL_SURFACE_CONTROL}
    items = []
    for item in model.items:
        if item.name in MODEL_SURFACE_CONTROL or item.kind in sequential and key(item) not in seen:
            items.append(item)
            seen.add(key(item))
    return model, items


def test_the_every_kind_control_holds_every_kind_of_the_sequential_system():
    """The lander scene has an item of every such kind (a new kind of the sequential system adds one)."""
    _, items = _every_kind()
    assert {i.kind for i in items} == {name for name, kind in KIND_TABLE.items() if kind.sequential}


def test_batched_assembly_agrees_with_the_per_instance_reference_on_every_kind():
    model, items = _every_kind()
    obs = dense.Observations(model.model_points | model.camera_stations, 1e-3, model.camera_stations)
    x7 = np.array([1.3, 0.2, -0.3, 0.7, 0.5, -1.0, 2.0])
    terms, shape_names, shape_values = build_conditions(
        items, obs, dense.Chain.full(0), lambda ids: np.array([model.model_points[p] for p in ids]))
    assert len({t.name for t in terms}) >= 14 and len(shape_names) == 14
    rng = np.random.default_rng(3)
    x = np.concatenate([x7, shape_values]) + 1e-3 * rng.standard_normal(7 + len(shape_values))
    l = obs.values + 1e-3 * rng.standard_normal(len(obs.values))
    batched, reference = dense.assemble(terms, x, l), _per_instance(terms, x, l)
    assert _agree(batched, reference)
    rows = rng.random(len(reference[0])) > 0.3
    assert _agree(dense.assemble(terms, x, l, rows), _per_instance(terms, x, l, rows))


def test_the_comparison_catches_instances_in_the_wrong_order():
    """Two instances of one item swapped in the batched rows: the reference comparison must fail."""
    model, items = _every_kind()
    obs = dense.Observations(model.model_points | model.camera_stations, 1e-3, model.camera_stations)
    terms, _, values = build_conditions(items, obs, dense.Chain.full(0),
                                           lambda ids: np.array([model.model_points[p] for p in ids]))
    x = np.concatenate([[1.3, 0.2, -0.3, 0.7, 0.5, -1.0, 2.0], values])
    F, A, B, its = dense.assemble(terms, x, obs.values)
    leg = [k for k, i in enumerate(its) if i.name == "leg_2"]
    swap = np.arange(len(F))
    swap[leg[0]], swap[leg[2]] = leg[2], leg[0]           # instance 1 and 2 of the vertical line
    assert not _agree((F[swap], A[swap], B[swap], [its[k] for k in swap]), _per_instance(terms, x, obs.values))


@pytest.mark.parametrize("case", ["one_known_distance", "two_nonparallel_vertical_planes", "two_vertical_lines",
                                  "two_nonparallel_horizontal_lines", "horizontal_angle_side_along_Y_apex_origin",
                                  "known_shape_with_dimensions", "known_circle_with_radius", "one_inclined_line",
                                  "known_angle", "known_vertical_angle"])
def test_the_paper_cases_assemble_as_the_per_instance_reference(case, recorded):
    model = case_scene(case, seed=1, noise_sigma=1e-3, n_points=5)
    cases.solve_case(case, model)
    ao.absolute_orientation(model, model.items)
    assert recorded
    for terms, x, l, rows, rotation, out in recorded:
        assert _agree(out, _per_instance(terms, x, l, rows, rotation))


def test_the_general_orientation_on_every_kind_assembles_as_the_reference(recorded):
    model, items = _every_kind()
    items = [i for i in items if i.name not in ("boulder", "crater_rim", "panel_angle", "deck")]   # solvable
    ao.absolute_orientation(model, items)
    assert len(recorded) >= 3 and any(rotation is not None for *_, rotation, _ in recorded)   # both forms
    for terms, x, l, rows, rotation, out in recorded:
        assert _agree(out, _per_instance(terms, x, l, rows, rotation))


@pytest.mark.parametrize("shared", [False, True])
def test_the_cofactor_of_many_sparse_conditions_is_the_dense_product(shared):
    """A Q A^T summed over the shared observations (or densely when one observation is in every condition)."""
    rng = np.random.default_rng(5)
    m, n = 400, 900
    A = np.zeros((m, n))
    for i in range(m):                                   # each condition involves a few observations
        A[i, rng.choice(n, 6, replace=False)] = rng.standard_normal(6)
    if shared:
        A[:, 0] = rng.standard_normal(m)
    q = rng.uniform(0.0, 2.0, n) * (rng.random(n) > 0.1)      # some exact observations
    M = dense.cofactor_of_conditions(A, q)
    want = (A * q) @ A.T
    np.testing.assert_allclose(M, want, rtol=0.0, atol=1e-14 * np.abs(want).max())
    np.testing.assert_array_equal(M != 0, want != 0)    # the blocks of conditions: only shared observations link
