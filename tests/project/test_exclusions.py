"""`"use": false` and `"check": true`: an excluded entry is as if deleted, a check distance is not adjusted."""
import copy
import json
from pathlib import Path

import numpy as np
import pytest

from photolib.api import adjust
from photolib.project.checks import ProjectError
from photolib.project.validate import validate_project
from photolib.report.review import check_distances, project_report, project_result

SURFACE = json.loads((Path(__file__).resolve().parent.parent.parent / "examples" / "surface.json").read_text())


def project(edit):
    data = copy.deepcopy(SURFACE)
    edit(data)
    return validate_project(data)


def control_index(name):
    return next(i for i, c in enumerate(SURFACE["control"]) if c.get("name") == name)


def points_of(adjustment):
    return dict(zip(adjustment.points["id"], adjustment.points["xyz"]))


def assert_same_points(a, b):
    pa, pb = points_of(a), points_of(b)
    assert pa.keys() == pb.keys()
    assert max(np.max(np.abs(pa[k] - pb[k])) for k in pa) < 1e-9


def test_an_unused_photo_coordinate_is_as_if_deleted():
    unused = adjust(project(lambda d: d["photo_coordinates"][5].update(use=False)))
    deleted = adjust(project(lambda d: d["photo_coordinates"].pop(5)))
    assert_same_points(unused, deleted)
    assert [e.what for e in unused.project.excluded] == ["photo coordinate"]
    assert "photo_coordinates[5]" in unused.project.excluded[0].where      # the file's own index


def test_an_unused_control_item_is_as_if_deleted_and_the_report_lists_it():
    k = control_index("lander deck")
    unused = adjust(project(lambda d: d["control"][k].update(use=False)))
    deleted = adjust(project(lambda d: d["control"].pop(k)))
    assert_same_points(unused, deleted)
    text = unused.report().to_markdown()
    assert "## Excluded (\"use\": false)" in text and f"control[{k}] (name 'lander deck'" in text
    assert project_result(unused.project, unused.result)["excluded"][0]["what"] == "control item"


def test_an_unused_photo_takes_its_photo_coordinates_along():
    def edit(d):
        d["photos"][1]["use"] = False
        d["control"][control_index("base P1-P2")]["use"] = False     # it names P2: excluded with it
    p = project(edit)
    assert "P2" not in [q.id for q in p.photos]
    assert all(o.photo != "P2" for o in p.photo_coordinates)
    assert any("on the excluded photos" in e.what for e in p.excluded)


def test_a_check_distance_is_not_adjusted_and_its_difference_is_reported():
    k = control_index("gnomon length")
    checked = adjust(project(lambda d: d["control"][k].update(check=True)))
    deleted = adjust(project(lambda d: d["control"].pop(k)))
    assert_same_points(checked, deleted)
    [row] = check_distances(checked.project, checked.result)
    a, b = (points_of(checked)[p] for p in SURFACE["control"][k]["points"])
    assert row["adjusted"] == pytest.approx(np.linalg.norm(a - b), abs=1e-12)
    assert row["difference"] == pytest.approx(row["adjusted"] - SURFACE["control"][k]["value"], abs=1e-15)
    assert row["sigma"] > 0 and abs(row["ratio"]) < 4
    assert "## Check distances (not adjusted)" in project_report(checked.project, checked.result).to_markdown()


@pytest.mark.parametrize("edit, message", [
    (lambda d: d["photos"][0].update(use="no"), "photos[0] (id 'P1'): field 'use' must be true or false"),
    (lambda d: d["control"][0].update(check=True), "'check': true applies to distances only"),
    (lambda d: d["photo_coordinates"][0].update(use=1), "field 'use' must be true or false, got a number"),
    (lambda d: d["photos"][5].update(use=False), "once the entries with \"use\": false are left out"),
])
def test_bad_flags_and_what_an_exclusion_breaks_are_named(edit, message):
    with pytest.raises(ProjectError, match=None) as error:
        project(edit)
    assert message in str(error.value)


def test_an_excluded_photo_named_by_the_control_or_the_datum_is_an_error():
    def edit(d):
        d["photos"][0]["use"] = False
        d["options"] = {"datum": {"hold": [{"photo": "P1", "parameters": ["X", "Y", "Z"]}]}}
        d["control"].append({"type": "distance", "points": ["P1", "P2"], "value": 3.0, "name": "base"})
    with pytest.raises(ProjectError) as error:
        project(edit)
    text = str(error.value)
    assert "names photo 'P1', which is excluded" in text and "options.datum: holds photo 'P1'" in text
