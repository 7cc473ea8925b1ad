"""The result file written from columns (photolib.project.json_rows) is the text the per-row writer wrote.

The reference is the writer as it was before the columns: a dict per point
and per photo coordinate, each encoded by json.dumps (copied here from
photolib.report.bundle and photolib.project.files), run on the same result.
"""
import glob
import json
import math
from pathlib import Path

import numpy as np
import pytest

from photolib.project.adjustment import adjust_project
from photolib.project.files import format_json, format_json_chunks, read_project
from photolib.project.json_rows import JsonTable
from photolib.project.outputs import plan_outputs, write_planned
from photolib.report.bundle import bundle_report, bundle_result_dict, bundle_result_sections, real_components
from photolib.report.document import Display, format_value, format_values

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
PROJECTS = [p for p in sorted(glob.glob(str(EXAMPLES / "*.json")))
            if json.loads(Path(p).read_text()).get("format") == "photolib-project"]


def old_points(result, show):
    point_cov = result.point_covariances()
    rows = []
    for j, (pid, X) in enumerate(result.points.items()):
        s = np.sqrt(np.clip(np.diagonal(point_cov[j]), 0.0, None))
        rows.append({"id": pid, "X": show.length(X[0]), "Y": show.length(X[1]), "Z": show.length(X[2]),
                     "sigma": [show.length(v) for v in s]})
    return rows


def old_photo_rows(project, result, show):
    photo_rows = []
    index = {(o.point, o.photo): o for o in project.photo_coordinates}
    for o in result.statistics.observations:
        if o.kind != "photo coordinates":
            continue
        for i, label in enumerate(o.labels):
            point, photo = label.split(" on ", 1)
            source = index.get((point, photo))
            row = {"photo": photo, "point": point}
            for c, component in enumerate(o.components):
                row[f"v{component}"] = show.photo(o.residuals[i, c])
            row["redundancy_number"] = [float(v) for v in o.redundancy_numbers[i]]
            row["w"] = [float(v) for v in o.w[i]]
            row["mdb"] = [show.photo(v) if np.isfinite(v) else None for v in o.mdb[i]]
            if source is not None:
                row["index"] = source.index
            photo_rows.append(row)
    return photo_rows


def old_format_json(data):
    def one(value):
        return json.dumps(value, allow_nan=False, ensure_ascii=False)

    lines = []
    for key, value in data.items():
        if isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            body = ",\n".join(f"  {one(v)}" for v in value)
            lines.append(f" {one(key)}: [\n{body}\n ]")
        else:
            lines.append(f" {one(key)}: {one(value)}")
    return "{\n" + ",\n".join(lines) + "\n}\n"


@pytest.fixture(scope="module", params=PROJECTS, ids=lambda p: Path(p).name)
def adjusted(request):
    project = read_project(request.param)
    result, _ = adjust_project(project)
    return project, result


def test_the_result_file_is_the_text_of_the_per_row_writer(adjusted):
    """The same text as json.dumps of each row, and the rows the per-row writer made (keys in order, values)."""
    project, result = adjusted
    show = Display(project.units)
    plain = bundle_result_dict(project, result)
    text = format_json(bundle_result_sections(project, result))
    assert text == old_format_json(plain)
    assert json.loads(text) == plain
    for section, old in (("points", old_points(result, show)),
                         ("photo_coordinates", old_photo_rows(project, result, show))):
        assert len(plain[section]) == len(old) > 0
        for new_row, old_row in zip(plain[section], old):
            assert list(new_row)[:len(old_row)] == list(old_row)
            assert {key: new_row[key] for key in old_row} == old_row
    assert len(plain["photo_coordinates"]) == len(project.photo_coordinates)


def test_the_points_table_of_the_report_is_the_per_value_format(adjusted):
    project, result = adjusted
    show = Display(project.units)
    markdown = bundle_report(project, result).to_markdown()
    covariances = result.point_covariances()
    for j, (pid, X) in enumerate(result.points.items()):
        s = np.sqrt(np.clip(np.diagonal(covariances[j]), 0.0, None))
        cells = [pid] + [format_value(show.length(v)) for v in X] + [format_value(show.length(v), 2) for v in s]
        assert "| " + " | ".join(cells) + " |" in markdown


def test_json_table_lines_are_json_dumps_of_the_rows():
    ids = ["P1", "ünïcode", 'quote " and \\ back', "50%", "tab\there"]
    values = np.array([0.1, -0.0, 1e300, 5e-324, math.pi])
    pairs = np.array([[1.0, np.inf], [np.nan, 2.0], [3.0, 4.0], [-np.inf, 5.5], [1e-7, 0.0]])
    table = JsonTable([("id", ids, "value"), ("v %s", values, "number"), ("mdb", pairs, "number_or_null"),
                       ("index", [3, None, 7, None, 0], "optional")])
    rows = table.dicts()
    assert [json.loads(line) for line in table.lines()] == rows
    assert table.lines() == [json.dumps(row, allow_nan=False, ensure_ascii=False) for row in rows]
    assert rows[1] == {"id": "ünïcode", "v %s": -0.0, "mdb": [None, 2.0]}
    assert format_json({"rows": table}) == format_json({"rows": rows})
    for block in (1, 2, 5, 10):                                   # --out is written block by block
        assert "".join(format_json_chunks({"a": 1, "rows": table, "b": [{"c": 2}]}, rows=block)) == \
            format_json({"a": 1, "rows": rows, "b": [{"c": 2}]})
    assert format_json({"rows": JsonTable([("id", [], "value")])}) == format_json({"rows": []})
    with pytest.raises(ValueError, match="not JSON compliant"):
        JsonTable([("x", np.array([1.0, np.nan]), "number")]).lines()


def test_a_result_written_in_pieces_is_the_whole_text(tmp_path):
    plan = plan_outputs({"--out": tmp_path / "result.json", "--report": tmp_path / "report.md"})
    write_planned(plan, {"--out": ["{", "\"ü\": ", "1}"], "--report": "text"})
    assert (tmp_path / "result.json").read_text(encoding="utf-8") == '{"ü": 1}'
    assert (tmp_path / "report.md").read_text() == "text"


def test_format_values_is_format_value_of_each():
    values = [0.0, -0.0, 1.0, 10.0, 1000.0, 1e-4, 9.9999e-5, 1e7, 9999999.4, 0.99999999, 123.456789, -2.5e-12,
              np.nan, np.inf, -np.inf, 1e-300, 3.0000000000000004, 1e3 * (1 - 1e-16), 0.001, 1e6]
    for digits in (6, 2):
        assert format_values(np.array(values), digits) == [format_value(v, digits) for v in values]
