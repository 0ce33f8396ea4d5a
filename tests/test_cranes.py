"""Issue 32: `dualhoist serve --cranes 3`, the real server: three stations in one
process. A press or an e-stop reaches its own crane only, each crane has its own study
session, and their trials land in the one database with their crane."""

from __future__ import annotations

import json
import time
import urllib.error
import urllib.request

import pytest
from serving import start_serve, stop_serve


@pytest.fixture(scope="module")
def three(tmp_path_factory):
    proc, urls = start_serve(tmp_path_factory.mktemp("cranes"), "--cranes", "3")
    yield urls
    stop_serve(proc)


def call(urls: dict, path: str, body: dict | None = None) -> dict:
    req = urllib.request.Request(
        urls["api"] + path,
        data=None if body is None else json.dumps(body).encode(),
        headers={"content-type": "application/json"},
        method="POST" if body is not None else "GET",
    )
    try:
        with urllib.request.urlopen(req, timeout=30) as r:
            return json.loads(r.read())
    except urllib.error.HTTPError as exc:
        exc.detail = json.loads(exc.read() or b"{}").get("detail")
        exc.msg = f"{exc.msg}: {exc.detail}"  # the server's reason, in the failure
        raise


def until_true(cond, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not cond():
        assert time.monotonic() < deadline, f"timed out after {timeout:g} s waiting for {what}"
        time.sleep(0.02)


def crane_path(i: int, path: str) -> str:
    return path if i == 1 else f"/api/cranes/{i}{path.removeprefix('/api')}"


def bridge(urls: dict, i: int) -> dict:
    return call(urls, crane_path(i, "/api/state"))["axes"]["bridge"]


def test_each_crane_runs_its_own_session_and_their_trials_share_one_database(three):
    # (first in the module: a trial is loaded with the crane at rest, as it starts)
    ids = {}
    for i, who in ((1, "A1"), (2, "B2")):
        s = call(three, crane_path(i, "/api/study/session"),
                 {"protocol": "cbo", "participant": who, "seed": i, "practice_s": 0.5})  # fmt: skip
        ids[i] = s["study_id"]
        call(three, crane_path(i, "/api/study/session/next"), {})  # a trial on each...
        press = {"axis": "bridge", "direction": 1, "hold_s": 0.3}
        call(three, crane_path(i, "/api/pendant/press"), press)  # ...stored as it starts
    try:
        until_true(lambda: len(call(three, "/api/trials")["trials"]) >= 2, 30, "two trials")
        for i in (1, 2):  # two sessions at once: each crane's own
            assert call(three, crane_path(i, "/api/study/session"))["study_id"] == ids[i]
        rows = call(three, "/api/trials")["trials"]  # crane 1's API reads the one database...
        assert rows == call(three, "/api/cranes/2/trials")["trials"]  # ...as crane 2's does
        by_study = {r["study_id"]: r for r in rows}
        assert by_study[ids[1]]["crane"] == 1 and by_study[ids[1]]["participant_id"] == "A1"
        assert by_study[ids[2]]["crane"] == 2 and by_study[ids[2]]["participant_id"] == "B2"
    finally:
        for i in (1, 2):
            call(three, crane_path(i, "/api/study/session/end"), {})


def test_a_press_moves_its_own_crane_and_an_estop_stops_its_own(three):
    until_true(lambda: all(bridge(three, i)["velocity"] == 0 for i in (1, 2, 3)), 30, "rest")
    start = {i: bridge(three, i)["position"] for i in (1, 2, 3)}
    call(three, "/api/cranes/2/pendant/press", {"axis": "bridge", "direction": 1, "hold_s": 2})
    until_true(lambda: bridge(three, 2)["position"] > start[2] + 0.05, 30, "crane 2 moving")
    for i in (1, 3):  # the others never moved
        b = bridge(three, i)
        assert b["velocity"] == 0.0 and b["position"] == start[i], i
    call(three, "/api/cranes/2/pendant/release", {})
    call(three, "/api/cranes/3/pendant/estop", {})
    latched = {i: call(three, crane_path(i, "/api/pendant"))["estop"] for i in (1, 2, 3)}
    assert latched == {1: False, 2: False, 3: True}
    call(three, "/api/cranes/3/pendant/reset", {})
    assert call(three, "/api/cranes/3/pendant")["estop"] is False
    # a crane past the last is a 404 that says how many there are
    with pytest.raises(urllib.error.HTTPError) as err:
        call(three, "/api/cranes/4/state")
    assert err.value.code == 404 and "1-3" in err.value.detail


REAL_TIME = 0.98  # the bar, over WINDOW_S with every crane driven
WINDOW_S = 30.0
LEG_S = 5.0  # each leg of the back-and-forth: 5 s at <= 0.33 m/s stays on the runway


def test_three_driven_cranes_each_keep_real_time_over_30_s(three):
    """Each crane's simulated clock (its physics thread's own steps at 1 kHz) against
    the wall clock, the three bridges driven back and forth at once. The physics
    catches up any lag under a quarter second and skips a longer one, so a factor
    under 0.98 is a crane that fell a quarter second behind at least twice."""

    def clock(i: int) -> tuple[float, float]:
        return call(three, crane_path(i, "/api/state"))["time"], time.monotonic()

    start = {i: clock(i) for i in (1, 2, 3)}
    end = time.monotonic() + WINDOW_S
    direction = 1
    while time.monotonic() < end:  # the measurement window: the holds renewed each second
        leg_end = min(end, time.monotonic() + LEG_S)
        while time.monotonic() < leg_end:
            for i in (1, 2, 3):
                press = {"axis": "bridge", "direction": direction, "hold_s": 2.0}
                call(three, crane_path(i, "/api/pendant/press"), press)
            time.sleep(1.0)
        direction = -direction
    stop = {i: clock(i) for i in (1, 2, 3)}
    for i in (1, 2, 3):
        call(three, crane_path(i, "/api/pendant/release"), {})
    factors = {i: (stop[i][0] - start[i][0]) / (stop[i][1] - start[i][1]) for i in (1, 2, 3)}
    assert all(f >= REAL_TIME for f in factors.values()), factors
    assert all(f <= 1.01 for f in factors.values()), factors  # real time, not faster


def test_health_counts_the_pages_open_on_each_crane(three):
    """A page opened on crane 2's scene is crane 2's alone; closing it ends the count."""
    from urllib.parse import urlparse

    from viser_page import open_page

    def pages() -> dict[int, int]:
        return {i: call(three, crane_path(i, "/api/health"))["pages"] for i in (1, 2, 3)}

    until_true(lambda: pages() == {1: 0, 2: 0, 3: 0}, 30, "no page open")
    port = urlparse(call(three, "/api/cranes/2/health")["viser"]).port
    with open_page(port):
        until_true(lambda: pages() == {1: 0, 2: 1, 3: 0}, 60, "crane 2's page")
    until_true(lambda: pages() == {1: 0, 2: 0, 3: 0}, 30, "the page closed")
