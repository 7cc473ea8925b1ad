"""Self-calibration in the bundle (photolib.simultaneous.calibration): one Brown camera shared by all photos.

Noise-free recovery of f, x0, y0, k1, k2, k3, p1, p2 from a convergent network with roll diversity;
the variance test over seeds; correlations that rise when the views are made parallel; bad input.
"""
import numpy as np
import pytest

from photolib.leastsquares.errors import SingularSystemError
from photolib.simulation.calibration import TRUE_CAMERA, calibration_network
from photolib.simultaneous.bundle import Bundle
from photolib.simultaneous.bundle_terms import BundleError
from photolib.simultaneous.calibration import DETERMINABLE, PARAMETERS, RHO_WARNING

WEAK = ("f", "x0", "y0")


def _rho_f_heights(result):
    return max(abs(e["rho"]) for e in result.calibration["exterior_correlations"]
               if e["parameter"] == "f" and e["exterior"] == "Zc")


def test_noise_free_recovery_of_every_brown_parameter():
    bundle, truth = calibration_network(seed=1, sigma=0.0)
    start = bundle.cameras["C1"].values.copy()
    assert start[0] != TRUE_CAMERA[0] and not np.any(start[3:])       # f 1 % off, no distortion at the start
    result = bundle.adjust()
    estimate = result.camera_values["C1"]
    relative = np.abs(estimate - TRUE_CAMERA) / np.abs(TRUE_CAMERA)
    assert relative.max() < 1e-8, dict(zip(PARAMETERS, relative))
    assert np.abs(result.photo_residuals).max() < 1e-12                       # metres of the photo
    ids = list(truth["points"])                 # the datum is free: the shape of the network, up to a scale
    X, T = np.array([result.points[q] for q in ids]), np.array([truth["points"][q] for q in ids])
    ratio = np.linalg.norm(X[1:] - X[0], axis=1) / np.linalg.norm(T[1:] - T[0], axis=1)
    assert np.ptp(ratio) / ratio.mean() < 1e-9
    report = result.calibration
    assert set(report["cameras"]["C1"]) == set(PARAMETERS)
    assert [tuple(p) for p in report["parameters"]] == [("C1", p) for p in PARAMETERS]


def test_sigma0_over_seeds_and_sigmas_against_the_scatter():
    s0, errors, sigmas = [], [], []
    for seed in range(6):
        bundle, _ = calibration_network(seed=10 + seed, sigma=5e-6)
        result = bundle.adjust()
        assert result.statistics.variance.passed, result.statistics.variance
        s0.append(result.sigma0)
        entry = result.calibration["cameras"]["C1"]
        errors.append([(entry[p]["value"] - TRUE_CAMERA[i]) for i, p in enumerate(PARAMETERS)])
        sigmas.append([entry[p]["sigma"] for p in PARAMETERS])
    assert 0.9 < np.mean(np.square(s0)) < 1.1, s0
    z = np.array(errors) / np.array(sigmas)          # estimate - truth in units of the a priori sigma
    assert np.sqrt(np.mean(z ** 2)) < 2.0, z


def test_correlations_rise_when_the_views_are_parallel():
    strong, _ = calibration_network(seed=2, sigma=5e-6, free=WEAK, start=TRUE_CAMERA)
    strong = strong.adjust()
    rho_strong = _rho_f_heights(strong)
    values = [rho_strong]
    for tilt in (0.3, 0.03):
        weak, _ = calibration_network(seed=2, sigma=5e-6, geometry="parallel", relief=2.0, n_points=150,
                                      free=WEAK, start=TRUE_CAMERA, tilt=tilt)
        values.append(_rho_f_heights(weak.adjust(max_iterations=60)))
    assert values[0] < 0.95 < values[1] < values[2], values
    assert not any("not determinable" in w for w in strong.calibration["warnings"])
    weakest = weak.adjust(max_iterations=60).calibration
    assert weakest["cameras"]["C1"]["f"]["determinability"] < DETERMINABLE
    assert any(w.startswith("camera 'C1': f is not determinable") for w in weakest["warnings"])
    assert any(f"|rho| > {RHO_WARNING}" in w and "Zc of photo" in w for w in weakest["warnings"])


def test_exactly_parallel_views_name_f_as_not_determinable():
    bundle, _ = calibration_network(seed=2, sigma=0.0, geometry="parallel", relief=2.0, n_points=150,
                                    free=WEAK, start=TRUE_CAMERA)
    with pytest.raises(SingularSystemError, match="not determinable: f of camera 'C1'.*Zc of the photos"):
        bundle.adjust(max_iterations=40)


def test_a_priori_sigma_is_an_observation_of_the_parameter():
    """f observed with sigma_o: the estimate is the weighted mean of the free estimate and the observation,
    its variance 1 / (1/sigma_free^2 + 1/sigma_o^2) (the observation is independent of the photos)."""
    free_bundle, _ = calibration_network(seed=3, sigma=5e-6)
    free_f = free_bundle.adjust().calibration["cameras"]["C1"]["f"]
    s_free, sigma_o = free_f["sigma"], 2e-6
    observed = TRUE_CAMERA[0] + 4e-6
    bundle, _ = calibration_network(seed=3, sigma=5e-6, free=PARAMETERS[1:])
    bundle.cameras["C1"].sigma = {"f": sigma_o}
    bundle.cameras["C1"].values[0] = observed
    f = bundle.adjust().calibration["cameras"]["C1"]["f"]
    assert f["state"] == "observed"
    assert f["sigma"] == pytest.approx((s_free ** -2 + sigma_o ** -2) ** -0.5, rel=1e-3)
    mean = (free_f["value"] / s_free ** 2 + observed / sigma_o ** 2) / (s_free ** -2 + sigma_o ** -2)
    assert abs(f["value"] - mean) < 0.01 * f["sigma"]


def test_held_parameters_stay_at_their_values():
    bundle, _ = calibration_network(seed=4, sigma=5e-6, free=("f",), start=TRUE_CAMERA)
    result = bundle.adjust()
    np.testing.assert_array_equal(result.camera_values["C1"][1:], TRUE_CAMERA[1:])
    assert result.calibration["cameras"]["C1"]["k1"]["state"] == "known"


def test_a_free_parameter_with_no_photo_names_the_camera():
    bundle, _ = calibration_network(seed=1, sigma=0.0)
    bundle.add_camera("spare", 0.05, free=("f", "k1"))
    with pytest.raises(BundleError, match="camera 'spare': parameter\\(s\\) f, k1 are to be estimated, but no photo"):
        bundle.adjust()


def test_free_distortion_seen_by_too_few_points_names_the_camera():
    b = Bundle()
    b.add_camera("C7", 0.035, free=PARAMETERS)
    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, (6, 3)) + [0, 0, -10]
    for k in range(3):
        b.add_photo(f"P{k}", camera="C7", exterior=[0, 0, 0, 0.3 * k, 0, 0])
    for q, x in enumerate(X):
        b.add_point(q, x)
        for k in range(3):
            b.add_photo_coordinates(f"P{k}", q, (0.035 * (x[0] - 0.3 * k) / 10, 0.035 * x[1] / 10), 5e-6)
    with pytest.raises(BundleError, match="camera 'C7': 6 object point\\(s\\) are seen through it, too few .* at "
                                          "least 11"):
        b.adjust()


@pytest.mark.parametrize("kwargs, message", [
    ({"free": ("g",)}, "camera 'C': unknown camera parameter 'g'"),
    ({"distortion": {"k4": 1.0}}, "camera 'C': unknown distortion parameter"),
    ({"free": ("f",), "sigma": {"f": 1e-6}}, "both free and with an a priori sigma"),
    ({"sigma": {"k1": -1.0}}, "a priori sigma of 'k1' must be positive"),
])
def test_bad_camera_input_names_the_camera(kwargs, message):
    with pytest.raises(BundleError, match=message):
        Bundle().add_camera("C", 0.035, **kwargs)


def test_unknown_camera_of_a_photo():
    b = Bundle()
    with pytest.raises(BundleError, match="photo 'P1': unknown camera 'C9'"):
        b.add_photo("P1", camera="C9")


def test_reduced_solution_with_cameras_is_the_dense_bordered_solution():
    """The cameras as global blocks of the reduction (two slots after the photos, padding held by a unit diagonal)
    give the corrections and cofactors of the whole bordered system solved at once."""
    from photolib.leastsquares.layout import Layout
    from photolib.leastsquares.reduction import DenseSolution, ReducedSolution
    from photolib.leastsquares.terms import Unknown, linearize, zero_residuals
    from photolib.simultaneous.datum import InnerConstraints

    bundle, _ = calibration_network(seed=5, sigma=5e-6, n_points=60)
    params, terms, _ = bundle.build()
    layout = Layout(params, terms)
    lin = linearize(params, layout, zero_residuals(layout.terms))
    rows = InnerConstraints().rows(lin, 1)
    reduced, dense = ReducedSolution(lin, rows), DenseSolution(lin, rows)
    for a, b in zip(reduced.corrections(), dense.corrections()):
        np.testing.assert_allclose(a, b, rtol=1e-6, atol=1e-9 * np.abs(b).max(initial=1e-300))
    camera = layout.ref(Unknown("camera", [0]))
    photo = layout.ref(Unknown("photo", [2]))
    point = layout.ref(Unknown("point", [7]))
    for r, c in ((camera, camera), (camera, photo), (point, camera)):
        np.testing.assert_allclose(reduced.cofactor(r, c), dense.cofactor(r, c), rtol=1e-6,
                                   atol=1e-7 * np.abs(dense.cofactor(r, c)).max())


def test_self_calibration_from_no_approximations():
    """The paper's path to the approximations (relative orientation, resection, intersection) with the camera's
    start values, then self-calibration: noise-free, the true camera."""
    bundle, _ = calibration_network(seed=1, sigma=0.0)
    for photo in bundle.photos.values():
        photo["exterior"] = None
    for point in bundle.points.values():
        point["approximate"] = None
    result = bundle.adjust()
    np.testing.assert_allclose(result.camera_values["C1"], TRUE_CAMERA, rtol=1e-7)
    assert "camera 'C1'" in result.summary()
