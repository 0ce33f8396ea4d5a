"""Every trial replays (issue 26): its motion record is stored with its events, equals the
live crane's state history over the trial, comes back over REST as CSV and Parquet,
replays in the 3D scene sample for sample, and becomes a .viser recording."""

import io
import subprocess
import sys

import msgspec
import numpy as np
import pyarrow.parquet as pq
import pytest
import viser
import zstandard
from fastapi.testclient import TestClient
from scenarios import recorded_trial

from app.api import create_app
from app.live.limits import OBSERVE_S
from app.live.record import BYTES_PER_ROW, RCOL, RECORD_COLUMNS, unpack
from app.live.runtime import COLUMN, Runtime
from app.viser.replay import ReplayPanel
from app.viser.scene import CraneScene

STEP = 0.02  # s: the test advances in observer steps, so a snapshot comes at each look


@pytest.fixture(scope="module")
def trial(tmp_path_factory):
    """One MBO practice trial driven to its end headless (trolley leg, then bridge)."""
    data = tmp_path_factory.mktemp("rec")
    rt, store, row = recorded_trial(data, STEP)
    assert row["status"] == "done"
    return rt, store, row, data


def test_the_record_is_stored_bounded_and_is_the_live_history(trial):
    rt, store, row, _ = trial
    cols, n, data = store.record(row["id"])
    rec = unpack(data)
    assert cols == list(RECORD_COLUMNS) and rec.shape == (n, len(RECORD_COLUMNS))
    assert n == row["details"]["record_rows"] and n > 100
    t = rec[:, RCOL["t"]]
    np.testing.assert_allclose(np.diff(t), OBSERVE_S, atol=1e-9)  # one row per look
    # bounded: never more than its raw float64 size (60 s: 60 / OBSERVE_S rows)
    assert len(data) <= n * BYTES_PER_ROW + 64
    # the live crane's state history over the trial: the same state at the same times
    hist = rt.history()
    k = np.searchsorted(hist[:, COLUMN["t"]], t - 1e-9)
    assert np.all(np.abs(hist[k, COLUMN["t"]] - t) < 1e-9)
    for name in ("phi_1", "phi_2", "theta_1", "theta_2"):
        np.testing.assert_allclose(np.degrees(rec[:, RCOL[name]]), hist[k, COLUMN[f"{name}_deg"]],
                                   rtol=0, atol=1e-12)  # fmt: skip
    for ch in ("bridge", "trolley_1", "trolley_2", "hoist_1", "hoist_2"):
        np.testing.assert_allclose(rec[:, RCOL[f"{ch}_m_s"]], hist[k, COLUMN[f"{ch}_v"]],
                                   rtol=0, atol=1e-12)  # fmt: skip
    # the bridge leg as driven: the drive went the step distance
    x = rec[:, RCOL["bridge_m"]]
    assert x[-1] - x[0] == pytest.approx(1.1, abs=1e-6)  # MBO practice: the first L_x


def test_the_record_over_rest_as_csv_and_parquet(trial):
    rt, store, row, _ = trial
    rec = unpack(store.record(row["id"])[2])
    with TestClient(create_app(Runtime(), store=store)) as c:
        r = c.get(f"/api/trials/{row['id']}/record")
        assert r.status_code == 200 and r.headers["content-type"].startswith("text/csv")
        csv = np.genfromtxt(io.StringIO(r.text), delimiter=",", names=True)
        assert list(csv.dtype.names) == list(RECORD_COLUMNS)
        np.testing.assert_array_equal(np.column_stack([csv[n] for n in RECORD_COLUMNS]), rec)
        r = c.get(f"/api/trials/{row['id']}/record?format=parquet")
        assert r.status_code == 200
        table = pq.read_table(io.BytesIO(r.content))
        np.testing.assert_array_equal(np.column_stack([table[n].to_numpy()
                                                       for n in RECORD_COLUMNS]), rec)  # fmt: skip
        assert c.get("/api/trials/999999/record").status_code == 404
        assert c.get(f"/api/trials/{row['id']}/record?format=xls").status_code == 422


def test_a_replay_puts_every_sample_in_the_scene(trial, tmp_path):
    rt, store, row, _ = trial
    rec = unpack(store.record(row["id"])[2])
    live = Runtime()
    server = viser.ViserServer(port=0, verbose=False)
    scene = CraneScene(server, live.config)
    panel = ReplayPanel(server.gui, live, store, scene, store.trials)
    try:
        panel.refresh()
        assert panel.pick.value.startswith(f"{row['id']}:")
        panel.begin(row["id"])
        assert live.paused and scene.replaying  # the live crane is held
        for i in range(rec.shape[0]):
            panel.show(i)
            r = rec[i]

            def at(*names: str, r=r) -> np.ndarray:
                return r[[RCOL[n] for n in names]]

            d = scene.drawn  # the pose the replay drew, as the scene was given it
            np.testing.assert_allclose(d["com"], at("com_x", "com_y", "com_z"), rtol=0, atol=1e-9)
            np.testing.assert_allclose(d["quat"], at("quat_w", "quat_x", "quat_y", "quat_z"),
                                       rtol=0, atol=1e-12)  # fmt: skip
            for j in (1, 2):
                hook = at(f"hook_{j}_x", f"hook_{j}_y", f"hook_{j}_z")
                top = at(f"top_{j}_x", f"top_{j}_y", f"top_{j}_z")
                np.testing.assert_allclose(d["hooks"][j - 1], hook, rtol=0, atol=1e-9)
                np.testing.assert_allclose(d["tops"][j - 1], top, rtol=0, atol=1e-9)
                # and the scene's nodes, within what is sent: float32, and a change
                # within SEND_EPS_M (or viser's np.allclose, rtol 1e-5) of the last is not
                np.testing.assert_allclose(scene.hook_positions()[j - 1], hook, rtol=0, atol=1e-4)
            np.testing.assert_allclose(scene.payload.position, d["com"], rtol=0, atol=1e-4)
        t = rec[:, RCOL["t"]] - rec[0, RCOL["t"]]
        panel.seek(float(t[40]) + 0.5 * OBSERVE_S)  # between two samples: the earlier one
        assert panel.index == 40
        panel.speed.value = "4x"
        panel.toggle()  # play from there to the end, then it stops by itself
        import time

        deadline = time.monotonic() + 60
        while panel.playing:
            assert time.monotonic() < deadline, "the replay never reached its end"
            time.sleep(0.02)
        assert panel.index == rec.shape[0] - 1
        panel.end()
        assert not live.paused and not scene.replaying
    finally:
        panel.close()
        server.stop()


def _decode_viser(data: bytes) -> dict:
    """viser's .viser format: zstd of [u64 msgpack length][msgpack][binary buffers]."""
    inner = zstandard.ZstdDecompressor().decompress(data[8:], max_output_size=1 << 30)
    n = int.from_bytes(inner[:8], "little")
    return msgspec.msgpack.decode(inner[8 : 8 + n])


def test_study_replay_writes_a_viser_recording_of_the_record(trial, tmp_path):
    rt, store, row, data_dir = trial
    rec = unpack(store.record(row["id"])[2])
    out = tmp_path / "t.viser"
    cmd = [sys.executable, "-m", "app.cli", "study", "replay", str(row["id"]),
           "--data-dir", str(data_dir), "--out", str(out)]  # fmt: skip
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    doc = _decode_viser(out.read_bytes())
    span = rec[-1, RCOL["t"]] - rec[0, RCOL["t"]]
    assert doc["durationSeconds"] == pytest.approx(span, abs=1e-9)
    # the payload's position, as the player will set it, at every sample's time
    moves = [(t, m) for t, m in doc["messages"]
             if m.get("name") == "/payload" and "position" in m.get("updates", m)]  # fmt: skip
    # viser drops a move within np.allclose of the last one: nearly every sample is sent
    assert len(moves) >= 0.95 * rec.shape[0]
    t_rel = rec[:, RCOL["t"]] - rec[0, RCOL["t"]]
    com = rec[:, [RCOL["com_x"], RCOL["com_y"], RCOL["com_z"]]]
    for t, m in moves:  # each at its sample's time, with that sample's position
        i = int(np.argmin(np.abs(t_rel - t)))
        assert abs(t_rel[i] - t) < 1e-9
        np.testing.assert_allclose(m.get("updates", m)["position"], com[i], rtol=0, atol=1e-9)
    assert moves[-1][0] == pytest.approx(span, abs=1e-9)
    bad = subprocess.run(cmd[:4] + ["999999", *cmd[5:]], capture_output=True, text=True,
                         timeout=300)  # fmt: skip
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "999999" in bad.stderr
