"""The viser Study tab on a real (headless) viser server, driven like an experimenter."""

import time

import pytest
import viser

from app.live.runtime import Runtime
from app.storage import Store
from app.viser.scene import CraneScene
from app.viser.study_panel import StudyPanel


@pytest.fixture
def panel(tmp_path):
    server = viser.ViserServer(port=0, verbose=False)
    rt = Runtime()
    p = StudyPanel(server, rt, Store(tmp_path), CraneScene(server, rt.config))
    yield p
    server.stop()


def test_session_trial_runs_and_is_stored(panel):
    panel.participant.value = "P07"
    panel.protocol.value = "mbo"
    panel._new_session()
    assert "practice" in panel.status.content and "hidden" in panel.status.content  # blind
    panel._start_trial()
    rt = panel.rt
    assert rt.config.payload_length == 2.4 and rt.config.damping  # the study crane
    assert rt.pendant.mode == "step"
    rt.pendant.press("bridge", 1, source="viser:test")  # the participant pushes once
    t0 = time.time()
    while panel.monitor.state != "done" and rt.sim_time < 120:
        rt.advance(0.5)
    deadline = time.time() + 5
    while panel.index == 0 and time.time() < deadline:
        time.sleep(0.05)  # the finish hands over to a thread
    rows = panel.store.trials(panel.study_id)
    assert len(rows) == 1 and rows[0]["status"] == "done" and rows[0]["participant_id"] == "P07"
    assert rows[0]["practice"] == 1 and rows[0]["button_pushes"] == 1
    assert panel.index == 1 and "Last trial: **done**" in panel.results.content
    assert time.time() - t0 < 60


def test_abort_marks_trial_aborted(panel):
    panel._new_session()
    panel._start_trial()
    panel.rt.pendant.press("bridge", 1, source="viser:test")
    panel.rt.advance(1.0)
    panel._abort()
    panel.rt.advance(0.1)
    rows = panel.store.trials(panel.study_id)
    assert rows[-1]["status"] == "aborted"
    assert rows[-1]["details"]["reason"] == "aborted by the experimenter"
