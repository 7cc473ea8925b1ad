"""photolib runs without sympy: nothing on its import path may import sympy.

Each check runs in a fresh interpreter (a subprocess), so modules this test
session imported (sympy among them) cannot hide the answer.
"""
import json

SYMPY_LOADED = "sorted(m for m in sys.modules if m == 'sympy' or m.startswith('sympy.'))"

RUN_WITHOUT_SYMPY = f"""
import contextlib, io, json, sys
import numpy as np
import photolib, photolib.conditions, photolib.model.rotation, photolib.model.control
from photolib import cli, conditions
from photolib.model import rotation

checks = {{}}
F, J = conditions.evaluate("general_line", np.zeros((4, 3)), np.ones((4, 3)),
                           np.arange(12.0).reshape(4, 3))
checks["general_line"] = [list(F.shape), sorted(J)]
F, J = conditions.function("collinearity")(np.zeros((3, 6)), [[0, 0, -10.0]] * 3,
                                          np.zeros((3, 2)), [0.15, 0, 0])
checks["collinearity"] = [list(F.shape), sorted(J)]
F, J = conditions.function("sphere")(np.ones((5, 3)), np.zeros(4))
checks["sphere"] = [list(F.shape), sorted(J)]
checks["rotation"] = rotation.is_rotation(rotation.rotation_opk(0.1, 0.2, 0.3))
buffer = io.StringIO()
with contextlib.redirect_stdout(buffer):
    checks["catalogue_exit"] = cli.main(["catalogue", "--json"])
checks["catalogue_entries"] = len(json.loads(buffer.getvalue()))
checks["table_lines"] = len(conditions.format_table().splitlines())
checks["sympy"] = {SYMPY_LOADED}
print(json.dumps(checks))
"""

IMPORT_EVERY_MODULE = f"""
import importlib, json, pkgutil, sys
import photolib
first, names, packages = None, [], [photolib]
while packages:                      # walk by hand: pkgutil.walk_packages would import symbolic
    package = packages.pop(0)
    for info in sorted(pkgutil.iter_modules(package.__path__, package.__name__ + "."), key=lambda m: m.name):
        if info.name.startswith("photolib.symbolic") or info.name == "photolib.__main__":
            continue
        module = importlib.import_module(info.name)
        names.append(info.name)
        if first is None and {SYMPY_LOADED}:
            first = info.name
        if info.ispkg:
            packages.append(module)
print(json.dumps({{"modules": names, "first_importing_sympy": first, "sympy": {SYMPY_LOADED}}}))
"""


def _run(run_python, code):
    result = run_python("-c", code)
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout.strip().splitlines()[-1])


def test_generated_code_and_catalogue_run_without_sympy(run_python):
    checks = _run(run_python, RUN_WITHOUT_SYMPY)
    assert checks["sympy"] == [], f"sympy was imported: {checks['sympy'][:5]}"
    assert checks["general_line"] == [[4, 2], ["point_1", "point_2", "point_i"]]
    assert checks["collinearity"] == [[3, 2], ["exterior_orientation", "object_point", "photo_coordinates"]]
    assert checks["sphere"] == [[5, 1], ["point_j", "sphere"]]
    assert checks["rotation"] is True
    assert checks["catalogue_exit"] == 0
    assert checks["catalogue_entries"] >= 28
    assert checks["table_lines"] > checks["catalogue_entries"]


def test_no_photolib_module_outside_symbolic_imports_sympy(run_python):
    """Every module of photolib except photolib.symbolic imports without sympy."""
    result = _run(run_python, IMPORT_EVERY_MODULE)
    assert "photolib.generated.planes" in result["modules"]
    assert result["first_importing_sympy"] is None, (
        f"{result['first_importing_sympy']} imports sympy ({result['sympy'][:3]})")


def test_sympy_is_available_for_the_derivation(run_python):
    """Control: the probe would see sympy if something imported it."""
    result = _run(run_python, "import sys, json, sympy\n"
                              f"print(json.dumps({SYMPY_LOADED}))")
    assert "sympy" in result


ADJUST_WITHOUT_FIGURES = """
import gc, json, sys
from photolib import cli
code = cli.main(["adjust", sys.argv[1], "--out", sys.argv[2], "--quiet"])
print(json.dumps({"code": code, "frozen": gc.get_freeze_count(), "enabled": gc.isenabled(), "loaded": sorted(m for m in sys.modules
                                                 if m.split(".")[0] in ("matplotlib", "sympy", "scipy")
                                                 or m.startswith("photolib.commands.") and m != "photolib.commands.adjust")}))
"""


def test_adjust_without_figures_imports_neither_matplotlib_nor_sympy(run_python, tmp_path):
    """The adjust path stays light (matplotlib alone takes 0.25 s to import): only --figures loads it, and
    no other command's module is imported."""
    out = run_python("-c", ADJUST_WITHOUT_FIGURES, "examples/surface.json", str(tmp_path / "result.json"))
    assert out.returncode == 0, out.stderr
    checks = json.loads(out.stdout.strip().splitlines()[-1])
    assert checks == {"code": 0, "frozen": 0, "enabled": True, "loaded": []}     # gc as it was
    assert json.loads((tmp_path / "result.json").read_text())["format"] == "photolib-result"
