"""The least-squares engine: reduced vs dense, Gauss-Helmert observations, constraints, errors."""
import numpy as np
import pytest

from photolib.leastsquares import errors, iterate
from photolib.leastsquares import terms
from photolib.simultaneous.bundle import Bundle
from photolib.model.control import ControlItem
from photolib.generated.collinearity import collinearity
from photolib.simulation.mission import simulate_mission


def small_network(seed=0, sigma=5e-6, n_points=12, n_photos=4):
    """A mission with relative control of every kind, approximations perturbed from the truth."""
    m = simulate_mission(seed, n_photos=n_photos, n_points=n_points, sigma_photo=sigma)
    rng = np.random.default_rng(seed + 100)
    approx = {"photos": {p: m.photos[p].exterior + rng.normal(0, [1e-3] * 3 + [1e-2] * 3) for p in m.photo_ids},
              "points": {q: m.object_points[q] + rng.normal(0, 1e-2, 3) for q in m.point_ids}}
    return m, approx


def build(m, approx, extra=(), sigma=None):
    b = Bundle.from_mission(m, control=list(m.control) + list(extra), approximations=approx, sigma=sigma)
    return b


def exact_base(m, a="P2", b="P3"):
    d = np.linalg.norm(m.photos[a].exterior[3:] - m.photos[b].exterior[3:])
    return ControlItem("distance", (a, b), value=float(d), name=f"exact base {a}-{b}")


@pytest.fixture(scope="module")
def both():
    m, approx = small_network()
    b = build(m, approx, [exact_base(m)])
    return m, b.adjust(), b.adjust(dense=True)


def test_reduced_and_dense_agree(both):
    m, reduced, dense = both
    assert reduced.iterations == dense.iterations
    for q in m.point_ids:
        np.testing.assert_allclose(reduced.points[q], dense.points[q], atol=1e-11)
    for p in m.photo_ids:
        np.testing.assert_allclose(reduced.photos[p], dense.photos[p], atol=1e-11)
    for s in reduced.shapes:
        np.testing.assert_allclose(reduced.shapes[s], dense.shapes[s], atol=1e-10)


def test_reduced_and_dense_cofactors_agree(both):
    m, reduced, dense = both
    keys = [m.point_ids[0], m.point_ids[-1], "P1", "P3", next(iter(reduced.shapes))]
    Qr, Qd = reduced.joint_covariance(keys), dense.joint_covariance(keys)
    assert np.abs(Qr - Qd).max() <= 1e-8 * np.abs(Qd).max()
    tr, td = reduced.statistics.table(), dense.statistics.table()
    np.testing.assert_allclose(tr["redundancy_number"], td["redundancy_number"], atol=1e-8)
    np.testing.assert_allclose(tr["w"], td["w"], atol=1e-7)


def test_network_has_local_global_and_shape_unknowns(both):
    m, reduced, _ = both
    layout = reduced.iteration.linearization.layout
    assert layout.n_global == 1                           # the exact base: a constraint on two photos
    assert len(reduced.shapes) == 3                       # two spheres and a circle
    assert (layout.group_unknowns > 3).any()              # groups of points tied by relative control
    assert len(layout.classes) > 1


def test_gauss_helmert_observations_satisfy_their_conditions(both):
    """At the solution F(x, l_obs + v) = 0 for every observed condition (distances, angles)."""
    _, reduced, _ = both
    it = reduced.iteration
    lin = terms.linearize(it.parameters, it.linearization.layout, it.residuals)
    for lt in lin.terms:
        if lt.W is not None:
            assert np.abs(lt.F).max() < 1e-9 * max(1.0, np.abs(lt.J[0]).max()), lt.term.kind


def test_collinearity_gives_the_familiar_parametric_model():
    """For photo coordinates A = I, so w = F(x0, l_obs) and v = -(B dx + w)."""
    m, approx = small_network(seed=1)
    r = build(m, approx).adjust(statistics=False)
    lin = r.iteration.linearization
    lt = lin.terms[0]
    assert lt.term.kind == "photo coordinates"
    np.testing.assert_allclose(lt.A, np.broadcast_to(np.eye(2), lt.A.shape))


def test_residuals_are_observed_minus_adjusted_projection():
    m, approx = small_network(seed=2)
    r = build(m, approx).adjust(statistics=False)
    P = r.parameters
    k, j = r.observation_index["photo_index"], r.observation_index["point_index"]
    F, _ = collinearity(P.photos[k], P.points[j], m.xy + r.photo_residuals, m.interiors()[k])
    assert np.abs(F).max() < 1e-12


def test_convergence_error_after_the_iteration_limit():
    m, approx = small_network(seed=3)
    with pytest.raises(errors.ConvergenceError, match="no convergence in 2 iterations") as info:
        build(m, approx).adjust(max_iterations=2)
    assert len(info.value.history) == 2


def test_divergence_on_a_degenerate_start():
    m, approx = small_network(seed=4)
    q = m.point_ids[0]
    approx["points"][q] = approx["photos"]["P1"][3:].copy()          # the point at a camera station
    with pytest.raises(errors.DivergenceError, match="not finite"):
        build(m, approx).adjust()


def test_damped_steps_recover_a_poor_scale():
    """A network started at a third of its scale: damped steps, then convergence."""
    m, approx = small_network(seed=5)
    centre = np.mean(list(approx["points"].values()), axis=0)
    approx = {"photos": {p: np.r_[e[:3], centre + (e[3:] - centre) / 3] for p, e in approx["photos"].items()},
              "points": {q: centre + (x - centre) / 3 for q, x in approx["points"].items()}}
    r = build(m, approx).adjust(statistics=False, approach=False)
    assert r.converged and min(h["step"] for h in r.history) < 1.0
    truth = build(m, {"photos": {p: m.photos[p].exterior for p in m.photo_ids},
                      "points": dict(m.object_points)}).adjust(statistics=False)
    assert abs(r.sigma0 - truth.sigma0) < 1e-9
    approached = build(m, approx).adjust(statistics=False)         # the approach takes the damped steps
    assert approached.approach["ran"] and min(h["step"] for h in approached.approach["history"]) < 1.0
    assert abs(approached.sigma0 - truth.sigma0) < 1e-9


def _term(points_index, xy, photos_index, interiors):
    return terms.Term("collinearity", [terms.Unknown("photo", photos_index), terms.Unknown("point", points_index),
                                     terms.Observed(xy, 5e-6), terms.Fixed(interiors)],
                    [f"o{n}" for n in range(len(xy))], "photo coordinates")


def test_term_checks_its_observations():
    with pytest.raises(errors.InputError, match="standard deviation"):
        terms.Term("collinearity", [terms.Unknown("photo", [0]), terms.Unknown("point", [0]),
                                  terms.Observed([[0.0, 0.0]], [[0.0, 1e-6]]), terms.Fixed([0.035, 0, 0])],
                 ["o0"], "photo coordinates")
    with pytest.raises(errors.InputError, match="not finite"):
        terms.Term("collinearity", [terms.Unknown("photo", [0]), terms.Unknown("point", [0]),
                                  terms.Observed([[np.nan, 0.0]], 1e-6), terms.Fixed([0.035, 0, 0])],
                 ["o0"], "photo coordinates")
    with pytest.raises(ValueError, match="needs Unknown"):
        terms.Term("collinearity", [terms.Fixed([0.0] * 6), terms.Unknown("point", [0]),
                                  terms.Observed([[0.0, 0.0]], 1e-6), terms.Fixed([0.035, 0, 0])], ["o0"])


def test_parallel_rays_are_a_named_singular_point():
    """A point on the line through both camera stations has parallel rays: not determined."""
    m, approx = small_network(seed=6)
    ext = m.exteriors()
    c1, c2 = ext[0, 3:], ext[1, 3:]
    bad = c2 + 2.0 * (c2 - c1)                           # beyond P2, on the base line
    P = terms.Parameters(ext, np.vstack([m.points_array(), bad]), np.zeros((0, 4)),
                       list(m.photo_ids), list(m.point_ids) + ["on the base"])
    xy_bad = np.array([-collinearity(ext[k], bad, np.zeros(2), m.interiors()[k])[0] for k in (0, 1)])
    k = np.r_[m.photo_index, 0, 1]
    j = np.r_[m.point_index, len(m.point_ids), len(m.point_ids)]
    xy = np.vstack([m.xy, xy_bad])
    anchor = terms.Term("observed_exterior", [terms.Unknown("photo", np.arange(len(ext))), terms.Observed(ext)],
                      list(m.photo_ids), "minimal constraint")
    scale = terms.Term("point_coordinates", [terms.Unknown("point", [0]), terms.Observed(m.points_array()[:1])],
                     ["p0"], "minimal constraint")
    with pytest.raises(errors.SingularSystemError, match="'on the base' not determined"):
        iterate.iterate(P, [_term(j, xy, k, m.interiors()[k]), anchor, scale])


def test_duplicate_constraint_is_a_named_conflict():
    m, approx = small_network(seed=7)
    deck = next(c for c in m.control if c.name == "lander deck")
    twice = ControlItem("horizontal_line", deck.points[:2], name="deck edge level")
    with pytest.raises(errors.ConstraintConflictError, match="deck edge level.*lander deck|lander deck.*deck edge"):
        build(m, approx, [twice]).adjust()


def test_contradicting_control_points_are_a_conflict():
    m, approx = small_network(seed=8)
    q = m.point_ids[3]
    one = ControlItem("control_point", (q,), value=tuple(m.object_points[q]), name="survey A")
    two = ControlItem("control_point", (q,), value=tuple(m.object_points[q] + 0.1), name="survey B")
    with pytest.raises(errors.ConstraintConflictError, match="survey A"):
        build(m, approx, [one, two]).adjust()


def test_vertical_angle_on_a_vertical_plane_is_redundant():
    """Eq. (33) of a vertical angle on three points of a vertical plane repeats the plane's condition."""
    m, approx = small_network(seed=9)
    rock = next(c for c in m.control if c.kind == "vertical_plane")
    angle = ControlItem("vertical_angle", rock.points[:3], name="angle on the face")
    with pytest.raises(errors.ConstraintConflictError, match="'angle on the face', 'rock face'.*redundant"):
        build(m, approx, [angle]).adjust()


# ---------------------------------------------------------------------------- history, progress, module sizes


def _rough_levelled_network(seed=0):
    """Three photos, a gnomon (vertical line, length) and a level deck, from a rough start (3 cm, 0.3 deg)."""
    m = simulate_mission(seed, n_photos=3, n_points=10)
    by = {c.name: c for c in m.control}
    rng = np.random.default_rng(seed)
    approx = {"photos": {p: m.photos[p].exterior + rng.normal(0, [5e-3] * 3 + [3e-2] * 3) for p in m.photo_ids},
              "points": {q: m.object_points[q] + rng.normal(0, 3e-2, 3) for q in m.point_ids}}
    return Bundle.from_mission(m, control=[by["gnomon vertical"], by["gnomon length"], by["lander deck"]],
                               approximations=approx)


def test_history_sigma0_uses_the_redundancy_of_its_own_iteration():
    """At a rough start the first datum analysis holds more rows than the last: each sigma0 uses its own r."""
    r = _rough_levelled_network().adjust(statistics=False)
    rows = [h["datum_rows"] for h in r.history]
    assert rows[0] > rows[-1] == r.datum_rows                       # the datum rows did change
    for h in r.history:
        assert h["redundancy"] == r.redundancy + h["datum_rows"] - r.datum_rows
        assert abs(h["sigma0"] - np.sqrt(h["vtpv"] / h["redundancy"])) < 1e-12
    assert abs(r.history[-1]["sigma0"] - r.sigma0) < 1e-12 * r.sigma0


def test_progress_is_called_once_per_iteration():
    entries = []
    r = _rough_levelled_network().adjust(statistics=False, progress=entries.append)
    assert len(entries) == r.iterations and [e["iteration"] for e in entries] == list(range(1, r.iterations + 1))
    for e, h in zip(entries, r.history):
        assert e["max_correction"] == h["max_correction"] and e["sigma0"] == h["sigma0"]
