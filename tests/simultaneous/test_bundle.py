"""The bundle with relative control: recovery of the truth, constraints, bookkeeping, bad input."""
import numpy as np
import pytest

from photolib.simultaneous import datum
from photolib.leastsquares.layout import Layout
from photolib.simultaneous.bundle import Bundle
from photolib.simultaneous.bundle_terms import BundleError, fit_circle, fit_sphere
from photolib.model.control import ControlError, ControlItem
from photolib.sequential.closed_forms import circle_fit, sphere_fit
from photolib.simulation.mission import simulate_mission


def similarity_fit(x, X):
    """X ~ s R x + t by least squares (Umeyama): returns the transformed x."""
    mx, mX = x.mean(axis=0), X.mean(axis=0)
    U, S, Vt = np.linalg.svd((X - mX).T @ (x - mx))
    D = np.diag([1, 1, np.sign(np.linalg.det(U @ Vt))])
    R = U @ D @ Vt
    s = np.trace(np.diag(S) @ D) / np.sum((x - mx) ** 2)
    return s * (x - mx) @ R.T + mX


def perturbed(m, seed, angle=1e-3, length=1e-2):
    rng = np.random.default_rng(seed)
    return {"photos": {p: m.photos[p].exterior + rng.normal(0, [angle] * 3 + [length] * 3) for p in m.photo_ids},
            "points": {q: m.object_points[q] + rng.normal(0, length, 3) for q in m.point_ids}}


def estimates(result, m):
    return np.array([result.points[q] for q in m.point_ids]), np.array([result.photos[p] for p in m.photo_ids])


@pytest.fixture(scope="module")
def noise_free():
    m = simulate_mission(11, n_photos=5, n_points=25, sigma_photo=0.0)
    b = Bundle.from_mission(m, approximations=perturbed(m, 1), sigma=5e-6)
    return m, b.adjust()


def test_noise_free_mission_recovers_the_truth(noise_free):
    m, r = noise_free
    P, _ = estimates(r, m)
    T = m.points_array()
    i, j = np.triu_indices(len(T), 1)
    np.testing.assert_allclose(np.linalg.norm(P[i] - P[j], axis=1), np.linalg.norm(T[i] - T[j], axis=1), atol=1e-9)
    # the control fixes scale and levelling: heights differences are true, plan up to a rotation about Z
    np.testing.assert_allclose(P[:, 2] - P[0, 2], T[:, 2] - T[0, 2], atol=1e-9)
    assert np.abs(similarity_fit(P, T) - T).max() < 1e-9
    assert r.sigma0 < 1e-6


def test_noise_free_constraints_hold_to_round_off(noise_free):
    _, r = noise_free
    assert len(r.misclosures) >= 8
    assert r.max_misclosure < 1e-10


def test_noise_free_angles_and_shapes(noise_free):
    m, r = noise_free
    for item in m.control:
        if item.kind == "angle":
            a, b, c = (r.points[p] for p in item.points)
            u, v = b - a, c - a
            assert abs(np.arccos(u @ v / np.linalg.norm(u) / np.linalg.norm(v)) - item.value) < 1e-10
        if item.kind == "sphere" and item.value is not None:
            a, b, c, d = r.shapes[item.name]
            assert abs(np.sqrt(a * a + b * b + c * c + d) - item.value) < 1e-10


def test_free_network_recovers_shape_after_a_similarity():
    m = simulate_mission(12, n_photos=4, n_points=30, sigma_photo=0.0)
    r = Bundle.from_mission(m, control=False, approximations=perturbed(m, 2), sigma=5e-6).adjust()
    assert r.datum.defect == 7 and r.datum_rows == 7
    P, E = estimates(r, m)
    X = np.vstack([P, E[:, 3:]])
    T = np.vstack([m.points_array(), m.exteriors()[:, 3:]])
    assert np.abs(similarity_fit(X, T) - T).max() < 1e-9


def test_initial_values_follow_the_paper_and_reach_the_same_solution():
    m = simulate_mission(13, n_photos=4, n_points=30)
    b = Bundle.from_mission(m)
    report = b.initial_values()
    assert report["pair"] is not None and len(report["resected"]) == 2
    started = b.adjust(statistics=False)
    truth = Bundle.from_mission(m, approximations="truth").adjust(statistics=False)
    P1, _ = estimates(started, m)
    P2, _ = estimates(truth, m)
    i, j = np.triu_indices(len(P1), 1)
    d1, d2 = np.linalg.norm(P1[i] - P1[j], axis=1), np.linalg.norm(P2[i] - P2[j], axis=1)
    assert np.abs(d1 - d2).max() < 1e-7
    assert abs(started.sigma0 - truth.sigma0) < 1e-8


def _bundle_with(m, items):
    return Bundle.from_mission(m, control=items, approximations="truth")


def test_constraint_rows_follow_the_paper_counts():
    m = simulate_mission(14, n_photos=4, n_points=10)
    base = _bundle_with(m, []).adjust(statistics=False)
    ids = [q for q in m.point_ids if q.startswith("t")][:6]
    cases = {
        ControlItem("vertical_plane", ids[:5]): 3,                 # Eq. (33): n - 2
        ControlItem("horizontal_plane", ids[:5]): 4,               # Eq. (35): n - 1
        ControlItem("plane", ids[:5]): 2,                          # Eq. (37): n - 3
        ControlItem("vertical_line", ids[:4]): 6,                  # Eq. (39): 2 (n - 1)
        ControlItem("horizontal_line", ids[:4]): 5,                # Eq. (41)-(42): 2n - 3
        ControlItem("line", ids[:4]): 4,                           # Eq. (44)-(46) corrected: 2 (n - 2)
        ControlItem("vertical_angle", ids[:3]): 1,                 # Eq. (33) on its 3 points
        ControlItem("horizontal_angle", ids[:3]): 2,               # Eq. (35) on its 3 points
        ControlItem("sphere", ids[:6]): 6,                         # Eq. (50) for every point (+4 unknowns)
        ControlItem("circle", ids[:5]): 8,                         # Eq. (53) n + Eq. (54) n - 2 (+4 unknowns)
    }
    for item, rows in cases.items():
        b = _bundle_with(m, [item])
        params, terms, _ = b.build()
        exact_rows = sum(t.n * Layout.rows_of(t) for t in terms if t.exact)
        assert exact_rows == rows, item.kind
        assert params.n_unknowns == base.n_unknowns + (4 if item.kind in ("sphere", "circle") else 0)


def test_observed_and_exact_control_values():
    m = simulate_mission(15, n_photos=4, n_points=10)
    a, b = m.point_ids[0], m.point_ids[5]
    d = float(np.linalg.norm(m.object_points[a] - m.object_points[b]))
    r = _bundle_with(m, [ControlItem("distance", (a, b), value=d)]).adjust()
    assert abs(np.linalg.norm(r.points[a] - r.points[b]) - d) < 1e-10          # exact: a constraint
    assert f"distance({a}, {b})" in r.misclosures
    r = _bundle_with(m, [ControlItem("distance", (a, b), value=d + 0.01, sigma=0.001)]).adjust()
    kinds = {o.kind: o for o in r.statistics.observations}
    v = kinds["distance"].residuals[0, 0]
    assert abs(np.linalg.norm(r.points[a] - r.points[b]) - (d + 0.01 + v)) < 1e-10  # observed: residual


def test_partial_control_points_and_camera_ids():
    m = simulate_mission(16, n_photos=4, n_points=10)
    q = m.point_ids[2]
    x, y, z = m.object_points[q]
    items = [ControlItem("control_point", (q,), value=(None, None, z)),
             ControlItem("control_point", (m.point_ids[3],), value=tuple(m.object_points[m.point_ids[3]]),
                         sigma=(0.01, 0.01, None)),
             ControlItem("distance", ("P2", q), value=float(np.linalg.norm(m.photos["P2"].exterior[3:]
                                                                           - m.object_points[q])), name="to the mast")]
    b = _bundle_with(m, items)
    params, terms, _ = b.build()
    rows = {(t.name, t.exact): t.rows for t in terms if t.kind == "control_point"}
    assert rows[("point_coordinates", True)] in ((2,),) and rows[("point_coordinates", False)] == (0, 1)
    r = b.adjust()
    assert abs(r.points[q][2] - z) < 1e-12
    assert abs(np.linalg.norm(r.photos["P2"][3:] - r.points[q]) - items[2].value) < 1e-10
    assert r.iteration.linearization.layout.n_global == 1     # camera-point constraint: a global row
    assert r.datum.defect == 2              # rotations about the vertical of point 3 and about its line to q


def test_fits_of_shapes():
    rng = np.random.default_rng(0)
    centre, radius = np.array([1.0, -2.0, 0.5]), 0.7
    u = rng.normal(size=(9, 3))
    pts = centre + radius * u / np.linalg.norm(u, axis=1, keepdims=True)
    a, b, c, d = fit_sphere(pts)
    np.testing.assert_allclose([a, b, c, np.sqrt(a * a + b * b + c * c + d)], [*centre, radius], atol=1e-12)
    t = rng.uniform(0, 2 * np.pi, 6)
    e1, e2 = np.array([1, 0, 0.2]) / np.linalg.norm([1, 0, 0.2]), np.array([0, 1.0, 0])
    circle = centre + radius * (np.cos(t)[:, None] * e1 + np.sin(t)[:, None] * e2)
    np.testing.assert_allclose(fit_circle(circle), [*centre, radius], atol=1e-12)
    with pytest.raises(ControlError, match="plane"):
        fit_sphere(circle, "flat boulder")
    with pytest.raises(ControlError, match="line"):
        fit_circle(centre + np.outer(t, e1), "rim")


# ---------------------------------------------------------------------------- bad input


@pytest.fixture()
def tiny():
    m = simulate_mission(17, n_photos=3, n_points=10)
    return m, _bundle_with(m, [])


def test_point_on_one_photo_is_an_error(tiny):
    m, b = tiny
    b.add_photo_coordinates("P1", "lonely", (0.001, 0.001), 5e-6)
    b.add_point("lonely", (0, 0, 0)) if b.points["lonely"]["approximate"] is None else None
    with pytest.raises(BundleError, match="'lonely' is observed on only one photo"):
        b.adjust()


def test_constraint_on_unobserved_point_is_an_error(tiny):
    m, b = tiny
    b.add_point("ghost", (1.0, 2.0, 0.0))
    b.add_control(ControlItem("horizontal_plane", (m.point_ids[0], m.point_ids[1], "ghost"), name="deck"))
    with pytest.raises(BundleError, match="'ghost'.*observed on no photo|'ghost' of 'deck' is never observed"):
        b.adjust()


def test_unknown_id_in_control_is_an_error(tiny):
    m, b = tiny
    b.add_control(ControlItem("distance", (m.point_ids[0], "nowhere"), value=1.0, name="tape"))
    with pytest.raises(ControlError, match="'tape'.*'nowhere'"):
        b.adjust()


def test_non_positive_sigma_and_nan_are_errors(tiny):
    m, b = tiny
    with pytest.raises(BundleError, match="standard deviation"):
        b.add_photo_coordinates("P1", m.point_ids[0], (0.0, 0.0), 0.0)
    with pytest.raises(BundleError, match="not finite"):
        b.add_photo_coordinates("P1", m.point_ids[0], (np.nan, 0.0), 5e-6)
    with pytest.raises(BundleError, match="standard deviations"):
        b.add_point("new", (0, 0, 0), sigma=-1)
    with pytest.raises(ControlError, match="standard deviation"):
        ControlItem("distance", ("a", "b"), value=1.0, sigma=0.0)
    with pytest.raises(BundleError, match="finite"):
        b.add_photo("P9", 0.035, exterior=(0, 0, np.nan, 0, 0, 0))


def test_too_few_points_for_a_shape_and_sigma_on_a_plane(tiny):
    m, b = tiny
    with pytest.raises(ControlError, match="too few points"):
        ControlItem("sphere", m.point_ids[:4])
    with pytest.raises(ControlError, match="constraint without observational error"):
        b.add_control(ControlItem("vertical_plane", m.point_ids[:3], sigma=0.01))


def test_photo_with_too_few_points_and_unknown_photo(tiny):
    m, b = tiny
    b.add_photo("P9", 0.035, exterior=m.photos["P1"].exterior)
    b.add_observations(["P9", "P9"], m.point_ids[:2], m.xy[:2], 5e-6)
    with pytest.raises(BundleError, match="photo 'P9' observes 2 point"):
        b.adjust()
    with pytest.raises(BundleError, match="unknown photo"):
        b.add_photo_coordinates("P404", m.point_ids[0], (0, 0), 5e-6)


def test_id_of_both_a_photo_and_a_point(tiny):
    m, b = tiny
    b.add_observations(["P1", "P2"], ["P3", "P3"], m.xy[:2], 5e-6)
    with pytest.raises(BundleError, match="both a photo and an object point"):
        b.adjust()


def test_missing_approximations_without_a_pair():
    b = Bundle()
    b.add_photo("A", 0.035)
    b.add_photo("B", 0.035)
    xy = np.random.default_rng(0).normal(0, 0.005, (4, 2))
    b.add_observations(["A"] * 4 + ["B"] * 4, ["p1", "p2", "p3", "p4"] * 2, np.vstack([xy, xy + 0.001]), 5e-6)
    with pytest.raises(ValueError, match="relative orientation"):
        b.adjust()


def test_singular_datum_is_named():
    m = simulate_mission(18, n_photos=3, n_points=10)
    with pytest.raises(datum.DatumError, match="translation along X.*rotation about Z|rotation about Z"):
        _bundle_with(m, []).adjust(datum=None)


def test_weighted_approximations_fix_the_datum_and_radius_sigma():
    m = simulate_mission(19, n_photos=4, n_points=12)
    b = Bundle.from_mission(m, approximations="truth")
    for q in (m.point_ids[0], m.point_ids[3], m.point_ids[-1]):       # not on one line
        b.set_point(q, m.object_points[q], sigma=0.01)
    r = b.adjust(datum=None)
    assert r.datum.defect == 0 and r.datum_rows == 0
    approx = {o.kind: o for o in r.statistics.observations}["approximate point"]
    assert approx.residuals.shape == (3, 3)
    value, sigma = r.shape_radius("boulder r=0.4 m")
    a, b_, c, d = r.shapes["boulder r=0.4 m"]
    assert abs(value - np.sqrt(a * a + b_ * b_ + c * c + d)) < 1e-12 and 0 < sigma < 0.002
    assert "gnomon length" in r.control_residuals()
    r_circle, s_circle = r.shape_radius("crater rim")
    assert abs(r_circle - r.shapes["crater rim"][3]) < 1e-15 and s_circle > 0


# ---------------------------------------------------------------------------- rough starts and angles only


def _scene(name):
    from photolib.commands.simulate import bundle_mission
    return bundle_mission(name)


def _start(m, seed, angle=np.radians(1.0), station=0.10, point=0.05):
    rng = np.random.default_rng([seed, 1970, 5])
    return {"photos": {p: m.photos[p].exterior + rng.normal(0, [angle] * 3 + [station] * 3) for p in m.photo_ids},
            "points": {q: m.object_points[q] + rng.normal(0, point, 3) for q in m.point_ids}}


@pytest.mark.parametrize("scene", ["surface", "surface_shapes"])
def test_a_start_off_by_a_degree_and_ten_centimetres_reaches_the_solution(scene):
    """Shapes fitted to rough points could hold the adjustment in a wrong minimum (s0 = 4.12 on 'surface')."""
    m, control = _scene(scene)
    reference = Bundle.from_mission(m, control=control, approximations="truth").adjust(statistics=False)
    for seed in (0, 1):
        r = Bundle.from_mission(m, control=control, approximations=_start(m, seed)).adjust(statistics=False)
        assert r.converged and abs(r.sigma0 - reference.sigma0) < 1e-8, (seed, r.sigma0, reference.sigma0)
        P, T = (np.array([x.points[q] for q in m.point_ids]) for x in (r, reference))
        assert np.abs(similarity_fit(P, T) - T).max() < 1e-7
        assert r.approach["ran"] and sorted(r.approach["shapes"]) == sorted(r.shapes)


def test_angles_alone_fix_nothing_and_are_adjusted_from_the_papers_path():
    """Known angles (Eq. (47)-(49)) fix no similarity: inner constraints hold all seven."""
    from photolib.project.convert import to_bundle
    from photolib.commands.simulate import bundle_project
    project, m = bundle_project("surface_angles")
    b = to_bundle(project)
    b.control = [c for c in b.control if c.kind == "angle"]
    report = b.initial_values()
    left, right = report["pair"]
    base = np.linalg.norm(b.photos[left]["exterior"][3:] - b.photos[right]["exterior"][3:])
    assert abs(base - 1.0) < 1e-9                 # an angle determines nothing: the model keeps its unit base
    r = b.adjust(statistics=False)
    assert r.converged and r.datum.defect == 7 and r.datum_rows == 7
    everything = to_bundle(project)
    everything.initial_values()
    r = everything.adjust(statistics=False)
    assert r.converged and r.datum.status["scale"] == "free" and r.datum.defect == 5


def test_initial_values_fall_back_to_the_model_when_the_orientation_is_unusable(monkeypatch):
    """An absolute orientation whose parameters stay free (or are absurd) is not used: the unit-base model is."""
    from photolib.simultaneous import initial_values as start
    m, control = _scene("surface_angles")
    real = start.absolute_orientation

    def unusable(model, items, sigma=None, up=None, **options):
        result = real(model, items, sigma=sigma, up=up, **options)
        result.parameters["s"] = 1e-7                          # a collapsed scale ...
        result.status["s"] = "free"                            # ... that nothing determined
        return result
    monkeypatch.setattr(start, "absolute_orientation", unusable)
    b = Bundle.from_mission(m, control=control)
    report = b.initial_values()
    assert report["absolute_orientation"] is None and report["absolute_orientation_skipped"]
    base = np.linalg.norm(b.photos[report["pair"][0]]["exterior"][3:] - b.photos[report["pair"][1]]["exterior"][3:])
    assert abs(base - 1.0) < 1e-9                              # the relative orientation's unit base
    r = b.adjust(statistics=False)
    assert r.converged and r.datum.defect == 5


# ---------------------------------------------------------------------------- angles near 0 or pi, subset datum


def test_an_angle_near_pi_is_refused_before_solving_and_named():
    """Eq. (47) loses dF/dtheta = 2 L12 L13 sin(theta) at pi: refused with the item's name, not a datum error."""
    from photolib.simultaneous.approach import angle_band
    m = simulate_mission(25, n_photos=4, n_points=40)
    straight = ("strut_2", "strut_1", "strut_3")             # apex on the strut: the true angle is pi
    observed = ControlItem("angle", straight, value=np.pi - 1e-3, sigma=1e-4, name="straight strut")
    with pytest.raises(BundleError, match=r"straight strut.*3\.1405.*rad of pi.*line condition"):
        _bundle_with(m, [observed]).adjust(statistics=False)
    valued = ControlItem("angle", straight, value=np.pi / 2, sigma=1e-3, name="strut at right angle")
    with pytest.raises(BundleError, match=r"strut at right angle.*approximations.*3\.14.*1\.5708.*line condition"):
        _bundle_with(m, [valued]).adjust(statistics=False)
    near = ControlItem("angle", ("strut_1", "strut_3", "deck_1"), value=np.pi - 5e-3, sigma=1e-3, name="near pi")
    with pytest.raises(BundleError, match=r"near pi.*3\.13659.*within 0\.01 rad of pi.*Eq\. \(44\)-\(46\)"):
        _bundle_with(m, [near]).build()
    small = ControlItem("angle", ("strut_1", "strut_3", "deck_1"), value=5e-4, name="exact small")
    with pytest.raises(BundleError, match=r"exact small.*within 0\.001 rad of 0"):
        _bundle_with(m, [small]).build()
    assert angle_band(1e-3) == pytest.approx(1e-2) and angle_band(None) == pytest.approx(1e-3)
    strut = next(c for c in m.control if c.name == "strut angle")           # 1.91 rad: accepted
    assert _bundle_with(m, [strut]).adjust(statistics=False).converged


def _shape_bundle(m):
    items = [c for c in m.control if c.kind in ("sphere", "circle")]
    b = Bundle.from_mission(m, control=items)
    b.initial_values()
    return b, items


def test_inner_constraints_on_a_subset_converge_from_the_papers_initial_values():
    m = simulate_mission(25, n_photos=4, n_points=40)
    reference = Bundle.from_mission(m, control=[c for c in m.control if c.kind in ("sphere", "circle")],
                                    approximations="truth").adjust(statistics=False)
    for subset in ("crater rim", "boulder of unknown radius"):
        b, items = _shape_bundle(m)
        ids = next(c.points for c in items if c.name == subset)
        r = b.adjust(datum=datum.InnerConstraints(points=list(ids)), statistics=False)
        assert r.converged and len(r.history) <= 10, (subset, len(r.history))
        assert abs(r.sigma0 - reference.sigma0) < 1e-8
        rows = [h["datum_rows"] for h in r.history]
        assert rows[-1] == 6 and r.datum.defect == 6           # the observed radius fixes the scale
        # the inner constraints hold the subset's centroid where the start put it
        start = np.mean([b.points[q]["approximate"] for q in ids], axis=0)
        end = np.mean([r.points[q] for q in ids], axis=0)
        assert np.abs(end - start).max() < 0.05


def test_inner_constraint_rows_follow_the_last_decisive_analysis(monkeypatch):
    """An analysis that is not decisive does not change the number of datum rows."""
    m = simulate_mission(25, n_photos=4, n_points=40)
    items = [c for c in m.control if c.kind in ("sphere", "circle")]
    params, terms, _ = Bundle.from_mission(m, control=items, approximations="truth").build()
    strategy = datum.InnerConstraints()
    layout = Layout(params, terms)
    from photolib.leastsquares import terms as adj
    lin = adj.linearize(params, layout, adj.zero_residuals(layout.terms))
    first = strategy.rows(lin, 1)
    decisive = datum.analyse(lin).decisive
    real = datum.analyse
    loose = real(lin, strict=1.0)                # a loose tolerance: all seven look free, not decisive
    assert loose.defect == 7 and not loose.decisive
    monkeypatch.setattr(datum, "analyse", lambda lin_, **kw: real(lin_, strict=1.0))
    again = strategy.rows(lin, 2)
    assert decisive and sum(g.n_rows for g in first) == sum(g.n_rows for g in again) == 6
    assert datum.InnerConstraints().rows(lin, 1)[0].n_rows == 7       # no decisive analysis yet: as it says


def test_angle_statistics_report_each_kind():
    m = simulate_mission(25, n_photos=4, n_points=40)
    items = [c for c in m.control if c.kind in ("angle", "horizontal_angle")]
    r = _bundle_with(m, items).adjust()
    kinds = {o.kind: list(o.labels) for o in r.statistics.observations}
    assert kinds["angle"] == ["strut angle"] and kinds["horizontal_angle"] == ["marker angle"]
    from photolib.plots.bundle import KIND_COLOURS
    from photolib.model.kinds import KINDS
    assert all(k in KIND_COLOURS for k in KINDS + ("photo coordinates",))


def test_one_sphere_fit_and_one_circle_fit_for_both_systems():
    """The bundle's start values are the sequential system's checked fits, written as shape parameters."""
    rng = np.random.default_rng(5)
    centre, radius = np.array([30.0, -12.0, 4.0]), 0.6
    u = rng.normal(size=(8, 3))
    pts = centre + radius * u / np.linalg.norm(u, axis=1, keepdims=True)
    c, r = sphere_fit(pts, "boulder")
    np.testing.assert_array_equal(fit_sphere(pts, "boulder"), np.r_[c, r ** 2 - c @ c])
    t = rng.uniform(0, 2 * np.pi, 7)
    e1 = np.array([1.0, 0.0, 0.05]) / np.linalg.norm([1.0, 0.0, 0.05])
    rim = centre + 2.5 * (np.outer(np.cos(t), e1) + np.outer(np.sin(t), [0.0, 1.0, 0.0]))
    c, r, _ = circle_fit(rim, "rim")
    np.testing.assert_array_equal(fit_circle(rim, "rim"), np.r_[c, r])
    with pytest.raises(ControlError, match="boulder: 3 points are too few"):
        fit_sphere(pts[:3], "boulder")
