"""The results JSON carries each point's 3 x 3 and each photo's 6 x 6 covariance, in the file's units."""
from dataclasses import replace
import json

import numpy as np
import pytest

from photolib.api import adjust
from photolib.cli import main
from photolib.project.convert import project_to_dict
from photolib.project.files import read_project
from photolib.project.format import Units

EXAMPLE = "examples/surface.json"
UNITS = [Units("m", "mm", "deg"), Units("cm", "um", "gon")]


@pytest.fixture(scope="module", params=UNITS, ids=lambda u: f"{u.length}-{u.angle}")
def adjustment(request, tmp_path_factory):
    """(the Adjustment, the --out result dict of the command) of the example written in other units."""
    path = tmp_path_factory.mktemp("units") / "project.json"
    path.write_text(json.dumps(project_to_dict(replace(read_project(EXAMPLE), units=request.param))))
    assert main(["adjust", str(path), "--out", str(path.with_name("result.json")), "-q"]) == 0
    return adjust(read_project(path)), json.loads(path.with_name("result.json").read_text())


def test_point_covariances_in_the_file_length_unit(adjustment):
    api, written = adjustment
    units = api.project.units
    expected = api.result.point_covariances() / units.to_m ** 2
    covariance = np.array([p["covariance"] for p in written["points"]])
    assert covariance.shape == (len(written["points"]), 3, 3)
    tolerance = 1e-12 * np.abs(expected).max(axis=(1, 2))[:, None, None]
    assert np.all(np.abs(covariance - expected) <= tolerance)
    sigma = np.array([p["sigma"] for p in written["points"]])
    np.testing.assert_allclose(np.diagonal(covariance, axis1=1, axis2=2), sigma ** 2, rtol=1e-12)
    np.testing.assert_array_equal(covariance, np.swapaxes(covariance, 1, 2))


def test_photo_covariances_in_the_file_angle_and_length_units(adjustment):
    api, written = adjustment
    units = api.project.units
    scale = np.array([1 / units.to_rad] * 3 + [1 / units.to_m] * 3)       # omega phi kappa X Y Z
    expected = api.result.photo_covariances() * scale[:, None] * scale[None, :]
    covariance = np.array([p["covariance"] for p in written["photos"]], dtype=float)
    assert covariance.shape == (len(written["photos"]), 6, 6)
    tolerance = 1e-12 * np.abs(expected).max(axis=(1, 2))[:, None, None]
    assert np.all(np.abs(covariance - expected) <= tolerance)
    np.testing.assert_array_equal(covariance, np.swapaxes(covariance, 1, 2))
    names = ("omega", "phi", "kappa", "X", "Y", "Z")
    sigma = np.array([[p["sigma"][n] for n in names] for p in written["photos"]])
    np.testing.assert_allclose(np.diagonal(covariance, axis1=1, axis2=2), sigma ** 2, rtol=1e-12)


def test_the_covariances_follow_the_units():
    """The same adjustment in cm and gon: covariances scale by 100^2 and (200/pi)^2 against m and rad."""
    in_m, in_cm = (adjust(read_project_in(u)) for u in UNITS)
    a, b = (np.array([p["covariance"] for p in x.to_dict()["points"]]) for x in (in_m, in_cm))
    np.testing.assert_allclose(b, a * 100 ** 2, rtol=1e-6)
    a, b = (np.array([p["covariance"] for p in x.to_dict()["photos"]]) for x in (in_m, in_cm))
    scale = np.array([200 / 180] * 3 + [100] * 3)
    np.testing.assert_allclose(b, a * scale[:, None] * scale[None, :], rtol=1e-6, atol=1e-12 * np.abs(b).max())


def read_project_in(units):
    project = read_project(EXAMPLE)
    return replace(project, units=units)
