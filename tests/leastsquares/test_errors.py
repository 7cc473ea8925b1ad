"""One error hierarchy for both systems (photolib.leastsquares.errors)."""
import ast
from pathlib import Path

import numpy as np
import pytest

from photolib.leastsquares import errors
from photolib.leastsquares.errors import (AdjustmentError, ConstraintConflictError, ConvergenceError, DivergenceError,
                                    InputError, NotDeterminedError, SingularSystemError)
from photolib.model.control import ControlItem
from photolib.sequential.planes import horizontal_planes

LIBRARY = Path(__file__).resolve().parents[2] / "photolib"


def test_the_hierarchy_is_the_one_of_the_issue():
    assert issubclass(AdjustmentError, ValueError)
    for child, parent in ((InputError, AdjustmentError), (SingularSystemError, AdjustmentError),
                          (ConstraintConflictError, SingularSystemError), (ConvergenceError, AdjustmentError),
                          (DivergenceError, ConvergenceError), (NotDeterminedError, AdjustmentError)):
        assert child.__bases__ == (parent,), child


def test_every_error_class_of_the_kernel_is_defined_once_in_errors():
    names = {"AdjustmentError", "InputError", "SingularSystemError", "ConstraintConflictError",
             "ConvergenceError", "DivergenceError", "NotDeterminedError"}
    homes = {}
    for path in LIBRARY.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ClassDef) and node.name in names:
                homes.setdefault(node.name, []).append(path.relative_to(LIBRARY).as_posix())
    assert homes == {n: ["leastsquares/errors.py"] for n in names}


def test_the_sequential_engine_raises_the_shared_error_naming_the_items():
    """The same plane twice: the dense Gauss-Helmert's dependent conditions are the kernel's AdjustmentError."""
    points = {"a": np.array([0.0, 0, 0]), "b": np.array([1.0, 0, 0]), "d": np.array([0.0, 1, 0])}
    items = [ControlItem("horizontal_plane", ("a", "b", "d"), name="deck"),
             ControlItem("horizontal_plane", ("a", "b", "d"), name="deck2")]
    with pytest.raises(errors.AdjustmentError, match="'deck', 'deck2'"):
        horizontal_planes(points, items)
