"""Issue 18: the recommended shaper (`dualhoist shaper recommend`, POST
/api/design/recommend), checked with a residual sum of its own over the uncertainty."""

import json
import subprocess
import sys
import warnings

import numpy as np
import pytest

from plant import axis_modes, nominal

MODES = [0.3842, 0.4538, 0.7959]


def worst_v(times, amps, bands, zeta=0.0, n=2001) -> float:
    """The largest |sum A_i exp(i w_d t_i)| (damped: with exp(zeta w t_i), relative to the
    last impulse's decay) over each band: the residual vibration written out again."""
    t, a = np.asarray(times), np.asarray(amps)
    worst = 0.0
    for lo, hi in bands:
        w = 2 * np.pi * np.linspace(lo, hi, n)[:, None]
        wd = w * np.sqrt(1 - zeta**2)
        s = (a * np.exp(zeta * w * t) * np.exp(1j * wd * t)).sum(axis=1)
        worst = max(worst, float(np.max(np.exp(-zeta * w[:, 0] * t[-1]) * np.abs(s))))
    return worst


def check(out: dict, vtol: float) -> None:
    bands = out["bands_hz"]
    fine = []
    for c in out["candidates"]:
        assert "error" not in c, c
        mine = worst_v(c["times"], c["amplitudes"], bands)
        assert c["worst_v"] == pytest.approx(mine, abs=2e-3), c["type"]  # a 10x finer grid
        assert abs(sum(c["amplitudes"]) - 1) < 1e-9
        assert c["duration_s"] == pytest.approx(c["times"][-1])
        if mine <= vtol * 1.001:
            fine.append(c)
    best = out["recommended"]
    assert best is not None and best["type"] == min(fine, key=lambda c: c["duration_s"])["type"]
    for c in out["candidates"]:  # its own verdict agrees with the sum above
        assert c["holds"] == (worst_v(c["times"], c["amplitudes"], bands) <= vtol * 1.001)


def test_the_cli_recommends_the_shortest_that_holds_over_the_band():
    args = [sys.executable, "-m", "app.cli", "shaper", "recommend", "--uncertainty", "10%",
            "--step", "1.2", "--json"] + [x for f in MODES for x in ("--freq", str(f))]  # fmt: skip
    p = subprocess.run(args, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert np.allclose(out["bands_hz"], [[0.9 * f, 1.1 * f] for f in MODES])
    check(out, 0.05)
    assert {c["type"] for c in out["candidates"]} == {"zv", "zvd", "ei", "ei2", "ei3", "si"}
    # the ZV holds only at its modes: 10 % off its own mode a ZV factor alone leaves
    # sin(pi/2 * 0.1) = 16 %; the other factors take some of it, not to 5 %
    zv = next(c for c in out["candidates"] if c["type"] == "zv")
    assert not zv["holds"] and zv["worst_v"] > 0.05
    assert all(c["residual_pp_m"] >= 0 for c in out["candidates"])


@pytest.mark.parametrize("args,why", [(["--uncertainty", "ten"], "--uncertainty"),
                                       (["--cable-range", "1.0"], "LO:HI"),
                                       (["--step", "-1"], "--step")])  # fmt: skip
def test_bad_recommend_input_gets_one_line_and_exit_2(args, why):
    p = subprocess.run([sys.executable, "-m", "app.cli", "shaper", "recommend", *args],
                       capture_output=True, text=True, timeout=60)  # fmt: skip
    assert p.returncode == 2 and p.stderr.count("\n") == 1 and why in p.stderr, p.stderr


def test_rest_recommends_over_a_cable_length_range(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from fastapi.testclient import TestClient

    from app.api import create_app
    from app.infra.storage import Store
    from app.live.runtime import Runtime

    rt = Runtime()
    with TestClient(create_app(rt, store=Store(tmp_path))) as client:
        r = client.post("/api/design/recommend", json={"axis": "bridge", "cable_range": [1.0, 1.5]})
        assert r.status_code == 200, r.text
        out = r.json()
        for body, field in (({"axis": "bridge", "uncertainty": 0.9}, "uncertainty"),
                            ({"axis": "bridge", "cable_range": [1.5, 1.0]}, "cable_range"),
                            ({"axis": "hoist"}, "axis")):  # fmt: skip
            bad = client.post("/api/design/recommend", json=body)
            assert bad.status_code == 422 and bad.json()["detail"][0]["loc"][-1] == field
    # the bands span each mode's frequencies at the range's ends (modal analysis alone)
    ends = [[m.frequency_hz for m in axis_modes(nominal().replace(cable_length_1=x,
             cable_length_2=x), "bridge")] for x in (1.0, 1.5)]  # fmt: skip
    for (lo, hi), f_short, f_long in zip(out["bands_hz"], ends[0], ends[1]):
        assert lo <= f_long * 1.0001 and hi >= f_short * 0.9999
    check(out, 0.05)
