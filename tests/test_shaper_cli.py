"""`dualhoist shaper` through a real subprocess: JSON contract and errors."""

import json
import subprocess
import sys

import numpy as np
import pytest

from shapers import parse_spec, residual_vibration


def run(*args):
    return subprocess.run(
        [sys.executable, "-m", "app.cli", "shaper", *args], capture_output=True, text=True
    )


def test_zv_json_contract():
    p = run("zv", "--freq", "0.41", "--json")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["type"] == "zv"
    assert out["times"] == pytest.approx([0.0, 1 / (2 * 0.41)])
    assert out["amplitudes"] == pytest.approx([0.5, 0.5])
    assert out["duration_s"] == pytest.approx(1 / 0.82)


def test_convolved_multimode_and_plot(tmp_path):
    png = tmp_path / "zv2.png"
    p = run("zv", "--freq", "0.38", "--freq", "0.79", "--json", "--plot", str(png))
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert len(out["times"]) == 4
    assert max(out["residual_at_design"]) < 1e-12
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_spec_strings():
    s = parse_spec("zv:0.38*zv:0.79")
    assert residual_vibration(s, [0.38, 0.79]).max() < 1e-12
    assert parse_spec("zv:0.38,0.79") == s  # one factor per mode, convolved
    e = parse_spec("ei:0.4:vtol=0.05")
    assert residual_vibration(e, 0.4) == pytest.approx(0.05)
    d = parse_spec("zvd:0.4@0.1")
    assert residual_vibration(d, 0.4, 0.1) < 1e-12
    # ZVD's two impulse gaps are half a damped period: independent of the formula above
    assert np.diff(d.times) == pytest.approx([0.5 / (0.4 * np.sqrt(1 - 0.01))] * 2)


def test_spec_file_only_on_the_command_line(tmp_path):
    f = tmp_path / "s.json"
    f.write_text(json.dumps({"times": [0, 1.0], "amplitudes": [0.5, 0.5]}))
    with pytest.raises(ValueError):  # the shapers package opens no file (REST uses it)
        parse_spec(f"@{f}")
    p = run("--spec", f"@{f}", "--json")
    assert p.returncode == 0 and json.loads(p.stdout)["amplitudes"] == [0.5, 0.5]


@pytest.mark.parametrize(
    "args",
    [
        ("zv", "--freq", "-1"),
        ("zv", "--freq", "nan"),
        ("zv", "--freq", "0.4", "--zeta", "1.2"),
        ("zv",),
        ("si", "--range", "0.5:0.4"),
        ("sma", "--amplify", "0.45"),
        ("bogus",),
        ("--spec", "zq:0.4"),
        ("--spec", "@/nonexistent.json"),
    ],
)
def test_bad_input_one_line_exit_2(args):
    p = run(*args)
    assert p.returncode == 2
    assert p.stderr.count("\n") == 1 and "error" in p.stderr
    assert p.stdout == ""
