"""`dualhoist modes` and `dualhoist move` through a real subprocess."""

import csv
import json
import subprocess
import sys

import numpy as np
import pytest


def run(*args):
    return subprocess.run(
        [sys.executable, "-m", "app.cli", *args], capture_output=True, text=True, timeout=120
    )


def test_modes_json_contract():
    p = run("modes", "--json")
    assert p.returncode == 0, p.stderr
    ms = json.loads(p.stdout)["modes"]
    f = [m["frequency_hz"] for m in ms]
    assert f == sorted(f) and len(f) == 4
    assert min(abs(x - np.sqrt(9.81 / 1.5) / (2 * np.pi)) for x in f) < 1e-4
    for m in ms:
        hooks = np.array(m["phi"] + m["theta"])
        assert np.abs(hooks).max() == pytest.approx(1.0)
        assert hooks[np.argmax(np.abs(hooks))] == pytest.approx(1.0)  # sign fixed
        assert set(m["payload"]) == {"beta", "gamma", "psi"}
        assert m["damping_ratio"] == 0.0


def test_modes_set_and_damping():
    p = run(
        "modes", "--json", "--damping", "--set", "cable_length_1=1.0", "--set", "cable_length_2=1.0"
    )
    ms = json.loads(p.stdout)["modes"]
    assert all(m["damping_ratio"] > 0 for m in ms)
    # trolley mode of a 1 m parallelogram pendulum, lightly damped (damped model: undamped f_n)
    trolley = [m for m in ms if abs(m["theta"][0]) > 0.5][0]
    assert trolley["frequency_hz"] == pytest.approx(np.sqrt(9.81) / (2 * np.pi), rel=1e-3)


def test_move_json_csv_plot(tmp_path):
    out_csv, png = tmp_path / "run.csv", tmp_path / "hooks.png"
    p = run(
        "move",
        "--bridge",
        "1.2",
        "--duration",
        "30",
        "--json",
        "--csv",
        str(out_csv),
        "--plot",
        str(png),
    )
    assert p.returncode == 0, p.stderr
    r = json.loads(p.stdout)
    assert r["status"] == "ok"
    for h in ("hook1", "hook2"):
        x, y, tot = (r["residual_pp_m"][h][k] for k in ("x", "y", "total"))
        assert tot == pytest.approx(np.hypot(x, y))
        assert x > 0.1  # a 1.2 m unshaped bridge move leaves a large sway
    assert r["constraint_drift_m"] < 1e-9
    rows = list(csv.DictReader(out_csv.open()))
    # the bridge ends 1.2 m from its start
    assert float(rows[-1]["bridge_1_pos"]) - float(rows[0]["bridge_1_pos"]) == pytest.approx(
        1.2, abs=1e-9
    )
    assert {"phi_1", "theta_2", "gamma", "tension_1"} <= set(rows[0])
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_move_shaped_cuts_residual():
    un = json.loads(run("move", "--bridge", "1.2", "--json").stdout)
    sh = json.loads(
        run(
            "move", "--bridge", "1.2", "--bridge-shaper", "zv:0.3842*zv:0.4538*zv:0.7959", "--json"
        ).stdout
    )
    assert sh["residual_pp_m"]["hook2"]["x"] < 0.01 * un["residual_pp_m"]["hook2"]["x"]


@pytest.mark.parametrize(
    "args",
    [
        ("move",),
        ("move", "--bridge", "abc"),
        ("move", "--bridge", "1", "--set", "payload_mass=-1"),
        ("move", "--bridge", "1", "--bridge-shaper", "zv:-3"),
        ("move", "--bridge", "20"),
        ("modes", "--set", "nosuchfield=1"),
        ("modes", "--set", "payload_mass"),
        ("modes", "--preset", "giant"),
    ],
)
def test_bad_input_one_line_exit_2(args):
    p = run(*args)
    assert p.returncode == 2, p.stdout
    assert p.stderr.count("\n") == 1 and "error" in p.stderr
