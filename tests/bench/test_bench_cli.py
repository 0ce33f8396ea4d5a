"""What users run from the shell, timed end to end (wall clock, a fresh process each).
The bot studies have their own bench (test_bench_study.py)."""

import subprocess
import sys
import time

from conftest import readme_row, table


def wall(*args: str) -> float:
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "app.cli", *args], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr[-2000:]
    return time.perf_counter() - t0


def test_bench_cli(tmp_path):
    quick = wall("report", "--quick", "--out", str(tmp_path / "quick"))
    full = wall("report", "--out", str(tmp_path / "full"))
    readme_row("`dualhoist report --quick` / full", f"{quick:.0f} s / {full:.0f} s")
    table(
        "command line, wall time",
        ["command", "wall s"],
        [
            ["dualhoist report --quick", f"{quick:.1f}"],
            ["dualhoist report", f"{full:.1f}"],
        ],
    )
