"""`python -m photolib catalogue [--json]`: the catalogue as a table and as JSON."""
import importlib
import json

import pytest

from photolib import conditions as catalogue
from photolib import conditions
from photolib.symbolic import CATALOGUE, KINDS

# Where the printed paper is wrong or incomplete (read from the paper):
# Eq. (5) sign of element (3, 1); Eq. (37) element (X_i - Y_1); Eq. (45) loses
# rank for a line parallel to the YZ-plane; Eq. (52) dimension (6, 1) of G0;
# Eq. (54) element (X_3 - Y_0) and written for points 1, 2, 3 only.
DEPARTURES = {
    "vertical_plane_trace": "mu sin", "general_plane": "X_i - Y_1", "general_line": "YZ-plane",
    "sphere": "(6,1)", "circle_plane": "X_3 - Y_0",
}
# Equations of the paper that carry a condition: sequential (1)-(25), simultaneous (26)-(54).
PAPER_EQUATIONS = set(range(1, 55))


def equation_numbers(eq):
    """'27-29' -> {27, 28, 29}; '50,52' -> {50, 52}."""
    numbers = set()
    for part in eq.split(","):
        first, _, last = part.strip().partition("-")
        numbers.update(range(int(first), int(last or first) + 1))
    return numbers


@pytest.fixture(scope="module")
def table(run_python):
    result = run_python("-m", "photolib", "catalogue")
    assert result.returncode == 0, result.stderr
    return result.stdout


@pytest.fixture(scope="module")
def listing(run_python):
    result = run_python("-m", "photolib", "catalogue", "--json")
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)


def test_table_names_every_entry(table):
    lines = table.splitlines()
    for condition in CATALOGUE:
        row = [line for line in lines if f"  {condition.name}  " in line]
        assert row, f"{condition.name} missing from the table"
        assert row[0].startswith(condition.eq), row[0]


def test_table_lists_the_departures(table):
    notes = table.split("* the code departs from the printed paper:")[1]
    for name in DEPARTURES:
        assert f") {name}: " in notes


def test_json_is_one_object_per_entry_in_order(listing):
    assert [e["name"] for e in listing] == [c.name for c in CATALOGUE]
    assert listing == json.loads(json.dumps(catalogue.entries()))


def test_json_keys(listing):
    for e in listing:
        assert {"eq", "name", "kind", "blocks", "generated", "note"} <= set(e), e["name"]
        assert e["kind"] in KINDS
        assert e["eq"] and e["generated"].startswith("photolib.generated.")
        assert e["blocks"] and all({"name", "role", "size"} <= set(b) for b in e["blocks"])


def test_json_blocks_match_the_symbolic_model(listing):
    for e, condition in zip(listing, CATALOGUE):
        assert [(b["name"], b["role"], b["size"]) for b in e["blocks"]] == \
            [(b.name, b.role, b.size) for b in condition.blocks]
        assert e["eq"] == condition.eq and e["kind"] == condition.kind


def test_every_equation_of_the_paper_is_listed(listing):
    covered = set().union(*(equation_numbers(e["eq"]) for e in listing))
    assert PAPER_EQUATIONS - covered == set()
    simultaneous = set().union(*(equation_numbers(e["eq"]) for e in listing if e["kind"] != "sequential"))
    assert set(range(26, 55)) <= simultaneous
    sequential = set().union(*(equation_numbers(e["eq"]) for e in listing if e["kind"] == "sequential"))
    for block in ([1], range(2, 5), range(5, 13), range(13, 15), range(15, 18), range(18, 20),
                  range(20, 22), [22], range(23, 26)):
        assert set(block) <= sequential, sorted(block)


def test_equation_parser():
    assert equation_numbers("27-29") == {27, 28, 29}
    assert equation_numbers("50,52") == {50, 52}
    assert equation_numbers("1") == {1}


def test_every_generated_path_imports_and_is_callable(listing):
    for e in listing:
        module_name, _, function_name = e["generated"].rpartition(".")
        function = getattr(importlib.import_module(module_name), function_name)
        assert callable(function)
        assert function is conditions.function(e["name"])


def test_departures_have_notes(listing):
    by_name = {e["name"]: e for e in listing}
    for name, phrase in DEPARTURES.items():
        assert phrase in by_name[name]["note"], (name, by_name[name]["note"])
    for e in listing:
        if e.get("printed"):
            assert e["note"].strip(), f"{e['name']} records a printed form but no note"
