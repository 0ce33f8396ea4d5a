"""The viser design panel's actions on a real (headless) viser server."""

import numpy as np
import pytest
import viser

from app.infra.storage import Store
from app.live.runtime import Runtime
from app.viser.design_panel import LABELS, DesignPanel
from plant import axis_modes
from shapers import ImpulseSequence


@pytest.fixture
def panel(tmp_path):
    server = viser.ViserServer(port=0, verbose=False)
    rt = Runtime()
    p = DesignPanel(server, rt, Store(tmp_path))
    yield p
    p.close()  # its worker stops before the server: nothing queued on a closed connection
    server.stop()


def redraw(p: DesignPanel) -> None:
    p.changed()
    p.wait_drawn(timeout=120)  # raises on timeout: never a silent pass (an SI takes long
    # on a loaded machine: this waits, it times nothing)


def test_prefill_and_curve_data(panel):
    redraw(panel)
    f = [r["f"].value for r in panel.rows[:3]]
    # the bridge's modes from the modal analysis, to the widget's 4 decimals
    model = [m.frequency_hz for m in axis_modes(panel.rt.config, "bridge")]
    assert f == pytest.approx(model, abs=5e-5)
    data = panel.plot.data
    freq, v = np.asarray(data[0]), np.asarray(data[1])
    # the drawn curve is 100 x V of the designed sequence
    from shapers import residual_vibration

    np.testing.assert_allclose(v, 100 * residual_vibration(panel.seq, freq), atol=1e-9)
    panel.axis.value = "trolley"
    panel._building = True
    panel.prefill()
    panel._building = False
    assert panel.rows[0]["f"].value == pytest.approx(0.407, abs=1e-3)
    assert panel.rows[1]["use"].value is False


def test_apply_save_load(panel):
    panel.type.value = LABELS["zvd"]
    redraw(panel)
    panel.apply_axis.value = "bridge"
    panel._apply()
    live = panel.rt.shaper("bridge")
    assert live["times"] == pytest.approx(list(panel.seq.times))
    panel.name.value = "zvd-bridge"
    panel._save()
    assert panel.store.design("zvd-bridge")["params"]["type"] == "zvd"
    panel.type.value = LABELS["zv"]
    redraw(panel)
    panel.load_name.value = "zvd-bridge"
    panel._load()
    assert panel.type.value == "ZVD"


def test_infeasible_design_says_why(panel):
    panel.type.value = LABELS["sma"]
    # provably infeasible: the amplified mode is also suppressed (V = 0 and V >= V_a)
    panel.rows[1]["role"].value = "amplify"
    panel.rows[1]["f"].value = panel.rows[0]["f"].value
    panel.params["va"].value = 50.0
    redraw(panel)
    assert panel.result is None
    assert "SMA" in panel.error and "Cannot design" in panel.summary.content


def test_try_it_and_robustness(panel):
    redraw(panel)
    panel.try_d.value = 1.2
    panel._try()
    text = panel.try_text.content
    assert "unshaped" in text and "hook2" in text
    t, un, sh = (np.asarray(x) for x in panel.try_plot.data)
    tail = t > t[-1] - 10
    assert np.ptp(sh[tail]) < 0.05 * np.ptp(un[tail])  # the shaped move sways far less
    panel.rob_param.value = "payload_mass"
    panel.rob_low.value, panel.rob_high.value = 5.0, 100.0
    panel._robustness()
    x, *ys, vtol = (np.asarray(d) for d in panel.rob_plot.data)
    assert x[0] == 5.0 and x[-1] == 100.0
    assert min(ys[0]) < 1.0  # the design mass (7 kg) sits near V = 0
    # labelled: the parameter with its unit, V in %, the modes by name, V_tol drawn
    assert panel.rob_plot.axes[0]["label"] == "payload mass (kg)"
    assert "V (%)" in panel.rob_plot.axes[1]["label"]
    names = [s["label"].split()[0] for s in panel.rob_plot.series[1:4]]
    assert names == ["swing", "twist", "roll"] and panel.rob_plot.series[-1]["label"] == "V_tol %"
    assert np.all(vtol == 5.0)  # a ZV has no V_tol: the 5 % of the field
    assert not panel.rob_plot.series[4].get("show", True)  # no fourth bridge mode


def test_robustness_map_over_two_parameters(panel):
    """Two parameters: the tab draws the 2-D map for the design and for the axis' own
    shaper; its values are the modal analysis' V at those points."""
    from plant import axis_modes
    from shapers import residual_vibration

    redraw(panel)
    panel.rob_param.value, panel.rob_low.value, panel.rob_high.value = "payload_mass", 5.0, 70.0
    panel.rob_param_2.value = "cable_length"
    panel.rob_low_2.value, panel.rob_high_2.value = 1.0, 2.0
    panel._robustness()
    assert panel.rob_map.visible and panel.rob_map.image.shape[2] == 3
    m = panel.rob_maps["design"]
    grid = np.asarray(m["worst_v"])
    assert grid.shape == (15, 15)
    j, i = 4, 9
    L, mass = m["values_2"][j], m["values_1"][i]
    cfg = panel.rt.config.replace(payload_mass=mass, cable_length_1=L, cable_length_2=L)
    worst = max(float(residual_vibration(panel.seq, x.frequency_hz, x.damping_ratio))
                for x in axis_modes(cfg, panel.axis.value))  # fmt: skip
    assert grid[j, i] == pytest.approx(worst, rel=1e-9)
    assert np.asarray(panel.rob_maps["active"]["worst_v"]).shape == (15, 15)
    panel.rob_param_2.value = "payload_mass"  # the same parameter twice: said, not drawn
    panel._robustness()
    assert "must differ" in panel.io_text.content and not panel.rob_map.visible


def test_recommend_lists_the_candidates_and_applies_the_marked_one(panel):
    """The Recommend folder: the candidates over +/- 10 % of the crane's bridge modes now;
    the marked one holds V_tol over every band (V summed again here) and is the shortest
    that does; one click puts it on the axis."""
    from shapers import residual_vibration

    rec = panel.recommend
    rec.uncertainty.value, rec.vtol.value = 10.0, 5.0
    rec.recommend()
    out = rec.result
    assert out is not None and not rec.apply.disabled
    best = out["recommended"]
    assert f"**{best['type']} (recommended)**" in rec.table.content

    def worst(c) -> float:
        seq = ImpulseSequence(c["times"], c["amplitudes"])
        return max(float(np.max(residual_vibration(seq, np.linspace(lo, hi, 1001))))
                   for lo, hi in out["bands_hz"])  # fmt: skip

    holding = [c for c in out["candidates"] if "error" not in c and worst(c) <= 0.0501]
    assert best["duration_s"] == min(c["duration_s"] for c in holding)
    # the comparison plot: a line per candidate, its legend read from its own impulses
    # and the residual sum, the recommended one bold; each curve the closed sum
    data = [np.asarray(d) for d in rec.plot.data]
    by_label = {s["label"].split(",")[0]: (k, s) for k, s in enumerate(rec.plot.series)}
    for c in out["candidates"]:
        if "error" in c:
            continue
        k, s = by_label[LABELS[c["type"]]]
        n, dur = len(c["times"]), c["times"][-1]
        assert f"{n} imp, {dur:.2f} s, worst V {100 * worst(c):.1f} %" in s["label"]
        assert f"BCB residual {1e3 * c['residual_pp_m']:.2g} mm" in s["label"]
        seq = ImpulseSequence(c["times"], c["amplitudes"])
        np.testing.assert_allclose(data[k], 100 * residual_vibration(seq, data[0]), atol=1e-9)
        assert ("dh-best" in s.get("class", "")) == (c["type"] == best["type"])
    # one click on any candidate installs it
    other = next(c for c in out["candidates"] if "error" not in c and c["type"] != best["type"])
    rec.apply_candidate(LABELS[other["type"]])
    assert panel.rt.shaper("bridge")["times"] == pytest.approx(other["times"])
    rec.apply_best()
    sh = panel.rt.shaper("bridge")
    assert sh["times"] == pytest.approx(best["times"]) and not sh["follow"]
    assert put_back_installs_the_same(panel, "bridge")["design"][0]["type"] == best["type"]


def put_back_installs_the_same(panel, axis: str) -> dict:
    """GET the axis' shaper over REST, PUT its spec back, GET again: the same impulses,
    bit for bit (the spec is designed again from scratch, in a design child)."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from fastapi.testclient import TestClient
    from app.api import create_app

    panel.rt.steady()  # at rest: a shaper changes only there
    with TestClient(create_app(panel.rt, store=panel.store)) as client:
        before = client.get(f"/api/shapers/{axis}").json()
        assert before["spec"] is not None and before["design"], before["label"]
        client.put(f"/api/shapers/{axis}", json={"spec": "zv:1.7"}).raise_for_status()
        r = client.put(f"/api/shapers/{axis}", json={"spec": before["spec"]})
        assert r.status_code == 200, r.text
        after = client.get(f"/api/shapers/{axis}").json()
    assert after["times"] == before["times"] and after["amplitudes"] == before["amplitudes"]
    assert after["spec"] == before["spec"] and after["design"] == before["design"]
    return after


@pytest.mark.parametrize("kind", ["si", "sma"])
def test_a_panel_design_applied_reads_back_as_a_spec_that_installs_it(panel, kind):
    """The optimized designs (an LP, a constrained search) too: what GET names is what
    PUT installs. Impulses given as such have no spec, and GET says so."""
    panel.type.value = LABELS[kind]
    redraw(panel)
    panel.apply_axis.value = "bridge"
    panel._apply()
    assert panel.rt.shaper("bridge")["times"] == pytest.approx(list(panel.seq.times))
    design = put_back_installs_the_same(panel, "bridge")["design"]
    assert [d["type"] for d in design] == [kind]
    assert [m["frequency_hz"] for m in design[0]["modes"]] == [
        m.frequency_hz for m in panel.request().modes if m.include
    ]
    panel.rt.set_shaper("bridge", ImpulseSequence([0, 1.0], [0.5, 0.5]), None, True)
    sh = panel.rt.shaper("bridge")
    assert sh["spec"] is None and sh["design"] is None and sh["label"] == "custom"


def test_the_curve_shows_vtol_bands_and_modes_and_blanks_when_infeasible(panel):
    """An SI design: the V_tol line at the request's V_tol, the SI ranges shaded over the
    whole height exactly where its ranges are, the 5 % band where V <= 5 % around the
    first mode, and one spike per bridge mode (the trolley's not among them), named by
    its shape, at its frequency; an infeasible design leaves no curve."""
    from shapers import residual_vibration

    panel.type.value = LABELS["si"]
    panel.params["vtol"].value = 5.0  # percent in the panel
    redraw(panel)
    f, v, _cmp, _tot, *spikes, vtol, si, five, spec = (np.asarray(d) for d in panel.plot.data)
    assert len(spikes) == 4
    top = max(100.0, v.max())
    assert np.all(spec == 0)  # no identification has run
    assert np.allclose(vtol, 5.0)
    for lo, hi, _ in panel.result["ranges"]:
        inside = (f >= lo) & (f <= hi)
        assert inside.any() and np.all(si[inside] == top)
        assert np.all(v[inside] <= 5.0 + 1e-6)  # the SI holds there: V summed by the design
    assert np.all(si[~np.any([(f >= lo) & (f <= hi) for lo, hi, _ in panel.result["ranges"]],
                             axis=0)] == 0)  # fmt: skip
    band = five > 0
    v_here = 100 * residual_vibration(panel.seq, f[band])
    assert band.any() and np.all(v_here <= 5.0 + 1e-6)
    bridge = [m.frequency_hz for m in axis_modes(panel.rt.config, "bridge")]
    assert len(bridge) == 3
    for spike, hz in zip(spikes, bridge):
        assert np.count_nonzero(spike) == 1 and spike.max() == top
        assert abs(f[np.argmax(spike)] - hz) <= 0.5 * (f[1] - f[0]) + 1e-12
    assert np.count_nonzero(spikes[3]) == 0  # the trolley's 0.407 Hz is not drawn here
    labels = [s["label"] for s in panel.plot.series[4:7]]
    assert [lab.split()[0] for lab in labels] == ["swing", "twist", "roll"]
    assert [float(lab.split()[1]) for lab in labels] == pytest.approx(bridge, abs=5e-4)
    assert "dh-unused" in panel.plot.series[7]["class"]  # a fourth row hidden
    # now one the optimizer cannot meet: V_tol 0.1 % over wide bands
    panel.params["vtol"].value = 0.1
    panel.params["insensitivity"].value = 30.0
    redraw(panel)
    assert panel.seq is None and "Cannot design" in panel.summary.content
    assert all(np.all(np.asarray(d) == 0) for d in panel.plot.data[1:])


def test_the_si_bands_legend_row_shows_only_for_a_design_with_bands(panel):
    """SI's ranges are shaded and named in the legend; a ZV or an SMA has no ranges, so
    its legend has no empty 'SI bands' row (hidden and not drawn), and its band row
    draws nothing."""

    def bands_row() -> tuple[dict, np.ndarray]:
        i = [s["label"] for s in panel.plot.series].index("SI bands")
        return panel.plot.series[i], np.asarray(panel.plot.data[i])

    for kind, has_bands in (("zv", False), ("si", True), ("sma", False), ("si", True)):
        panel.type.value = LABELS[kind]
        redraw(panel)
        row, drawn = bands_row()
        assert ("dh-unused" in row.get("class", "")) is not has_bands, kind
        assert row.get("show", True) is has_bands, kind
        assert bool(np.any(drawn > 0)) is has_bands, kind


def test_a_finished_identification_overlays_its_spectrum_and_log_f_drops_zero(tmp_path):
    """The last identification run's spectrum (both hooks, % of its peak) rides on the
    curve's second axis, its peak where the recorded swing's frequency is; the log axis
    starts at the first positive frequency."""
    from types import SimpleNamespace

    from app.sysid.live import LiveRuns
    from app.viser import sensitivity_plot as sens

    server = viser.ViserServer(port=0, verbose=False)
    rt = Runtime()
    runs = LiveRuns(rt)
    p = DesignPanel(server, rt, Store(tmp_path), sysid=runs)
    try:
        redraw(p)
        t = np.arange(0, 40, 1 / 30)
        f0 = 0.62  # Hz, not a plant mode: the peak must come from the record
        rec = {"t": t, "y1": np.sin(2 * np.pi * f0 * t), "y2": 0.5 * np.sin(2 * np.pi * f0 * t),
               "shaper": None}  # fmt: skip
        # a later, shaped run swings at another frequency: the overlay is not its spectrum
        shaped = {"t": t, "y1": np.sin(2 * np.pi * 1.1 * t), "y2": 0 * t,
                  "shaper": ImpulseSequence([0, 0.8], [0.5, 0.5])}  # fmt: skip
        run = SimpleNamespace(busy=False, state="done", records=[rec, shaped],
                              s=SimpleNamespace(axis="bridge"))  # fmt: skip
        for fn in runs.listeners:  # what LiveRuns tells every listener at a run's end
            fn(run)
        p.wait_drawn(timeout=30)
        data = [np.asarray(d) for d in p.plot.data]
        f, spec = data[0], data[sens.N_SERIES]  # the last series
        assert p.plot.series[-1]["label"] == sens.SPECTRUM_LABEL
        assert len(p.plot.axes) == 3  # its axis only now there is a spectrum
        assert abs(f[np.argmax(spec)] - f0) <= 0.01  # the grid is 0.005 Hz
        assert spec.max() == pytest.approx(100.0, abs=2.0)
        p.log_f.value = True
        redraw(p)
        assert p.plot.scales["x"]["distr"] == 3
        f_log = np.asarray(p.plot.data[0])
        assert f_log[0] > 0 and len(f_log) == len(f) - 1  # only f = 0 left out
        # the log axis spans the data, not whole decades around it
        assert p.plot.scales["x"]["range"] == [f_log[0], f_log[-1]]
        p.log_v.value = True
        redraw(p)
        assert p.plot.scales["y"]["distr"] == 3
        v_log = [np.asarray(d) for d in p.plot.data[1 : sens.N_SERIES]]
        assert min(float(d.min()) for d in v_log) == sens.FLOOR_PCT  # nothing at log(0)
    finally:
        p.close()
        server.stop()


def test_the_plant_modes_and_the_active_curve_follow_the_crane(panel):
    """The V at the plant's modes is at the crane's modes as they are now (the owner's,
    so a changed crane gives new ones: checked against an independent modal analysis),
    and the dashed comparison is the active shaper's own V on the design's grid."""
    from shapers import residual_vibration

    redraw(panel)
    at = [m["frequency_hz"] for m in panel.result["v_at_plant_modes"]]
    assert at == pytest.approx([m.frequency_hz for m in axis_modes(panel.rt.config, "bridge")])
    longer = panel.rt.config.replace(cable_length_1=2.0, cable_length_2=2.0)
    panel.rt.set_config(longer)
    redraw(panel)
    now = [m["frequency_hz"] for m in panel.result["v_at_plant_modes"]]
    assert now == pytest.approx([m.frequency_hz for m in axis_modes(longer, "bridge")])
    assert now[0] < at[0] * 0.95  # longer cables, a slower swing: not the old analysis
    active = panel.rt.shaper("bridge")
    f, _v, cmp = (np.asarray(d) for d in panel.plot.data[:3])
    seq = ImpulseSequence(active["times"], active["amplitudes"])
    np.testing.assert_allclose(cmp, 100 * residual_vibration(seq, f), atol=1e-9)
