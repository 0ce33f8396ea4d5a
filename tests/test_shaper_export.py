"""Shapers digitized to a controller's cycle and exported (issue 29): on-cycle impulses
stay put, the split keeps the design mode's residual where rounding does not, and the
exported C (compiled by the system cc) shapes exactly as the Python streaming shaper."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import numpy as np
import pytest

from shapers import parse_spec
from shapers.digital import digitize
from shapers.export import to_c, to_st
from shapers.streaming import StreamingShaper


def vibration(times, amps, f: float, zeta: float) -> float:
    """|sum A e^{zeta w t} e^{i w_d t}| / e^{zeta w t_n}: the residual of an impulse train,
    written here from its definition (Singer and Seering 1990)."""
    w = 2 * np.pi * f
    t, a = np.asarray(times, float), np.asarray(amps, float)
    v = np.sum(a * np.exp((zeta * w + 1j * w * np.sqrt(1 - zeta**2)) * t))
    return float(abs(v) * np.exp(-zeta * w * t[-1]))


def test_impulses_on_the_cycle_stay_as_they_are():
    f = 1 / (2 * 1.16)  # a ZV whose second impulse is at 1.16 s: sample 116 of 10 ms
    for method in ("split", "round"):
        d = digitize(f"zv:{f!r}", 0.01, method)
        k = np.flatnonzero(d.taps)
        assert list(k) == [0, 116] and d.taps[k] == pytest.approx([0.5, 0.5], abs=1e-12)


@pytest.mark.parametrize("spec", ["zv:0.43", "zv:0.39@0.065", "zvd:0.43", "zv:0.39*zv:0.4774"])
@pytest.mark.parametrize("cycle_ms", [4, 10, 20])
def test_the_split_keeps_each_design_mode_and_the_gain(spec, cycle_ms):
    d = digitize(spec, cycle_ms / 1e3)
    cont = parse_spec(spec)
    assert d.taps.sum() == pytest.approx(1.0, abs=1e-12)  # the move still arrives
    k = np.flatnonzero(d.taps)
    for f, z in d.modes:
        v_cont = vibration(cont.times, cont.amplitudes, f, z)
        v_dig = vibration(k * d.cycle_s, d.taps[k], f, z)
        assert abs(v_dig - v_cont) <= 0.01 * max(v_cont, 1.0)  # within 1 % of the design


def test_rounding_is_worse_on_a_stated_case():
    """A ZV at 0.43 Hz on a 10 ms cycle: its second impulse (1.1628 s) is 2.8 ms off the
    grid; rounded, it leaves about w dt / 2 = 0.38 % at the mode, the split none."""
    rounded, split = digitize("zv:0.43", 0.01, "round"), digitize("zv:0.43", 0.01, "split")
    v = [vibration(np.flatnonzero(d.taps) * 0.01, d.taps[d.taps != 0], 0.43, 0.0)
         for d in (rounded, split)]  # fmt: skip
    dt = 1 / (2 * 0.43) - round(1 / (2 * 0.43) / 0.01) * 0.01
    assert v[0] == pytest.approx(abs(np.sin(np.pi * 0.43 * dt)), rel=1e-6)  # the closed form
    assert v[1] < 1e-12 < v[0]


@pytest.mark.parametrize("kind", ["zv", "zvd"])
def test_a_per_mode_spec_is_split_at_every_one_of_its_modes(kind):
    """'zv:a,b,c' is the product of one ZV per mode: each is split at its own mode, so a
    zero-vibration type leaves none at any of them (split at the lowest mode only, the
    others kept up to 2e-5 at 10 ms), the same table as the factors written out."""
    modes = ["0.3842", "0.4538@0.02", "0.7959"]
    d = digitize(f"{kind}:{','.join(modes)}", 0.01)
    k = np.flatnonzero(d.taps)
    assert len(d.modes) == 3
    for f, z in d.modes:
        assert vibration(k * d.cycle_s, d.taps[k], f, z) < 1e-12
    product = digitize("*".join(f"{kind}:{m}" for m in modes), 0.01)
    np.testing.assert_allclose(d.taps, product.taps, atol=1e-15)
    assert d.taps.sum() == pytest.approx(1.0, abs=1e-12)


def test_the_exported_c_compiles_and_shapes_as_the_streaming_shaper(tmp_path):
    d = digitize("zv:0.39*zv:0.4774", 0.004)
    header, source = to_c(d, "bridge_shaper")
    (tmp_path / "bridge_shaper.h").write_text(header)
    (tmp_path / "bridge_shaper.c").write_text(source)
    (tmp_path / "main.c").write_text(
        '#include <stdio.h>\n#include "bridge_shaper.h"\n'
        "int main(void) { bridge_shaper_t s; double u; bridge_shaper_reset(&s);\n"
        '  while (scanf("%lf", &u) == 1) printf("%.17g\\n", bridge_shaper_step(&s, u));\n'
        "  return 0; }\n"
    )
    exe = tmp_path / "run"
    cc = subprocess.run(["cc", "-std=c99", "-Wall", "-Werror", "-O2", "-o", str(exe),
                         str(tmp_path / "main.c"), str(tmp_path / "bridge_shaper.c")],
                        capture_output=True, text=True)  # fmt: skip
    assert cc.returncode == 0, cc.stderr
    u = np.random.default_rng(7).uniform(-0.33, 0.33, 3000)  # a random velocity command
    text = "\n".join(repr(float(x)) for x in u)
    out = subprocess.run([str(exe)], input=text, capture_output=True, text=True, check=True)
    y_c = np.array([float(x) for x in out.stdout.split()])
    ref = StreamingShaper(d.sequence, dt=d.cycle_s)
    y_py = np.array([ref.step(float(x)) for x in u])
    assert y_c.size == u.size
    assert np.max(np.abs(y_c - y_py)) <= 1e-12


def test_the_structured_text_carries_the_c_tables():
    d = digitize("zv:0.43", 0.01)
    st = to_st(d)
    _, source = to_c(d)
    delays_st = re.search(r"Delay : ARRAY\[0\.\.\d+\] OF INT := \[([^\]]*)\]", st).group(1)
    weights_st = re.search(r"Weight : ARRAY\[0\.\.\d+\] OF REAL := \[([^\]]*)\]", st).group(1)
    delays_c = re.search(r"delay\[N_IMPULSES\] = \{([^}]*)\}", source).group(1)
    weights_c = re.search(r"weight\[N_IMPULSES\] = \{([^}]*)\}", source).group(1)
    assert [int(x) for x in delays_st.split(",")] == [int(x) for x in delays_c.split(",")]
    w_st = [float(x) for x in weights_st.split(",")]
    w_c = [float(x) for x in weights_c.split(",")]
    assert w_st == pytest.approx(w_c, rel=1e-8)  # REAL in the PLC, double in C
    assert "FUNCTION_BLOCK" in st and "Reset : BOOL" in st and "END_FUNCTION_BLOCK" in st


def test_the_structured_text_parses_with_an_iec_61131_3_grammar():
    """blark (the TwinCAT grammar) parses the function block; its tables, as blark reads
    them back from its parse tree, are the C tables."""
    from blark import parse_source_code

    d = digitize("zv:0.39*zv:0.4774", 0.01)
    parsed = parse_source_code(to_st(d, "FB_BridgeShaper"))
    assert parsed.exception is None
    back = str(parsed.transform())  # rendered from the parse tree, not our text
    assert "FUNCTION_BLOCK FB_BridgeShaper" in back
    delays = re.search(r"Delay : ARRAY \[0\.\.\d+\] OF INT := \[([^\]]*)\]", back).group(1)
    weights = re.search(r"Weight : ARRAY \[0\.\.\d+\] OF REAL := \[([^\]]*)\]", back).group(1)
    k = np.flatnonzero(d.taps)
    assert [int(x) for x in delays.split(",")] == list(k)
    assert [float(x) for x in weights.split(",")] == pytest.approx(d.taps[k], rel=1e-8)
    broken = parse_source_code(to_st(d).replace("END_IF;", ""))  # an IF left open: it can fail
    assert broken.exception is not None


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "app.cli", "shaper", "export", *args],
                          capture_output=True, text=True, timeout=60)  # fmt: skip


def test_the_cli_names_design_cycle_and_residual_and_refuses_bad_input(tmp_path):
    p = cli("zv:0.43", "--cycle-ms", "10", "--format", "json")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["design"] == "zv:0.43" and out["cycle_s"] == 0.01 and out["method"] == "split"
    assert out["modes"][0]["frequency_hz"] == 0.43 and out["modes"][0]["residual"] < 1e-12
    assert sum(out["weights"]) == pytest.approx(1.0, abs=1e-12)
    p = cli("zv:0.43", "--cycle-ms", "10", "--format", "c", "--out", str(tmp_path / "trolley"))
    assert p.returncode == 0 and (tmp_path / "trolley.h").exists()
    assert '#include "trolley.h"' in (tmp_path / "trolley.c").read_text()
    for bad in (["zv:0.43", "--cycle-ms", "0"], ["zv:0.43", "--cycle-ms", "700"],
                ["zv:40", "--cycle-ms", "10"], ["nope:1", "--cycle-ms", "10"]):  # fmt: skip
        p = cli(*bad)
        assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1, (bad, p.stderr)
