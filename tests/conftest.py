"""Fixtures shared across the suite."""

from __future__ import annotations

import subprocess
import sys

import pytest


@pytest.fixture(scope="session")
def report_quick(tmp_path_factory):
    """One `dualhoist report --quick` for the whole run (its tests and the browser's
    look at report.html read the same files): (output folder, finished process)."""
    out = tmp_path_factory.mktemp("report")
    p = subprocess.run(
        [sys.executable, "-m", "app.cli", "report", "--quick", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert p.returncode == 0, p.stderr[-2000:]
    return out, p
