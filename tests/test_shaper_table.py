"""The shaper table: every row designs through the CLI, REST and the panel's design
service alike, round-trips its spec, and meets its defining condition, checked with a
residual sum written here from SPEC sec. 4 (not the library's residual_vibration)."""

import json
import subprocess
import sys

import numpy as np
import pytest
from fastapi.testclient import TestClient

from app.api import create_app
from app.design.service import DesignRequest, design
from app.infra.storage import Store
from app.live.runtime import Runtime
from shapers import SHAPER_TYPES, TargetMode, parse_design, parse_spec, sma_design, to_spec

# design targets: two bridge-like modes, the second damped (SPEC thesis-like values)
MODES = [(0.38, 0.0), (0.79, 0.03)]


def vib(times, amps, f: float, zeta: float = 0.0) -> float:
    """SPEC sec. 4: V = exp(-z w t_n) |sum A_i exp(z w t_i) exp(i w_d t_i)|."""
    t, a = np.asarray(times, float), np.asarray(amps, float)
    w = 2 * np.pi * f
    wd = w * np.sqrt(1 - zeta**2)
    return float(abs(np.sum(a * np.exp(zeta * w * (t - t[-1])) * np.exp(1j * wd * t))))


def targets(kind: str) -> list[TargetMode]:
    out = [TargetMode(f, z) for f, z in MODES]
    if SHAPER_TYPES[kind].roles:  # SMA: amplify a third mode between them
        out.append(TargetMode(0.45, 0.0, "amplify"))
    return out


def check_defining_condition(kind: str, times, amps) -> None:
    """Each type's own promise, from its definition."""
    v = [vib(times, amps, f, z) for f, z in MODES]
    if kind in ("zv", "zvd", "zvdd", "umzv", "ei2", "sma"):
        assert max(v) < 1e-6  # zero vibration at every (suppressed) design mode
    elif kind in ("ei", "ei3"):  # V = V_tol on its mode alone; convolved, at most that
        assert max(v) <= 0.05 + 1e-6
        one = SHAPER_TYPES[kind].design([TargetMode(0.38)])
        assert vib(one.times, one.amplitudes, 0.38) == pytest.approx(0.05, abs=1e-9)
    elif kind == "si":  # V <= V_tol over +/- 10 % of each mode, on a grid of our own
        for f, z in MODES:
            band = np.linspace(0.9 * f, 1.1 * f, 401)
            assert max(vib(times, amps, x, z) for x in band) <= 0.05 + 1e-6
    elif kind == "ummv":  # amplifies its modes; alone, all three impulses add: V = 3
        assert min(v) > 1.0
        one = SHAPER_TYPES["ummv"].design([TargetMode(0.45)])
        assert vib(one.times, one.amplitudes, 0.45) == pytest.approx(3.0, rel=1e-12)
    else:
        raise AssertionError(f"no defining condition written for {kind}")
    if kind == "sma":
        assert vib(times, amps, 0.45) > 0.05
    if SHAPER_TYPES[kind].roles or kind in ("umzv", "ummv"):
        assert set(np.asarray(amps).round(12)) <= {1.0, -1.0}
    else:
        assert min(amps) > 0 and sum(amps) == pytest.approx(1.0)


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    with TestClient(create_app(Runtime(), store=Store(tmp_path_factory.mktemp("d")))) as c:
        yield c


def cli_args(kind: str) -> list[str]:
    if kind == "sma":
        return ["--suppress", "0.38", "--suppress", "0.79", "--amplify", "0.45"]
    return ["--freq", "0.38", "--freq", "0.79"]


@pytest.mark.parametrize("kind", list(SHAPER_TYPES))
def test_every_row_designs_through_cli_rest_and_panel_service(client, kind):
    st = SHAPER_TYPES[kind]
    tg = targets(kind)
    lib = st.design(tg)
    check_defining_condition(kind, lib.times, lib.amplitudes)
    # the panel's design service (what the Design tab calls)
    modes = [
        {"frequency_hz": m.frequency_hz, "damping_ratio": m.damping_ratio, "role": m.role}
        for m in tg
    ]
    service = design(DesignRequest(type=kind, modes=modes)).shaper
    # REST
    r = client.post("/api/design", json={"type": kind, "modes": modes, "points": 101})
    assert r.status_code == 200, r.text
    rest = r.json()
    # the CLI: the second mode's damping goes in through a spec, the same for every row
    spec = to_spec(kind, tg)
    p = subprocess.run(
        [sys.executable, "-m", "app.cli", "shaper", "--spec", spec, "--json"],
        capture_output=True,
        text=True,
    )
    assert p.returncode == 0, p.stderr
    cli = json.loads(p.stdout)
    for name, got in (("service", service), ("rest", rest), ("cli", cli)):
        t = got.times if hasattr(got, "times") else got["times"]
        a = got.amplitudes if hasattr(got, "amplitudes") else got["amplitudes"]
        assert np.allclose(t, lib.times, atol=1e-9) and np.allclose(a, lib.amplitudes), name
    # the spec round-trips: parse it back to the same row, modes and parameters
    st2, modes2, params2 = parse_design(spec)
    assert st2 is st and modes2 == tg and params2 == st.checked_params({})
    assert to_spec(kind, modes2, params2) == spec
    assert parse_spec(spec) == lib


@pytest.mark.parametrize("kind", [k for k, st in SHAPER_TYPES.items() if st.params])
def test_parameters_round_trip_and_are_checked(kind):
    st = SHAPER_TYPES[kind]
    params = {p.name: (p.default if p.default is not None else 0.5) for p in st.params}
    if kind == "sma":
        params["va"] = 0.7
    spec = to_spec(kind, targets(kind), params)
    assert parse_design(spec)[2] == st.checked_params(params)
    for p in st.params:  # above the bound: a ValueError naming the parameter
        with pytest.raises(ValueError, match=p.name):
            st.checked_params({**params, p.name: p.high * 2 + 1})


def test_no_row_dispatches_by_name_outside_the_table():
    """Adding a type is one row: the CLI choices and the REST enum come from the table."""
    schema = DesignRequest.model_json_schema()
    assert schema["properties"]["type"]["pattern"] == "^(" + "|".join(SHAPER_TYPES) + ")$"
    names = {p.name for st in SHAPER_TYPES.values() for p in st.params}
    assert names <= set(schema["properties"])


BRIDGE = [0.3842, 0.7959]  # suppressed; amplified 0.4538 (issue 17's case, model modes)


@pytest.fixture(scope="module")
def sma_by_va():
    out = {}
    for va in (0.65, 1, 2, 5, 8, 8.8, 8.9):
        try:
            res = sma_design([TargetMode(f) for f in BRIDGE], TargetMode(0.4538, bound=va))
            out[va] = res.shaper
        except ValueError as exc:
            out[va] = str(exc)
    return out


def test_sma_feasibility_is_monotone_in_va(sma_by_va):
    feasible = [not isinstance(s, str) for s in sma_by_va.values()]
    # once infeasible, every larger V_a is too; and 8.9 is known reachable (13 impulses)
    assert feasible == sorted(feasible, reverse=True)
    assert all(feasible), {va: s for va, s in sma_by_va.items() if isinstance(s, str)}
    for va, s in sma_by_va.items():
        assert max(vib(s.times, s.amplitudes, f) for f in BRIDGE) < 1e-6
        assert vib(s.times, s.amplitudes, 0.4538) >= va - 1e-6
        # each zero-vibration mode costs two equations; n unit impulses reach V <= n
        assert s.n >= max(2 * len(BRIDGE) + 1, int(np.ceil(va - 1e-9)))


def test_sma_no_two_impulses_closer_than_10_ms(sma_by_va):
    for s in sma_by_va.values():
        assert np.diff(s.times).min() >= 0.01 - 1e-12


def test_sma_truly_infeasible_says_the_largest_va():
    with pytest.raises(ValueError, match="largest V_a reachable is"):
        sma_design(
            [TargetMode(f) for f in BRIDGE], TargetMode(0.4538, bound=15.5)
        )  # > 15 unit impulses


@pytest.mark.parametrize("spec", ["zv:0.41", "si:0.34-0.42@0.065:vtol=0.04",
                                  "sma:+0.45,0.38,0.79:va=0.65", "zv:0.38*ei:0.79:vtol=0.1",
                                  "trapezoid:distance=1.2:accel=0.5"])  # fmt: skip
def test_spec_design_reads_back_what_installs_the_same_impulses(spec):
    """GET /api/shapers' `design`: a spec read back factor by factor, without designing.
    Written again from those parts (to_spec, or trapezoid's KEY=VALUE) it designs the
    very impulses of the spec; a label that is no spec reads back as None."""
    from shapers import parse_spec, spec_design, to_spec
    from shapers.target import TargetMode

    parts = []
    for d in spec_design(spec):
        if d["type"] == "trapezoid":
            parts.append("trapezoid:" + ":".join(f"{k}={v!r}" for k, v in d["params"].items()))
            continue
        modes = [TargetMode(m["frequency_hz"], m["damping_ratio"], m["role"], None,
                            tuple(m["band_hz"]) if m["band_hz"] else None)
                 for m in d["modes"]]  # fmt: skip
        parts.append(to_spec(d["type"], modes, d["params"]))
    a, b = parse_spec(spec), parse_spec("*".join(parts))
    assert list(a.times) == list(b.times) and list(a.amplitudes) == list(b.amplitudes)
    assert spec_design("custom") is None and spec_design("recommended si") is None
