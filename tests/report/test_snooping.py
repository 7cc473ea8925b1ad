"""Iterative data snooping: the planted blunder of surface_blunder is the one observation removed."""
from pathlib import Path

import numpy as np
import pytest

from photolib.project.files import read_project
from photolib.report.document import Display, Report
from photolib.report.snooping import largest_w_critical, snoop, snooping_dict, snooping_section

EXAMPLES = Path(__file__).resolve().parent.parent.parent / "examples"


def test_the_planted_blunder_is_the_only_removal():
    project = read_project(EXAMPLES / "surface_blunder.json")
    snooping = snoop(project)
    assert [(r.label, r.component) for r in snooping.removals] == [("rock_1 on P4", "x")]
    assert abs(snooping.removals[0].w) > 15 > snooping.removals[0].critical
    assert len(snooping.project.photo_coordinates) == len(project.photo_coordinates) - 1
    clean = read_project(EXAMPLES / "surface.json")
    assert len(clean.photo_coordinates) == len(snooping.project.photo_coordinates) + 1
    # the blunder is gone: what is left agrees with the clean project's largest |w|
    left = max(float(np.nanmax(np.abs(o.w))) for o in snooping.result.statistics.observations)
    assert left < snooping.critical


@pytest.mark.parametrize("example", ["surface.json", "surface_held.json", "surface_control_points.json"])
def test_clean_examples_lose_nothing(example):
    snooping = snoop(read_project(EXAMPLES / example))
    assert snooping.removals == []
    assert snooping.tested > 1000


def test_the_critical_value_of_the_largest_of_n_tests():
    """Sidak: one test is the two-sided 5 % point; n tests at family-wise 5 % are each at 1-(0.95)^(1/n)."""
    assert largest_w_critical(1) == pytest.approx(1.959964, abs=1e-5)
    assert largest_w_critical(1000) == pytest.approx(4.04966, abs=1e-4)
    assert largest_w_critical(1000) < largest_w_critical(10_000)
    assert largest_w_critical(0) == float("inf")


def test_the_report_and_result_file_list_each_removal():
    project = read_project(EXAMPLES / "surface_blunder.json")
    snooping = snoop(project)
    show = Display(project.units)
    report = Report("r")
    snooping_section(report, snooping, show)
    text = report.to_markdown()
    assert "rock_1 on P4" in text and "-17.88" in text and f"{snooping.critical:.2f}" in text
    removed = snooping_dict(snooping, show)["removed"]
    assert removed[0]["observation"] == "rock_1 on P4" and removed[0]["mdb"] > 0
