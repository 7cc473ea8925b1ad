"""The package layout holds: layers, module size, imports at the top (read from the source, nothing imported).

photolib/ is in packages that show the paper's two systems over one least-squares kernel; each
package's docstring says what it owns and what it may import.  These tests read every module's
imports with the ast module (top-level and function-local ones alike) and fail on an arrow that
runs against the layers.
"""
import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
LIBRARY = ROOT / "photolib"
MAX_LINES = 600
NUMERIC = ("model", "leastsquares", "sequential", "simultaneous", "project", "simulation")
PACKAGES = NUMERIC + ("report", "plots", "book", "commands", "tours", "symbolic", "generated")


def modules():
    return sorted(p for p in LIBRARY.rglob("*.py") if "__pycache__" not in p.parts)


def name_of(path):
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports(path, top_level_only=False):
    """[(absolute module, imported name or None, line)] of every import in ``path``."""
    tree = ast.parse(path.read_text())
    package = name_of(path).split(".") if path.name == "__init__.py" else name_of(path).split(".")[:-1]
    nodes = tree.body if top_level_only else ast.walk(tree)
    out = []
    for node in nodes:
        if isinstance(node, ast.Import):
            out += [(a.name, None, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = ".".join(package[:len(package) - node.level + 1] + ([node.module] if node.module else [])) \
                if node.level else node.module
            out += [(base, a.name, node.lineno) for a in node.names]
    return out


def targets(path):
    """The absolute names a module imports (a module, or module.name when the name is a submodule)."""
    out = []
    for base, name, line in imports(path):
        full = f"{base}.{name}" if name else base
        is_module = name and ((LIBRARY.parent / full.replace(".", "/")).with_suffix(".py").exists()
                              or (LIBRARY.parent / full.replace(".", "/")).is_dir())
        out.append((full if is_module else base, line))
    return out


def package_of(path):
    rel = path.relative_to(LIBRARY).parts
    return rel[0] if len(rel) > 1 else None


def in_packages(*packages):
    return [p for p in modules() if package_of(p) in packages]


def test_every_module_is_in_a_package_or_is_an_entry_point():
    """The flat package is gone: at the top only the entry points and the run-time face of generated/."""
    top = sorted(p.name for p in LIBRARY.glob("*.py"))
    assert top == ["__init__.py", "__main__.py", "api.py", "cli.py", "conditions.py"], top
    assert sorted(p.name for p in LIBRARY.iterdir() if p.is_dir() and p.name != "__pycache__") == sorted(PACKAGES)


@pytest.mark.parametrize("package", NUMERIC + ("report", "plots", "book"))
def test_each_package_says_what_it_owns_and_may_import(package):
    doc = ast.get_docstring(ast.parse((LIBRARY / package / "__init__.py").read_text()))
    assert doc and len(doc.split()) >= 15, f"photolib/{package}/__init__.py needs its one-paragraph docstring"
    assert "import" in doc.lower(), f"photolib/{package}: the docstring says what the package may import"


@pytest.mark.parametrize("path", in_packages(*NUMERIC), ids=lambda p: str(p.relative_to(LIBRARY)))
def test_no_numeric_module_imports_plots_book_or_matplotlib(path):
    bad = [(t, line) for t, line in targets(path)
           if t.split(".")[0] == "matplotlib" or t.startswith(("photolib.plots", "photolib.book",
                                                               "photolib.report", "photolib.commands",
                                                               "photolib.tours"))]
    assert not bad, f"{path.relative_to(ROOT)} imports {bad} (numerics never draw)"


# what each package may import from photolib (besides itself, conditions and generated/)
MAY_IMPORT = {
    "model": (),
    "leastsquares": ("model",),
    "sequential": ("model", "leastsquares", "simulation"),
    "simultaneous": ("model", "leastsquares", "sequential"),
    "simulation": ("model", "leastsquares", "sequential", "simultaneous"),
    "project": ("model", "leastsquares", "sequential", "simultaneous", "simulation"),
    "report": ("model", "leastsquares", "sequential", "simultaneous", "project", "plots"),
    "plots": ("model", "simultaneous"),            # they draw what the numerics computed: no solver, no simulator
    "book": ("model", "leastsquares", "plots"),
}


@pytest.mark.parametrize("package", sorted(MAY_IMPORT))
def test_imports_follow_the_layers(package):
    allowed = {package, *MAY_IMPORT[package]}
    bad = []
    for path in in_packages(package):
        for t, line in targets(path):
            parts = t.split(".")
            if parts[0] != "photolib" or len(parts) == 1 or parts[1] in ("conditions", "generated"):
                continue
            if parts[1] not in allowed:
                bad.append(f"{path.relative_to(ROOT)}:{line} imports {t}")
    assert not bad, "\n".join(bad)


# the numerics the book's helpers and the plots leave to the numeric packages: decompositions, solves,
# least squares (numpy.linalg but the length of a vector to draw), random numbers (simulation), scipy
DRAWING_LINALG = {"norm"}


def _dotted_names(path):
    """[(dotted name with the import aliases resolved, line)] of every attribute chain and imported name."""
    tree = ast.parse(path.read_text())
    alias = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            alias.update({a.asname or a.name.split(".")[0]: a.name if a.asname else a.name.split(".")[0]
                          for a in node.names})
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            alias.update({a.asname or a.name: f"{node.module}.{a.name}" for a in node.names})
    out = [(a.name if isinstance(node, ast.Import) else f"{node.module}.{a.name}", node.lineno)
           for node in ast.walk(tree) if isinstance(node, ast.Import)
           or isinstance(node, ast.ImportFrom) and node.module and not node.level for a in node.names]
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute):
            parts, inner = [node.attr], node.value
            while isinstance(inner, ast.Attribute):
                parts.append(inner.attr)
                inner = inner.value
            if isinstance(inner, ast.Name) and inner.id in alias:
                out.append((".".join([alias[inner.id]] + parts[::-1]), node.lineno))
        elif isinstance(node, ast.Name) and node.id in alias:
            out.append((alias[node.id], node.lineno))
    return out


def _numerics(name):
    parts = name.split(".")
    if parts[0] == "scipy" or parts[:2] == ["numpy", "random"]:
        return True
    return parts[:2] == ["numpy", "linalg"] and len(parts) > 2 and parts[2] not in DRAWING_LINALG


@pytest.mark.parametrize("path", in_packages("book", "plots"), ids=lambda p: str(p.relative_to(LIBRARY)))
def test_book_and_plots_only_draw(path):
    """No decomposition, solve, least squares or random numbers in the book's helpers and the plots: the
    numerics live in sequential/, simultaneous/, simulation/, leastsquares/ (and no simulator or solver is
    imported: MAY_IMPORT)."""
    bad = sorted({f"{path.relative_to(ROOT)}:{line} {name}" for name, line in _dotted_names(path) if _numerics(name)})
    assert not bad, "\n".join(bad)


def test_the_drawing_check_finds_numerics(tmp_path):
    """The check above sees through the usual spellings (it would fail on the old book helpers)."""
    sample = tmp_path / "sample.py"
    sample.write_text("import numpy as np\nfrom numpy import linalg\nfrom numpy.linalg import lstsq as ls\n"
                      "import scipy.optimize\n"
                      "a = np.linalg.svd(x)\nb = linalg.qr(x)\nc = np.random.default_rng(0)\nd = np.linalg.norm(x)\n")
    found = sorted({name for name, _ in _dotted_names(sample) if _numerics(name)})
    assert {"numpy.linalg.lstsq", "numpy.linalg.qr", "numpy.linalg.svd", "numpy.random.default_rng",
            "scipy.optimize"} <= set(found), found
    assert not any(name.endswith("norm") for name in found), found


def test_the_kernel_knows_no_control_kind():
    """leastsquares/ takes conditions and unknowns only: nothing of model.control (the kinds, their point counts,
    the items, ControlError); its input errors are leastsquares/errors.InputError, naming the item."""
    bad = [(str(p.relative_to(ROOT)), name, line) for p in in_packages("leastsquares")
           for base, name, line in imports(p) if base == "photolib.model.control"
           or base == "photolib.model" and name in ("control", "kinds")]
    assert not bad, bad


def test_the_run_time_never_imports_sympy():
    """Only symbolic/ (and the codegen command, when it runs) imports sympy; generated/ and every numeric
    module never do."""
    bad = []
    for path in modules():
        if package_of(path) == "symbolic" or path == LIBRARY / "commands" / "codegen.py":
            continue
        bad += [f"{path.relative_to(ROOT)}:{line} {t}" for t, line in targets(path)
                if t.split(".")[0] == "sympy" or t.startswith("photolib.symbolic")]
    assert not bad, bad
    codegen_imports = [t for t, _ in targets(LIBRARY / "commands" / "codegen.py")]
    assert "photolib.symbolic" not in [t for t, _ in
                                       ((b, n) for b, n, _ in imports(LIBRARY / "commands" / "codegen.py", True))]
    assert any(t.startswith("photolib.symbolic") for t in codegen_imports)


@pytest.mark.parametrize("path", [p for p in modules() if package_of(p) != "generated"],
                         ids=lambda p: str(p.relative_to(LIBRARY)))
def test_no_module_is_over_600_lines(path):
    n = len(path.read_text().splitlines())
    assert n <= MAX_LINES, f"{path.relative_to(ROOT)} has {n} lines (split it by meaning)"


# function-local imports that stay, each for a reason other than style
LOCAL_IMPORTS = {
    "photolib/__init__.py": "the Python API loads on first use, so the command line starts without it",
    "photolib/commands/codegen.py": "sympy only when the generator runs",
    "photolib/commands/adjust.py": "matplotlib only when --figures is asked for",
    "photolib/commands/orient.py": "matplotlib only when --figures is asked for",
    "photolib/commands/tour.py": "the backend is chosen before matplotlib is imported",
    "photolib/tours/sequential.py": "the tour chooses the backend before matplotlib is imported",
    "photolib/tours/simultaneous.py": "the tour chooses the backend before matplotlib is imported",
}


def test_imports_are_at_the_top_of_each_module():
    local = set()
    for path in modules():
        if package_of(path) in ("generated", "symbolic"):
            continue
        tree = ast.parse(path.read_text())
        for fn in ast.walk(tree):
            if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                if any(isinstance(x, (ast.Import, ast.ImportFrom)) for x in ast.walk(fn)):
                    local.add(str(path.relative_to(ROOT)))
    assert local <= set(LOCAL_IMPORTS), sorted(local - set(LOCAL_IMPORTS))


def test_no_module_re_exports_what_another_defines():
    """No hubs: a name imported from a photolib module is defined there (not imported there from elsewhere)."""
    defined = {}
    for path in modules():
        tree = ast.parse(path.read_text())
        names = set()
        for node in tree.body:
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                names.add(node.name)
            elif isinstance(node, (ast.Assign, ast.AnnAssign)):
                targets_ = node.targets if isinstance(node, ast.Assign) else [node.target]
                names |= {n.id for t in targets_ for n in ast.walk(t) if isinstance(n, ast.Name)}
        defined[name_of(path)] = names
    bad = []
    for path in list(modules()) + sorted((ROOT / "tests").rglob("*.py")):
        for base, name, line in imports(path) if path.is_relative_to(LIBRARY) else _absolute_imports(path):
            if not name or base not in defined or f"{base}.{name}" in defined or \
                    base.startswith(("photolib.symbolic", "photolib.generated")):   # their own public faces
                continue
            if name not in defined[base]:
                bad.append(f"{path.relative_to(ROOT)}:{line}: {name} from {base}")
    assert not bad, "\n".join(bad)


def _absolute_imports(path):
    tree = ast.parse(path.read_text())
    return [(n.module, a.name, n.lineno) for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module
            and n.module.startswith("photolib") for a in n.names]


def test_tests_mirror_the_packages():
    """A test folder per package it tests (tests/leastsquares/ ...); the cross-cutting tests sit at the top."""
    folders = sorted(p.name for p in (ROOT / "tests").iterdir() if p.is_dir() and p.name != "__pycache__")
    assert folders and set(folders) <= set(PACKAGES), folders
    for folder in folders:
        assert list((ROOT / "tests" / folder).glob("test_*.py")), folder
