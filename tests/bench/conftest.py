"""Benchmarks print tables; they never assert on time. Rows given to readme_row() go
into the README's speed table when the session ends."""

import contextlib
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest
import readme_table

ROOT = Path(__file__).resolve().parents[2]
BEFORE = "4ea0caee9e27bfd20b03e6bf7b148c2fcacca662"  # main before issue 34's work

MEASURED: dict[str, str] = {}


def readme_row(what: str, measured: str) -> None:
    """A row of the README's speed table (written at the end of `make bench`), with the
    machine's 1-minute load as it was measured: a figure means little without it."""
    MEASURED[what] = f"{measured} (load {os.getloadavg()[0]:.1f})"


def pytest_sessionfinish(session, exitstatus) -> None:
    if MEASURED:
        readme_table.write(MEASURED)
        print(f"\nREADME speed table: {len(MEASURED)} rows written")


def best_of(fn, repeat: int = 5, clock=time.process_time) -> float:
    """Best CPU time of `repeat` calls (after one warm-up call), seconds."""
    fn()
    best = float("inf")
    for _ in range(repeat):
        t0 = clock()
        fn()
        best = min(best, clock() - t0)
    return best


def table(title: str, header: list[str], rows: list[list]) -> None:
    widths = [max(len(str(x)) for x in col) for col in zip(header, *rows)]
    line = "  ".join(f"{h:<{w}}" for h, w in zip(header, widths))
    print(f"\n== {title} ==\n{line}\n{'-' * len(line)}")
    for r in rows:
        print("  ".join(f"{str(x):<{w}}" for x, w in zip(r, widths)))


@contextlib.contextmanager
def git_worktree(commit: str, tree: Path):
    """The tree as it was at `commit` (a git worktree at `tree`), to run beside this one;
    removed afterwards. Skips the bench when there is no history to check it out from."""
    made = subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tree),
                           commit], capture_output=True, text=True)  # fmt: skip
    if made.returncode != 0:
        pytest.skip(f"no git history to compare with: {made.stderr.strip()}")
    try:
        yield tree
    finally:
        subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)],
                       capture_output=True)  # fmt: skip
        shutil.rmtree(tree, ignore_errors=True)


@pytest.fixture
def before_tree(tmp_path):
    """The tree as it was at BEFORE, to run beside this one."""
    with git_worktree(BEFORE, tmp_path / "before") as tree:
        yield tree


def tree_wall(tree: Path, argv: list[str], cwd: Path) -> float:
    """Wall seconds of `dualhoist ARGV` importing `tree`'s code, run from cwd (neutral: a
    checkout's own folder would win over PYTHONPATH)."""
    env = {"PYTHONPATH": str(tree), "PATH": "/usr/bin:/bin"}
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "app.cli", *argv], cwd=cwd, env=env,
                       capture_output=True, text=True)  # fmt: skip
    assert p.returncode == 0, p.stderr[-2000:]
    return time.perf_counter() - t0
