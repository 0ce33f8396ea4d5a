"""The dead man counts the client's silence, not the server's stalls (issue 27, item 8).

A pendant-page client holds the bridge over the websocket and heartbeats every 100 ms.
The server's event loop is then blocked (as a blocking call or a long garbage collection
would block it): the heartbeats queue unread. With the loop watching itself
(app.api.loop_watch) the hold survives a stall of up to 1 s; past SERVER_STALL_S it still
lapses, and a client that really goes silent loses its hold within its lease."""

from __future__ import annotations

import asyncio
import http.client
import json
import threading
import time

import pytest
import uvicorn
import websockets

from app.api import create_app, loop_watch
from app.api.loop_watch import CATCH_UP_S, WATCH_S
from app.cli.serve import listen_socket
from app.infra.storage import Store
from app.live.limits import REST_LEASE_S, SERVER_STALL_S, WS_LEASE_S
from app.live.runtime import Runtime

HEARTBEAT_S = 0.1


class Client:
    """A pendant page in its own thread: holds the bridge, heartbeats every HEARTBEAT_S
    until `silent` is set (then says nothing, the connection still open), reads what
    the server streams."""

    def __init__(self, port: int) -> None:
        self.port = port
        self.silent, self.closed = threading.Event(), threading.Event()
        self.last = time.monotonic()  # the last heartbeat sent
        self.thread = threading.Thread(target=lambda: asyncio.run(self._run()), daemon=True)
        self.thread.start()

    async def _run(self) -> None:
        async with websockets.connect(f"ws://127.0.0.1:{self.port}/api/stream") as ws:
            reader = asyncio.create_task(self._drain(ws))
            await ws.send(json.dumps({"type": "press", "axis": "bridge", "direction": 1}))
            while not self.silent.is_set():
                await asyncio.sleep(HEARTBEAT_S)
                await ws.send('{"type": "heartbeat"}')
                self.last = time.monotonic()
            while not self.closed.is_set():
                await asyncio.sleep(0.02)
            reader.cancel()

    @staticmethod
    async def _drain(ws) -> None:
        async for _ in ws:
            pass

    def end(self) -> None:
        self.silent.set()
        self.closed.set()
        self.thread.join(timeout=5)


@pytest.fixture
def idle_watch(monkeypatch):
    """An idle watch that would look only every 30 s: only a press can wake it."""
    monkeypatch.setattr(loop_watch, "IDLE_WATCH_S", 30.0)


@pytest.fixture
def runtime() -> Runtime:
    return Runtime()


@pytest.fixture
def served(tmp_path, runtime):
    """The real app on uvicorn (as `dualhoist serve` runs it, the loop watch on), plus a
    route that blocks its event loop for `seconds`: the stall."""
    rt = runtime
    app = create_app(rt, store=Store(tmp_path), watch_loop=True)

    @app.get("/test/stall")
    async def stall(seconds: float) -> dict:
        time.sleep(seconds)  # blocks the loop: the client's heartbeats wait unread
        return {}

    lapses: list[float] = []  # when each dead-man stop was logged
    rt.subscribe_pendant(lambda e: e.action == "deadman" and lapses.append(time.monotonic()))
    sock = listen_socket("127.0.0.1", 0)
    server = uvicorn.Server(uvicorn.Config(app, log_level="warning"))
    threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True).start()
    rt.start()
    deadline = time.monotonic() + 20
    while not server.started:
        assert time.monotonic() < deadline
        time.sleep(0.02)
    try:
        yield rt, sock.getsockname()[1], lapses
    finally:
        server.should_exit = True
        rt.stop()


def _stall(port: int, seconds: float) -> None:
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
    conn.request("GET", f"/test/stall?seconds={seconds}")
    assert conn.getresponse().status == 200
    conn.close()


def _wait_for_a_lapse(lapses: list[float]) -> None:
    deadline = time.monotonic() + 5
    while not lapses:
        assert time.monotonic() < deadline, "a silent client kept its hold"
        time.sleep(0.01)


def _holding(rt: Runtime, port: int) -> Client:
    client = Client(port)
    deadline = time.monotonic() + 10
    while not rt.drive("bridge").velocity > 0:  # the physics thread has taken the press
        assert time.monotonic() < deadline, "the press never moved the bridge"
        time.sleep(0.01)
    return client


@pytest.mark.parametrize("stall_s", [0.8, 0.95])
def test_a_heartbeating_hold_survives_a_server_stall_of_up_to_1_s(served, stall_s):
    rt, port, lapses = served
    client = _holding(rt, port)
    try:
        assert stall_s > WS_LEASE_S  # long enough that the lease alone would lapse
        _stall(port, stall_s)
        t_end = time.monotonic() + 0.5  # heartbeats go on after the stall
        while time.monotonic() < t_end:
            assert "bridge+1" in rt.pendant_state().held, [
                (e.action, e.detail) for e in rt.pendant_log()]  # fmt: skip
            time.sleep(0.02)
        assert lapses == []
        # the client goes silent: its hold lapses within its lease, plus what the watch
        # may wait (a late wake under load is a stall: CATCH_UP_S, then its next wake)
        client.silent.set()
        _wait_for_a_lapse(lapses)
        assert lapses[0] - client.last <= WS_LEASE_S + CATCH_UP_S + 2 * WATCH_S + 0.1
    finally:
        client.end()


def test_past_the_stall_bound_the_hold_lapses_anyway(served):
    rt, port, lapses = served
    client = _holding(rt, port)
    try:
        t0 = time.monotonic()
        _stall(port, SERVER_STALL_S + 1.0)
        assert lapses, "a hold outlived a 2 s stall"
        # at most its lease and the stall bound past the last renewal the loop read
        assert lapses[0] - t0 <= WS_LEASE_S + SERVER_STALL_S + 0.25
    finally:
        client.end()


def test_a_press_wakes_the_idle_watch_so_a_silent_client_lapses_on_its_lease(idle_watch, served):
    """Issue 32: with no ws or REST hold the watch looks only every IDLE_WATCH_S (30 s
    here). A press must wake it, or a client that then goes silent keeps its hold to
    the stall bound (lease + SERVER_STALL_S, 1.5 s) instead of its lease."""
    rt, port, lapses = served
    assert not rt.held_by(*loop_watch.KINDS)
    client = _holding(rt, port)
    try:
        client.silent.set()
        _wait_for_a_lapse(lapses)
        assert lapses[0] - client.last <= WS_LEASE_S + CATCH_UP_S + 2 * WATCH_S + 0.1
        assert not rt.held_by(*loop_watch.KINDS)
    finally:
        client.end()


@pytest.fixture
def press_in_the_look(monkeypatch, runtime):
    """A REST press that lands during the watch's first look (after it read that no hold
    was in force, before it went to sleep): the race the wake must cover. (This test's
    runtime alone: an earlier test's server may still be winding down.)"""
    real, pressed = runtime.held_by, []

    def held_by(*kinds: str) -> bool:
        out = real(*kinds)
        if not pressed:
            runtime.press("bridge", 1, source="rest")  # a REST lease, never renewed
            pressed.append(time.monotonic())
        return out

    monkeypatch.setattr(runtime, "held_by", held_by)
    return pressed


def test_a_press_during_the_watch_s_look_still_wakes_it(idle_watch, press_in_the_look, served):
    rt, port, lapses = served
    _wait_for_a_lapse(lapses)
    assert lapses[0] - press_in_the_look[0] <= REST_LEASE_S + CATCH_UP_S + 2 * WATCH_S + 0.1
