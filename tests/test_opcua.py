"""The crane over OPC UA (issue 31): `serve --opcua` read and driven by a plain asyncua
client, and the virtual PLC's drives and watchdog. Real servers, real sockets."""

from __future__ import annotations

import asyncio
import json
import os
import signal
import socket
import subprocess
import sys
import textwrap
import time
import urllib.request

import pytest
from asyncua import Client, ua
from serving import start_serve, stop_serve

from app.live.limits import MAX_HOLD_S, REST_LEASE_S
from app.opcua.names import NAMESPACE_URI
from app.opcua.security import PASSWORD_ENV
from app.opcua.virtual_plc import VirtualPlc
from plant import nominal

# one worker runs the module: its servers start once, not once per xdist worker
pytestmark = pytest.mark.xdist_group("opcua")
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
USER, PASSWORD = "operator", "s3cret-for-tests"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def api_get(urls: dict, path: str) -> dict:
    with urllib.request.urlopen(urls["api"] + path, timeout=10) as r:
        return json.loads(r.read())


async def until(cond, timeout: float, what: str) -> float:
    """Await cond() (a coroutine function) becoming true; the seconds it took."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if await cond():
            return time.monotonic() - t0
        await asyncio.sleep(0.01)
    raise AssertionError(f"timed out after {timeout:g} s waiting for {what}")


@pytest.fixture(scope="module")
def crane_opc(tmp_path_factory):
    """`dualhoist serve --opcua` with a user: the REST URLs and the OPC UA endpoint."""
    port = free_port()
    os.environ[PASSWORD_ENV] = PASSWORD
    try:
        proc, urls = start_serve(tmp_path_factory.mktemp("opc") / "data", "--opcua", str(port),
                                 "--opcua-user", USER)  # fmt: skip
    finally:
        del os.environ[PASSWORD_ENV]
    yield urls, f"opc.tcp://127.0.0.1:{port}/dualhoist/"
    stop_serve(proc)


def client(url: str, user: str | None = USER, password: str | None = PASSWORD) -> Client:
    c = Client(url, timeout=10)
    if user is not None:
        c.set_user(user)
        c.set_password(password)
    return c


async def node(c: Client, name: str):  # noqa: ANN201
    idx = await c.get_namespace_index(NAMESPACE_URI)
    return c.get_node(ua.NodeId(name, idx))


def press_args(axis: str, direction: int, lease_s: float = 0.0) -> tuple[ua.Variant, ...]:
    return (ua.Variant(axis, ua.VariantType.String), ua.Variant(direction, ua.VariantType.Int32),
            ua.Variant(lease_s, ua.VariantType.Double))  # fmt: skip


async def call(c: Client, method: str, *args: ua.Variant):  # noqa: ANN201
    crane = await node(c, "Crane")
    return await crane.call_method(await node(c, f"Crane.{method}"), *args)


def test_opcua_positions_equal_the_rest_state_and_a_subscription_runs_at_10_hz(crane_opc):
    urls, url = crane_opc

    async def main() -> tuple[dict, dict, int, float]:
        async with client(url) as c:
            ours = {dev: await (await node(c, f"{dev}.ActualPosition")).read_value()
                    for dev in ("Bridge", "Trolley1", "Trolley2", "Hoist1", "Hoist2")}  # fmt: skip
            lengths = await (await node(c, "Load.CableLengths")).read_value()
            state = api_get(urls, "/api/state")
            times: list[float] = []

            class Handler:
                def datachange_notification(self, n, val, data):  # noqa: ANN001
                    times.append(time.monotonic())

            sub = await c.create_subscription(50, Handler())
            await sub.subscribe_data_change(await node(c, "Crane.SimTime"))
            await until(lambda: _true(len(times) > 30), 10, "30 SimTime notifications")
            await sub.delete()
            span = times[-1] - times[1]
            return ours, state, len(times) - 2, span, lengths

    ours, state, n, span, lengths = asyncio.run(main())
    axes = state["axes"]
    # at rest the snapshot both read is the same; every axis by its own name
    assert ours["Bridge"] == pytest.approx(axes["bridge"]["position"], abs=1e-12)
    assert ours["Trolley1"] == pytest.approx(axes["trolley_1"]["position"], abs=1e-12)
    assert ours["Trolley2"] == pytest.approx(axes["trolley_2"]["position"], abs=1e-12)
    assert ours["Hoist1"] == pytest.approx(axes["hoist_1"]["position"], abs=1e-12)
    assert lengths == pytest.approx([axes["hoist_1"]["position"], axes["hoist_2"]["position"]])
    assert n / span >= 10.0  # notifications per second, from the first to the last


async def _true(x: bool) -> bool:
    return x


def test_an_opcua_press_moves_the_bridge_and_lapses_unrenewed(crane_opc):
    urls, url = crane_opc
    since = api_get(urls, "/api/pendant/events")["next"]

    async def main() -> tuple[float, float]:
        async with client(url) as c:
            x0 = await (await node(c, "Bridge.ActualPosition")).read_value()
            speed = await node(c, "Bridge.ActualSpeed")
            ok = await call(c, "Press", *press_args("bridge", 1, REST_LEASE_S))
            assert ok is True
            await until(lambda: _gt(speed, 0.05), 3, "the bridge to move")
            await until(lambda: _eq(speed, 0.0), 5, "the bridge to stop (no renewal)")
            x1 = await (await node(c, "Bridge.ActualPosition")).read_value()
            return x0, x1

    x0, x1 = asyncio.run(main())
    assert x1 > x0 + 0.01  # it went +x, as bridge +1 does
    events = api_get(urls, f"/api/pendant/events?since={since}")["events"]
    press = next(e for e in events if e["action"] == "press" and e["source"] == "opcua")
    lapse = next(e for e in events if e["action"] == "deadman" and e["source"] == "opcua")
    held = lapse["wall_time"] - press["wall_time"]  # the server's clock
    # an OPC UA hold is leased on the wall clock only: it goes one physics look after
    assert REST_LEASE_S <= held <= REST_LEASE_S + 0.25


def test_renew_keeps_an_opcua_hold_and_bad_arguments_are_refused(crane_opc):
    urls, url = crane_opc
    since = api_get(urls, "/api/pendant/events")["next"]

    async def main() -> tuple[float, str]:
        async with client(url) as c:
            speed = await node(c, "Bridge.ActualSpeed")
            await call(c, "Press", *press_args("bridge", -1))  # the default lease
            t0 = time.monotonic()
            while time.monotonic() - t0 < 4 * REST_LEASE_S:  # a heartbeat, as a PLC sends it
                await call(c, "Renew")
                await asyncio.sleep(0.1)
            held_speed = await speed.read_value()
            await call(c, "Release", ua.Variant("bridge", ua.VariantType.String))
            await until(lambda: _eq(speed, 0.0), 5, "the release")
            codes = []
            for args in (("sideways", 1), ("bridge", 2), ("bridge", 1, MAX_HOLD_S + 1),
                         ("bridge", 1, -0.5)):  # fmt: skip
                try:
                    await call(c, "Press", *press_args(*args))
                    codes.append("accepted")
                except ua.UaStatusCodeError as exc:
                    bad = exc.code == ua.StatusCodes.BadInvalidArgument
                    codes.append("invalid" if bad else str(exc))
            return held_speed, codes

    held_speed, codes = asyncio.run(main())
    assert held_speed < -0.1  # renewed past four leases: still moving, -x
    assert codes == ["invalid"] * 4  # an axis, a direction, a lease over the cap, below 0
    assert api_get(urls, "/api/state")["pendant"]["held"] == []  # none of them holds
    events = api_get(urls, f"/api/pendant/events?since={since}")["events"]
    refused = [e["detail"] for e in events if e["action"] == "refused" and e["source"] == "opcua"]
    assert len(refused) == 4 and "sideways" in refused[0]


def test_an_anonymous_or_wrong_password_session_is_refused(crane_opc):
    _, url = crane_opc

    async def attempt(user, password) -> bool:  # noqa: ANN001
        try:
            async with client(url, user, password) as c:
                await (await node(c, "Bridge.ActualPosition")).read_value()
            return True
        except Exception:  # noqa: BLE001 - refused, whichever way asyncua says it
            return False

    assert asyncio.run(attempt(None, None)) is False
    assert asyncio.run(attempt(USER, "wrong")) is False
    assert asyncio.run(attempt(USER, PASSWORD)) is True


def test_an_off_loopback_opcua_bind_without_credentials_is_refused(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != PASSWORD_ENV}
    r = subprocess.run(
        [sys.executable, "-m", "app.cli", "serve", "--host", "0.0.0.0", "--api-port", "0",
         "--viser-port", "0", "--data-dir", str(tmp_path), "--opcua", str(free_port())],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "credentials" in lines[0] and "0.0.0.0" in lines[0]
    assert not any(tmp_path.iterdir())  # refused before anything started (no database)


async def _gt(n, v: float) -> bool:  # noqa: ANN001
    return (await n.read_value()) > v


async def _eq(n, v: float) -> bool:  # noqa: ANN001
    return (await n.read_value()) == v


# -- the virtual PLC ------------------------------------------------------------------
@pytest.fixture()
def plc():
    p = VirtualPlc(nominal(), "127.0.0.1", free_port(), watchdog_s=0.3)
    p.start()
    yield p
    p.stop()


def test_a_virtual_plc_axis_follows_its_setpoint_within_its_limits(plc):
    lim = nominal().limits

    async def main() -> tuple[float, float, float]:
        async with Client(plc.url, timeout=10) as c:
            sp, counter = await node(c, "Bridge.SpeedSetpoint"), await node(c, "Watchdog.Counter")
            pos, speed = await node(c, "Bridge.ActualPosition"), await node(c, "Bridge.ActualSpeed")
            k = 0

            async def alive() -> None:
                nonlocal k
                k += 1
                await counter.write_value(ua.Variant(k, ua.VariantType.UInt32))

            await sp.write_value(ua.Variant(100.0, ua.VariantType.Double))  # far too fast
            top = 0.0
            t0 = time.monotonic()
            while time.monotonic() - t0 < 1.5:
                await alive()
                top = max(top, await speed.read_value())
                await asyncio.sleep(0.05)
            await sp.write_value(ua.Variant(0.2, ua.VariantType.Double))
            t0 = time.monotonic()
            while time.monotonic() - t0 < 1.0:  # settle at the new setpoint
                await alive()
                await asyncio.sleep(0.05)
            clock = await node(c, "PLC.Time")
            x0, t_0 = await c.read_values([pos, clock])  # one request: one PLC update
            for _ in range(10):
                await alive()
                await asyncio.sleep(0.05)
            x1, t_1 = await c.read_values([pos, clock])
            return top, (x1 - x0) / (t_1 - t_0), await speed.read_value()

    top, rate, v = asyncio.run(main())
    assert top == pytest.approx(lim.max_velocity, rel=1e-9)  # bounded by the drive
    assert v == pytest.approx(0.2, abs=1e-9)
    assert rate == pytest.approx(0.2, rel=0.02)  # the position integrates the speed


def test_a_silent_supervisor_trips_the_plc_watchdog(plc, tmp_path):
    """A client that renews the watchdog and drives the bridge is frozen (SIGSTOP):
    the PLC stops the crane within its watchdog time plus a full-deceleration stop,
    latches, ignores setpoints, and moves again only after Reset."""
    lim = nominal().limits
    script = tmp_path / "supervisor.py"
    script.write_text(
        textwrap.dedent(f"""
        import asyncio
        from asyncua import Client, ua
        async def main():
            async with Client({plc.url!r}) as c:
                idx = await c.get_namespace_index({NAMESPACE_URI!r})
                n = lambda s: c.get_node(ua.NodeId(s, idx))
                await n("Bridge.SpeedSetpoint").write_value(ua.Variant(0.3, ua.VariantType.Double))
                k = 0
                while True:
                    k += 1
                    await n("Watchdog.Counter").write_value(ua.Variant(k, ua.VariantType.UInt32))
                    print("alive", k, flush=True)
                    await asyncio.sleep(0.05)
        asyncio.run(main())
    """)
    )
    sup = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    try:

        async def main() -> tuple[float, bool, str, float, float]:
            async with Client(plc.url, timeout=10) as c:
                speed = await node(c, "Bridge.ActualSpeed")
                await until(lambda: _gt(speed, 0.29), 10, "the supervisor's move")
                for _ in range(3):
                    sup.stdout.readline()  # it is renewing
                os.kill(sup.pid, signal.SIGSTOP)
                frozen = time.monotonic()
                await until(lambda: _eq(speed, 0.0), 5, "the watchdog stop")
                stopped = time.monotonic() - frozen
                tripped = await (await node(c, "Watchdog.Tripped")).read_value()
                status = await (await node(c, "PLC.Status")).read_value()
                # latched: a setpoint (and a live counter) move nothing until Reset
                await (await node(c, "Bridge.SpeedSetpoint")).write_value(
                    ua.Variant(0.2, ua.VariantType.Double))  # fmt: skip
                for k in range(10**6, 10**6 + 6):
                    await (await node(c, "Watchdog.Counter")).write_value(
                        ua.Variant(k, ua.VariantType.UInt32))  # fmt: skip
                    await asyncio.sleep(0.05)
                latched_speed = await speed.read_value()
                plc_obj = await node(c, "PLC")
                await plc_obj.call_method(await node(c, "PLC.Reset"))
                k = 2 * 10**6
                t0 = time.monotonic()
                moving = 0.0
                while time.monotonic() - t0 < 2 and moving <= 0.1:
                    k += 1
                    await (await node(c, "Watchdog.Counter")).write_value(
                        ua.Variant(k, ua.VariantType.UInt32))  # fmt: skip
                    moving = await speed.read_value()
                    await asyncio.sleep(0.05)
                return stopped, tripped, status, latched_speed, moving

        stopped, tripped, status, latched_speed, moving = asyncio.run(main())
    finally:
        os.kill(sup.pid, signal.SIGKILL)
        sup.wait()
    assert tripped is True and status == "watchdog"
    # its last word came at most one renewal (0.05 s) before the freeze; then the
    # watchdog, one PLC read (0.01 s) and a stop from 0.3 m/s at max_accel
    decel = 0.3 / lim.max_accel
    assert stopped <= plc.watchdog_s + decel + 0.15
    assert stopped >= plc.watchdog_s - 0.05 + decel * 0.9
    assert latched_speed == 0.0
    assert moving > 0.1  # after Reset, the setpoint drives again


def test_a_busy_opcua_port_is_one_clear_error():
    with socket.socket() as held:
        held.bind(("127.0.0.1", 0))
        held.listen()
        port = held.getsockname()[1]
        plc = VirtualPlc(nominal(), "127.0.0.1", port)
        with pytest.raises(ValueError, match=f"--port {port}: Address already in use"):
            plc.start()
    assert not plc.plant.running  # nothing left stepping behind the refusal


def test_a_speed_setpoint_ramps_on_by_its_acceleration_for_a_bounded_time(plc):
    """A setpoint written with its acceleration: the drive ramps on past it by
    a x EXTRAPOLATE_MAX_S at most (not for ever, if the next setpoint never comes), and
    a ramp down ends at rest rather than reversing."""
    from app.opcua.virtual_plc import EXTRAPOLATE_MAX_S

    async def main() -> tuple[float, float]:
        async with Client(plc.url, timeout=10) as c:
            sp, acc = await node(c, "Bridge.SpeedSetpoint"), await node(c, "Bridge.AccelSetpoint")
            speed, counter = await node(c, "Bridge.ActualSpeed"), await node(c, "Watchdog.Counter")
            await acc.write_value(ua.Variant(0.5, ua.VariantType.Double))
            await sp.write_value(ua.Variant(0.1, ua.VariantType.Double))
            for k in range(1, 16):  # 1.5 s: far past the ramp-on time
                await counter.write_value(ua.Variant(k, ua.VariantType.UInt32))
                await asyncio.sleep(0.1)
            up = await speed.read_value()
            await acc.write_value(ua.Variant(-1.0, ua.VariantType.Double))
            await sp.write_value(ua.Variant(0.02, ua.VariantType.Double))
            lowest = 1.0
            for k in range(16, 31):
                await counter.write_value(ua.Variant(k, ua.VariantType.UInt32))
                lowest = min(lowest, await speed.read_value())
                await asyncio.sleep(0.1)
            return up, lowest

    up, lowest = asyncio.run(main())
    assert up == pytest.approx(0.1 + 0.5 * EXTRAPOLATE_MAX_S, abs=1e-9)
    assert lowest == 0.0  # 0.02 m/s ramped down at 1 m/s^2 stops at rest, not below


def test_the_plc_reset_is_refused_while_the_crane_moves(plc):
    async def main() -> str:
        async with Client(plc.url, timeout=10) as c:
            sp, speed = await node(c, "Bridge.SpeedSetpoint"), await node(c, "Bridge.ActualSpeed")
            counter = await node(c, "Watchdog.Counter")
            await sp.write_value(ua.Variant(0.2, ua.VariantType.Double))
            k = 0
            while await speed.read_value() < 0.1:  # under way
                k += 1
                await counter.write_value(ua.Variant(k, ua.VariantType.UInt32))
                await asyncio.sleep(0.02)
            try:
                await (await node(c, "PLC")).call_method(await node(c, "PLC.Reset"))
                return "accepted"
            except ua.UaStatusCodeError as exc:
                return "invalid" if exc.code == ua.StatusCodes.BadInvalidArgument else str(exc)

    assert asyncio.run(main()) == "invalid"
