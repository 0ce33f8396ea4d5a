"""`dualhoist report --quick` writes every figure and CSV."""

import csv
import subprocess
import sys

import numpy as np
import pytest

FILES = ["residual_vs_distance", "l_shaped", "modal_coupling", "modes_vs_parameters", "mode_shapes",
         "residual_while_hoisting"]  # fmt: skip


def test_report_quick_writes_everything(tmp_path):
    p = subprocess.run(
        [sys.executable, "-m", "app.cli", "report", "--quick", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert p.returncode == 0, p.stderr
    for name in FILES:
        assert (tmp_path / f"{name}.png").read_bytes()[:4] == b"\x89PNG"
        rows = list(csv.DictReader((tmp_path / f"{name}.csv").open()))
        assert rows, name
    assert "Mode shapes" in (tmp_path / "summary.md").read_text()
    # the mass sweep's modal frequencies at 5 kg differ from those at 100 kg, and the trolley
    # pendulum is absent from the bridge sweep; identification lands within 1 % where it ran
    rows = list(csv.DictReader((tmp_path / "modes_vs_parameters.csv").open()))
    mass = [r for r in rows if r["parameter"] == "payload_mass"]
    lo, hi = (min(float(r["value"]) for r in mass), max(float(r["value"]) for r in mass))
    at = lambda v: sorted(float(r["modal_hz"]) for r in mass if float(r["value"]) == v)  # noqa: E731
    assert lo <= 5 and hi >= 100 and max(abs(a - b) for a, b in zip(at(lo), at(hi))) > 1e-3
    ident = [r for r in rows if r["identified_hz"]]
    assert ident
    for r in ident:
        assert float(r["identified_hz"]) == pytest.approx(float(r["modal_hz"]), rel=0.01)
    # per-impulse amplitudes from the SMA runs vs the linear model's step response
    amps = [(r[f"identified_hook{h}_per_impulse_deg"], r[f"model_hook{h}_per_impulse_deg"])
            for r in ident for h in (1, 2)]  # fmt: skip
    checked = [(float(i), float(m)) for i, m in amps if i and float(m) > 0.05]
    assert len(checked) >= 20
    for got, model in checked:
        assert got == pytest.approx(model, rel=0.05)
    # the damped model dissipates: every bridge mode has a positive damping ratio
    assert all(float(r["damped_zeta"]) > 0 for r in rows)
    f = [float(r["modal_hz"]) for r in rows]
    assert min(abs(x - np.sqrt(9.81 / 1.5) / (2 * np.pi)) for x in f) > 1e-3
    assert "modes vs parameters" in p.stderr  # progress bars
    assert (tmp_path / "hoisting_schedule.png").read_bytes()[:4] == b"\x89PNG"
    # moves while hoisting: with no hoisting (final = start) follow is the fixed ZV, so
    # both leave the same; the unshaped move leaves what a move without hoist_to leaves
    from plant import nominal, simulate_move

    hoisting = list(csv.DictReader((tmp_path / "residual_while_hoisting.csv").open()))
    assert {r["axis"] for r in hoisting} == {"bridge", "trolley"}
    for r in hoisting:
        if float(r["final_cable_m"]) == 1.5:
            assert float(r["follow_m"]) == pytest.approx(float(r["fixed_zv_m"]), rel=1e-9)
            d = 1.2 if r["axis"] == "bridge" else 1.0
            plain = simulate_move(nominal(), duration=30.0, **{r["axis"]: d}).residual_pp_m
            top = max(plain[h]["total"] for h in ("hook1", "hook2"))
            assert float(r["unshaped_m"]) == pytest.approx(top, rel=1e-9)
