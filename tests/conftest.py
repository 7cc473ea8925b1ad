"""Shared fixtures of the test suite (kept minimal)."""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture
def rng():
    """A seeded generator: every test sees the same random instances."""
    return np.random.default_rng(19700301)


@pytest.fixture(scope="session")
def run_python():
    """Run the project's interpreter in a fresh process at the repository root.

    ``run_python("-m", "photolib", "catalogue")`` returns the CompletedProcess
    (text stdout and stderr); photolib is importable whether or not it is
    installed into the venv.
    """
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(ROOT)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))

    def run(*args, timeout=600):
        return subprocess.run([sys.executable, *args], cwd=ROOT, env=env, capture_output=True,
                              text=True, timeout=timeout)
    return run
