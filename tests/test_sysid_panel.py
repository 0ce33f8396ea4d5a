"""The Identify tab's actions on a real (headless) viser server and runtime."""

import numpy as np
import pytest
import viser

from app.live.runtime import Runtime
from app.sysid.live import LiveRuns
from app.viser.identify_panel import IdentifyPanel
from plant import axis_modes


@pytest.fixture
def panel():
    server = viser.ViserServer(port=0, verbose=False)
    rt = Runtime()  # not started: the run advances the crane itself
    p = IdentifyPanel(server, rt, LiveRuns(rt))
    yield p
    server.stop()


def wait_done(p: IdentifyPanel, timeout: float = 120) -> None:
    p.run.join(timeout)  # the run's own thread ends with the run
    assert not p.run.busy, f"the run did not end within {timeout:g} s"


def test_bad_settings_say_why_and_start_nothing(panel):
    panel.distance.value = 7.9  # from x = 2 m on a 10 m runway: does not fit
    panel.begin()
    assert panel.run is None
    assert "Cannot start" in panel.status.content and "does not fit" in panel.status.content


def test_run_fills_tables_and_applies_identified_shaper(panel):
    panel.record.value = 20.0
    events = []
    panel.rt.subscribe(lambda e: e.kind == "sysid" and events.append(e))
    panel.begin()
    assert panel.start.disabled  # one run at a time
    wait_done(panel)
    rt = panel.rt
    # the run's states went out on the runtime's event bus, ending with "done"
    assert events and events[-1].state == "done" and "modes" in events[-1].message
    assert panel.run.state == "done", panel.run.message
    assert not panel.start.disabled and not panel.apply.disabled
    assert panel.status.content.startswith("**Done.**")
    # every bridge mode of the modal analysis is in the table, within 1 %
    for m in axis_modes(rt.config, "bridge"):
        got = [x["frequency_hz"] for x in panel.run.ident.modes]
        assert min(abs(g - m.frequency_hz) / m.frequency_hz for g in got) < 0.01
        assert f"{m.frequency_hz:.4f}" in panel.modes_text.content  # the model column
    assert tuple(panel.show_run.options) == (
        "latest", *[str(i + 1) for i in range(len(panel.run.records))]
    )  # fmt: skip
    panel.apply_shaper()
    sh = rt.shaper("bridge")
    assert len(sh["times"]) == 2 ** len(panel.run.ident.modes)  # convolved ZVs
    # what the applied shaper does: no residual at any identified mode (SPEC sum, here)
    t, a = np.asarray(sh["times"]), np.asarray(sh["amplitudes"])
    for m in panel.run.ident.modes:  # at the identified frequency and damping
        z = max(0.0, m["damping_ratio"] or 0.0)
        w = 2 * np.pi * m["frequency_hz"]
        e = np.exp(z * w * (t - t[-1]) + 1j * w * np.sqrt(1 - z * z) * t)
        assert abs(np.sum(a * e)) < 1e-9


def test_uploaded_records_show_modes_and_the_next_shaper(panel):
    """The tab's upload (one CSV per run): the answer is the REST answer, and a bad file
    is refused with its reason and not kept."""
    from lab_records import BAD, GOOD, MODES

    sec = panel.records
    sec.add("lab1.csv", GOOD)
    out = panel.runs.records_result
    assert len(out["modes"]) == 3
    for m, (f, _, _) in zip(out["modes"], MODES):
        assert abs(m["frequency_hz"] - f) / f < 0.005
    assert out["next_shaper"] in sec.text.content and "lab1.csv" in sec.text.content
    sec.add("bad.csv", BAD["no header"][0])
    assert "Not added" in sec.text.content and "no header row" in sec.text.content
    assert [n for n, _ in sec.files] == ["lab1.csv"]
