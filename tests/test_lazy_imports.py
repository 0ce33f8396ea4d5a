"""Issue 34: a command imports what it uses, when it uses it. Each check runs a fresh
interpreter and reads sys.modules after the import (or the command) it names."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

HEAVY = ("scipy", "scipy.optimize", "scipy.linalg", "scipy.spatial", "scipy.interpolate",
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
    got = loaded_after("import plant")  # numba brings scipy's top package, no more
    assert not got & {"scipy.optimize", "scipy.spatial", "scipy.interpolate", "pydantic",
                      "matplotlib"}, got  # fmt: skip
    # a design that needs a solver imports it then
    si = "import shapers\nshapers.si_shaper([shapers.FrequencyRange(0.35, 0.45)])"
    assert "scipy.optimize" in loaded_after(si)


@pytest.mark.parametrize(
    "argv, absent",
    [
        (["move", "--bridge", "0.5", "--duration", "2", "--json"],
         {"scipy.optimize", "scipy.spatial", "scipy.interpolate", "pydantic", "matplotlib"}),
        (["shaper", "zv", "--freq", "0.4", "--json"],
         {"scipy", "numba", "plant", "pydantic", "matplotlib"}),
        # the modal fit's own least squares, chi2 tail and rotations (numba's first
        # dispatch brings scipy.linalg, no more)
        (["identify", "--record", "20", "--json"],
         {"scipy.optimize", "scipy.spatial", "scipy.interpolate", "pydantic", "matplotlib"}),
    ],
)  # fmt: skip
def test_a_command_imports_only_what_it_runs(argv, absent):
    code = f"import sys\nfrom app.cli import main\nrc = main({argv!r})\nassert rc == 0, rc"
    got = loaded_after(code)
    assert not got & absent, got & absent
