"""Issue 34, item 1: the equilibrium solve on a new configuration, this tree beside the
tree before issue 34 (a git worktree of PRE_34: its grid scanned point by point, then
scipy's minimize_scalar and brentq), on the same 40 random cranes in one fresh process
each, with the answers compared (what "results unchanged" means, as a number)."""

import json
import statistics
import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT, git_worktree, readme_row, table

PRE_34 = "43bffcd^"  # main before the equilibrium's first change for issue 34
CRANES = 40
SOLVES = """
import dataclasses, json, sys, time
import numpy as np
import plant
rng = np.random.default_rng(34)
base = plant.CraneConfig()
cranes = [dataclasses.replace(base, payload_mass=float(rng.uniform(5, 100)),
                              cable_length_1=float(rng.uniform(0.9, 2.2)),
                              cable_length_2=float(rng.uniform(0.9, 2.2)))
          for _ in range({n})]
plant.equilibrium(base)  # the first call's imports and caches are not a solve's cost
out = []
for c in cranes:  # each a configuration never solved before (the cache misses)
    t0 = time.process_time(); eq = plant.equilibrium(c); t1 = time.process_time()
    plant.modes(c, eq); t2 = time.process_time()
    out.append({{"solve": t1 - t0, "modes": t2 - t1, "pitch": eq.pitch,
                 "com": eq.com.tolist(), "tensions": eq.tensions.tolist()}})
json.dump(out, sys.stdout)
"""


def _solves(tree) -> list[dict]:
    env = {"PYTHONPATH": str(tree), "PATH": "/usr/bin:/bin", "OPENBLAS_NUM_THREADS": "1"}
    p = subprocess.run([sys.executable, "-c", SOLVES.format(n=CRANES)], cwd=tree, env=env,
                       capture_output=True, text=True)  # fmt: skip
    assert p.returncode == 0, p.stderr[-2000:]
    return json.loads(p.stdout)


@pytest.fixture
def pre_34_tree(tmp_path):
    with git_worktree(PRE_34, tmp_path / "pre34") as tree:
        yield tree


def test_bench_equilibrium_on_a_new_configuration(pre_34_tree):
    runs = {"now": [], "before": []}
    for _ in range(3):  # in turn: a drifting machine moves both alike
        runs["now"].append(_solves(ROOT))
        runs["before"].append(_solves(pre_34_tree))

    def med(label: str, key: str) -> float:
        return statistics.median(r[key] for run in runs[label] for r in run)

    now, before = runs["now"][0], runs["before"][0]
    d_com = max(np.abs(np.subtract(a["com"], b["com"])).max() for a, b in zip(now, before))
    d_pitch = max(abs(a["pitch"] - b["pitch"]) for a, b in zip(now, before))
    d_t = max(
        np.abs(np.subtract(a["tensions"], b["tensions"]) / np.asarray(b["tensions"])).max()
        for a, b in zip(now, before)
    )
    solve, solve0 = med("now", "solve"), med("before", "solve")
    modes, modes0 = med("now", "modes"), med("before", "modes")
    table(f"equilibrium on a new configuration, median over {CRANES} cranes x 3 (CPU)",
          ["", "now ms", "before ms", "ratio"],
          [["equilibrium", f"{1e3 * solve:.2f}", f"{1e3 * solve0:.2f}", f"{solve0 / solve:.1f}x"],
           ["modes (given it)", f"{1e3 * modes:.2f}", f"{1e3 * modes0:.2f}",
            f"{modes0 / modes:.1f}x"]])  # fmt: skip
    verdict = "met" if solve0 / solve >= 3 else "MISSED"
    readme_row(
        "equilibrium solve on a new configuration, random cranes: now / before issue 34"
        " (CPU, median); the answers' largest difference",
        f"{1e3 * solve:.2f} ms / {1e3 * solve0:.2f} ms ({solve0 / solve:.1f}x, goal 3x: "
        f"{verdict}; {CRANES} cranes); COM {d_com:.1e} m, pitch {d_pitch:.1e} rad, tensions "
        f"{d_t:.1e} relative",
    )
