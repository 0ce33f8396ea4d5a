"""Issue 34: a command imports what it uses, when it uses it. Each check runs a fresh
interpreter and reads sys.modules after the import (or the command) it names."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

HEAVY = ("numpy", "scipy", "scipy.optimize", "scipy.linalg", "scipy.spatial", "scipy.interpolate",
         "numba", "pydantic", "plant", "matplotlib", "fastapi", "viser", "dask")  # fmt: skip


def loaded_after(code: str) -> set[str]:
    """The HEAVY modules a fresh interpreter holds after running `code`."""
    report = f"import json, sys\nprint(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))"
    probe = f"{code}\n{report}"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    return set(json.loads(out.stdout.strip().splitlines()[-1]))


def test_the_help_imports_no_science():
    # the whole parser, every subcommand's options and the shaper table's grammar
    got = loaded_after("from app.cli import build_parser\nbuild_parser().format_help()")
    assert got == set(), got


def test_the_packages_import_no_solver_until_one_is_used():
    assert loaded_after("import shapers") == set()
    # the shaper table and its grammar read without numpy; a design loads it
    table = "import shapers\n[t.grammar for t in shapers.SHAPER_TYPES.values()]"
    assert loaded_after(table) == set()
    assert loaded_after("import shapers\nshapers.parse_spec('zv:0.4')") == {"numpy"}
    got = loaded_after("import plant")  # numba brings scipy's top package, no more
    assert not got & {"scipy.optimize", "scipy.spatial", "scipy.interpolate", "pydantic",
                      "matplotlib"}, got  # fmt: skip
    # a design that needs a solver imports it then
    si = "import shapers\nshapers.si_shaper([shapers.FrequencyRange(0.35, 0.45)])"
    assert "scipy.optimize" in loaded_after(si)


@pytest.mark.parametrize(
    "argv, absent",
    [
        # numba's BLAS probe finds scipy's cython_blas alone (plant/blas_probe.py)
        (["move", "--bridge", "0.5", "--duration", "2", "--json"],
         {"scipy.linalg", "scipy.optimize", "scipy.spatial", "scipy.interpolate", "pydantic",
          "matplotlib"}),
        (["shaper", "zv", "--freq", "0.4", "--json"],
         {"scipy", "numba", "plant", "pydantic", "matplotlib"}),
        # the modal fit's own least squares, chi2 tail and rotations; the simulated
        # crane's modal analysis on numpy's LAPACK (plant/eigen.py)
        (["identify", "--record", "20", "--json"],
         {"scipy.linalg", "scipy.optimize", "scipy.spatial", "scipy.interpolate", "pydantic",
          "matplotlib"}),
    ],
)  # fmt: skip
def test_a_command_imports_only_what_it_runs(argv, absent):
    code = f"import sys\nfrom app.cli import main\nrc = main({argv!r})\nassert rc == 0, rc"
    got = loaded_after(code)
    assert not got & absent, got & absent


def test_numba_keeps_a_real_blas_after_the_probe_loads_it_alone():
    # the extension the probe loads is scipy's own: numba's np.dot compiles and agrees
    # with numpy's, and scipy.linalg, imported after, solves and shares that module
    code = """
import sys
import numpy as np
import plant.kernel
from numba import njit
assert "scipy.linalg.cython_blas" in sys.modules and "scipy.linalg" not in sys.modules
rng = np.random.default_rng(3)
a, b = rng.standard_normal((4, 4)), rng.standard_normal((4, 2))
dot = njit(lambda x, y: np.dot(x, y))
assert np.allclose(dot(a, b), a @ b, rtol=1e-14, atol=1e-14)
import scipy.linalg
from scipy.linalg import cython_blas
assert cython_blas is sys.modules["scipy.linalg.cython_blas"]
assert "dgemm" in cython_blas.__pyx_capi__
assert np.allclose(a @ scipy.linalg.solve(a, b), b)
"""
    subprocess.run([sys.executable, "-c", code], check=True)


def test_the_probe_leaves_a_loaded_scipy_linalg_alone():
    code = """
import sys, scipy.linalg
from plant.blas_probe import preload_cython_blas
before = "scipy.linalg.cython_blas" in sys.modules
assert preload_cython_blas() is False
assert ("scipy.linalg.cython_blas" in sys.modules) == before
"""
    subprocess.run([sys.executable, "-c", code], check=True)
