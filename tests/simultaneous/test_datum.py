"""The datum: the similarity matrix G, what each kind of control fixes, inner and minimal constraints."""
import numpy as np
import pytest

from photolib.leastsquares import reduction
from photolib.leastsquares import terms
from photolib.simultaneous import datum
from photolib.simultaneous.bundle import Bundle
from photolib.model.control import ControlItem
from photolib.generated import datum as similarity
from photolib.generated.collinearity import collinearity_increment
from photolib.simulation.mission import simulate_mission
from photolib.model.rotation import opk_from_matrix, rotation_opk

MISSION = simulate_mission(31, n_photos=4, n_points=15, sigma_photo=0.0)
BY_NAME = {c.name: c for c in MISSION.control}


def analysis_with(items):
    b = Bundle.from_mission(MISSION, control=items, approximations="truth", sigma=5e-6)
    return b.analyse_datum()


def free_set(a):
    return {name for name, status in a.status.items() if status == "free"}


ROTATIONS = {"rotation about X", "rotation about Y", "rotation about Z"}
TRANSLATIONS = {"translation along X", "translation along Y", "translation along Z"}
ALL = {"scale"} | ROTATIONS | TRANSLATIONS
LEVEL_FREE = {"scale", "rotation about Z"} | TRANSLATIONS


def photo_increments_under(orientation, P, centre):
    """The photos after a finite similarity, in the adjustment's unknowns (dtheta, Xc, Yc, Zc).

    The attitude R0 becomes M' = R0 R^T = R(dtheta') R0, so dtheta' = opk(R0 R^T R0^T)
    (numpy, independent of the generated code); the station moves like a point.
    """
    R = rotation_opk(*orientation[1:4])
    dtheta = [opk_from_matrix(R0 @ R.T @ R0.T) for R0 in P.rotations]
    stations = similarity.point_similarity(orientation, P.photos[:, 3:], np.zeros(3), centre)[0]
    return np.column_stack([dtheta, stations])


def test_datum_matrix_matches_a_finite_similarity():
    rng = np.random.default_rng(0)
    P = terms.Parameters(MISSION.exteriors() + rng.normal(0, 0.01, (4, 6)), MISSION.points_array()[:5],
                       np.array([[0.5, 0.2, 0.1, 0.3], [0.1, 0.2, 0.3, 0.4]]), shape_kinds=["sphere", "circle"])
    centre, size = datum.centre_and_size(P)
    G = datum.datum_matrix(P, centre, size)
    columns = np.array([1 / size] * 4 + [1.0] * 3)
    h = 1e-6
    for k in range(7):
        step = np.array([1.0, 0, 0, 0, 0, 0, 0])
        step[k] += h
        plus = {"point": similarity.point_similarity(step, P.points, np.zeros(3), centre)[0],
                "photo": photo_increments_under(step, P, centre),
                "shape": np.vstack([similarity.sphere_similarity(step, P.shapes[0], np.zeros(4), centre)[0],
                                    similarity.circle_similarity(step, P.shapes[1], np.zeros(4), centre)[0]])}
        step[k] -= 2 * h
        minus = {"point": similarity.point_similarity(step, P.points, np.zeros(3), centre)[0],
                 "photo": photo_increments_under(step, P, centre),
                 "shape": np.vstack([similarity.sphere_similarity(step, P.shapes[0], np.zeros(4), centre)[0],
                                     similarity.circle_similarity(step, P.shapes[1], np.zeros(4), centre)[0]])}
        for kind in ("point", "photo", "shape"):
            fd = (plus[kind] - minus[kind]) / (2 * h) * columns[k]
            np.testing.assert_allclose(G[kind][:, :, k], fd, atol=1e-6)


def test_collinearity_is_blind_to_every_similarity():
    """J G = 0 for photo coordinates, at any (not only the true) approximations: the defect is seven."""
    rng = np.random.default_rng(1)
    ext = MISSION.exteriors()[MISSION.photo_index] + rng.normal(0, 0.01, (MISSION.n_observations, 6))
    X = MISSION.points_array()[MISSION.point_index] + rng.normal(0, 0.05, (MISSION.n_observations, 3))
    P = terms.Parameters(ext, X, np.zeros((0, 4)))
    G = datum.datum_matrix(P)
    increments = np.column_stack([np.zeros((len(ext), 3)), ext[:, 3:]])     # the adjustment's photo unknowns
    _, J = collinearity_increment(increments, X, MISSION.xy, MISSION.interiors()[MISSION.photo_index],
                                  P.rotations.reshape(-1, 9))
    JG = J["exterior_orientation"] @ G["photo"] + J["object_point"] @ G["point"]
    assert np.abs(JG).max() < 1e-13 * np.abs(J["object_point"]).max()


@pytest.mark.parametrize("names, free", [
    ((), ALL),
    (("gnomon length",), ROTATIONS | TRANSLATIONS),                       # a distance: the scale, Eq. (2)
    (("base P1-P2",), ROTATIONS | TRANSLATIONS),                          # the base, Eq. (3)
    (("lander deck",), LEVEL_FREE),                                       # horizontal plane, Eq. (18)
    (("gnomon vertical",), LEVEL_FREE),                                   # vertical line, Eq. (20)
    (("inclined slab",), ALL),                                            # inclined plane: nothing
    (("lander strut",), ALL),                                             # inclined line: nothing
    (("strut angle",), ALL),                                              # an angle: nothing
    (("marker angle",), LEVEL_FREE),                                      # horizontal angle: levels
    (("boulder of unknown radius",), ALL),                                # a shape alone: nothing
    (("boulder r=0.4 m",), ROTATIONS | TRANSLATIONS),                     # a dimension: the scale
    (("crater rim",), ALL),
    (("gnomon vertical", "gnomon length"), {"rotation about Z"} | TRANSLATIONS),
])
def test_what_each_kind_of_control_fixes(names, free):
    a = analysis_with([BY_NAME[n] for n in names])
    assert free_set(a) == free
    assert a.defect == len(free)
    assert all(s == "fixed" for n, s in a.status.items() if n not in free)


def test_one_vertical_plane_fixes_one_rotation():
    """Eq. (33): the plane stays vertical under rotations about its (horizontal) normal: defect 6."""
    a = analysis_with([BY_NAME["rock face"]])
    assert a.defect == 6
    assert {"scale", "rotation about Z"} | TRANSLATIONS <= free_set(a)
    assert a.status["rotation about X"].startswith("partly") and a.status["rotation about Y"].startswith("partly")
    pts = np.array([MISSION.object_points[p] for p in BY_NAME["rock face"].points])
    normal = np.cross(pts[1] - pts[0], pts[2] - pts[0])
    normal /= np.linalg.norm(normal)
    about_normal = np.r_[0.0, normal, 0.0, 0.0, 0.0]
    assert abs(np.linalg.norm(a.free_basis.T @ about_normal) - 1) < 1e-9
    assert any(w.startswith("rotation about the axis (") for w in a.free)


def test_one_horizontal_line_fixes_one_rotation():
    a = analysis_with([BY_NAME["antenna boom"]])
    assert a.defect == 6 and a.status["scale"] == "free" and a.status["rotation about Z"] == "free"


def test_control_points_fix_translations_then_everything():
    q = MISSION.point_ids
    one = [ControlItem("control_point", (q[0],), value=tuple(MISSION.object_points[q[0]]))]
    a = analysis_with(one)
    assert a.defect == 4 and not free_set(a) & TRANSLATIONS
    held = MISSION.object_points[q[0]]
    assert "scale about the point ({:.3f}, {:.3f}, {:.3f})".format(*held) in a.free
    for axis in "XYZ":                        # rotations about axes through the held point
        words = next(w for w in a.free if w.startswith(f"rotation about {axis} through"))
        p = np.array([float(v) for v in words.split("(")[1].rstrip(")").split(",")])
        across = [k for k in range(3) if k != "XYZ".index(axis)]
        np.testing.assert_allclose(p[across], held[across], atol=1e-3)
    three = [ControlItem("control_point", (p,), value=tuple(MISSION.object_points[p])) for p in (q[0], q[7], q[20])]
    assert analysis_with(three).defect == 0
    r = Bundle.from_mission(MISSION, control=three, approximations="truth", sigma=5e-6).adjust(datum=None)
    assert r.datum_rows == 0


# ---------------------------------------------------------------------------- fixing the datum


@pytest.fixture(scope="module")
def noisy():
    m = simulate_mission(32, n_photos=4, n_points=15)
    return m, Bundle.from_mission(m, approximations="truth")


def test_inner_and_minimal_constraints_give_the_same_shape(noisy):
    m, b = noisy
    inner = b.adjust()
    holds = [datum.hold_point(m.point_ids[0]), datum.hold_point(m.point_ids[9], "X")]
    minimal = b.adjust(datum=holds)
    assert minimal.datum_method == "minimal constraints" and minimal.surplus_constraints == 0
    assert abs(inner.sigma0 - minimal.sigma0) < 1e-9 and inner.redundancy == minimal.redundancy
    for a, c in ((m.point_ids[1], m.point_ids[30]), ("P1", m.point_ids[5])):
        d1, s1 = inner.distance(a, c)
        d2, s2 = minimal.distance(a, c)
        assert abs(d1 - d2) < 1e-9 and abs(s1 - s2) < 1e-9 * s1          # estimable: datum-invariant
    np.testing.assert_allclose(minimal.points[m.point_ids[0]], b.points[m.point_ids[0]]["approximate"], atol=1e-12)
    # inner constraints on all points: the smallest trace of the point covariances of any datum
    assert np.trace(inner.point_covariances().sum(axis=0)) < np.trace(minimal.point_covariances().sum(axis=0))


def test_inner_constraints_hold_for_the_corrections(noisy):
    m, b = noisy
    r = b.adjust()
    rows = r.iteration.global_rows[0]
    unknown, coeff = rows.blocks[0]
    dz = r.iteration.solution.correction(unknown)
    assert np.abs(np.einsum("nds,ns->d", coeff, dz)).max() < 1e-12
    assert rows.n_rows == r.datum.defect == 4


def test_inner_constraints_on_selected_points(noisy):
    m, b = noisy
    chosen = list(m.point_ids[:6])
    r = b.adjust(datum=datum.InnerConstraints(points=chosen))
    unknown, _ = r.iteration.global_rows[0].blocks[0]
    assert sorted(unknown.index) == list(range(6))
    with pytest.raises(datum.DatumError, match="select at least three points"):
        b.adjust(datum=datum.InnerConstraints(points=chosen[:1]))


def test_photo_and_base_as_minimal_constraints():
    m = simulate_mission(33, n_photos=4, n_points=15)
    b = Bundle.from_mission(m, control=False, approximations="truth")
    r = b.adjust(datum=[datum.hold_photo("P1"), datum.hold_distance("P1", "P2")])
    np.testing.assert_allclose(r.photos["P1"], m.photos["P1"].exterior, atol=1e-12)
    base = np.linalg.norm(r.photos["P2"][3:] - r.photos["P1"][3:])
    assert abs(base - np.linalg.norm(m.photos["P2"].exterior[3:] - m.photos["P1"].exterior[3:])) < 1e-12


def test_minimal_constraints_that_leave_a_defect_are_named(noisy):
    m, b = noisy
    with pytest.raises(datum.DatumError, match="leave the datum free: rotation about Z through"):
        b.adjust(datum=[datum.hold_point(m.point_ids[0])])
    with pytest.raises(datum.DatumError, match="scale"):
        Bundle.from_mission(m, control=False, approximations="truth").adjust(datum=[datum.hold_photo("P1")])


def test_no_datum_with_a_defect_is_named(noisy):
    m, b = noisy
    with pytest.raises(datum.DatumError, match="rotation about Z.*translation along X"):
        b.adjust(datum=None)


# ---------------------------------------------------------------------------- minimal constraints checked before solving


@pytest.fixture(scope="module")
def surface():
    """Six stations along a traverse; P1 -> P6 runs about 14 m along X (7.5 mrad off it)."""
    m = simulate_mission(0, n_photos=6, n_points=60)
    return m, [c for c in m.control if c.kind not in ("sphere", "circle")]


def _rough(m, seed=3, angle=6e-3, station=3e-2, point=1.5e-2):
    rng = np.random.default_rng(seed)
    return {"photos": {p: m.photos[p].exterior + rng.normal(0, [angle] * 3 + [station] * 3) for p in m.photo_ids},
            "points": {q: m.object_points[q] + rng.normal(0, point, 3) for q in m.point_ids}}


def _count_solves(monkeypatch):
    calls = []
    original = reduction.ReducedSolution.__init__

    def counting(self, *args, **kwargs):
        calls.append(1)
        original(self, *args, **kwargs)
    monkeypatch.setattr(reduction.ReducedSolution, "__init__", counting)
    return calls


def test_holds_that_leave_a_rotation_free_are_refused_before_solving(surface, monkeypatch):
    """P1 X, Y, Z and P6 X with P1 -> P6 along X: the rotation about Z through P1 is (nearly) free."""
    m, control = surface
    approx = {"photos": {p: m.photos[p].exterior.copy() for p in m.photo_ids}, "points": dict(m.object_points)}
    approx["photos"]["P6"][4] = approx["photos"]["P1"][4]               # P1 -> P6 exactly along X
    holds = [datum.hold_point("P1"), datum.hold_point("P6", "X")]
    calls = _count_solves(monkeypatch)
    for a in (approx, "truth"):                                         # exactly, and 7.5 mrad off the X axis
        b = Bundle.from_mission(m, control=control, approximations=a)
        with pytest.raises(datum.DatumError, match="leave the datum free: rotation about Z through"):
            b.adjust(datum=holds)
    assert not calls                                                    # found by the datum check, no solve


def test_holds_checked_after_a_rough_start(surface):
    m, control = surface
    approx = _rough(m)
    approx["photos"]["P6"][4] = approx["photos"]["P1"][4]
    b = Bundle.from_mission(m, control=control, approximations=approx)
    with pytest.raises(datum.DatumError, match="rotation about Z through"):
        b.adjust(datum=[datum.hold_point("P1"), datum.hold_point("P6", "X")])
    good = b.adjust(datum=[datum.hold_point("P1"), datum.hold_point("P6", "Y")])
    inner = b.adjust()
    assert good.converged and abs(good.sigma0 - inner.sigma0) < 1e-9 and good.redundancy == inner.redundancy
    np.testing.assert_allclose(good.points[m.point_ids[0]] - good.points[m.point_ids[-1]],
                               inner.points[m.point_ids[0]] - inner.points[m.point_ids[-1]], atol=5e-2)
    assert abs(good.photos["P6"][4] - approx["photos"]["P6"][4]) < 1e-12
