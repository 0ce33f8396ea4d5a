"""OPC UA (issue 31): the virtual PLC's setpoint-to-feedback round trip, the live
crane's subscription rate, and what `serve --opcua` costs the server in CPU."""

from __future__ import annotations

import asyncio
import os
import socket
import statistics
import threading
import time
import urllib.request

from asyncua import Client, ua
from conftest import readme_row, table
from serving import start_serve, stop_serve

from app.opcua.names import NAMESPACE_URI
from app.opcua.virtual_plc import VirtualPlc
from plant import nominal

TRIALS = 40
CPU_S = 10.0


def _port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_bench_virtual_plc_round_trip():
    """Write a new bridge setpoint; time until ActualSpeed (read back) has moved."""
    plc = VirtualPlc(nominal(), "127.0.0.1", _port(), watchdog_s=5.0)
    plc.start()

    async def main() -> list[float]:
        async with Client(plc.url, timeout=10) as c:
            idx = await c.get_namespace_index(NAMESPACE_URI)
            sp = c.get_node(ua.NodeId("Bridge.SpeedSetpoint", idx))
            speed = c.get_node(ua.NodeId("Bridge.ActualSpeed", idx))
            out = []
            for k in range(TRIALS):
                v = 0.1 if k % 2 == 0 else 0.0
                before = await speed.read_value()
                t0 = time.perf_counter()
                await sp.write_value(ua.Variant(v, ua.VariantType.Double))
                while await speed.read_value() == before:
                    pass  # each read is a round trip of its own
                out.append(time.perf_counter() - t0)
                await asyncio.sleep(0.3)  # reach the setpoint before the next one
            return out

    try:
        times = asyncio.run(main())
    finally:
        plc.stop()
    p50, p90 = statistics.median(times), statistics.quantiles(times, n=10)[-1]
    table("virtual PLC: setpoint write -> actual speed read back moved",
          ["trials", "p50", "p90", "goal p50"],
          [[TRIALS, f"{1e3 * p50:.1f} ms", f"{1e3 * p90:.1f} ms", "50 ms"]])  # fmt: skip
    verdict = "met" if p50 < 0.050 else "MISSED"
    readme_row("OPC UA virtual PLC, setpoint -> feedback round trip (p50 / p90)",
               f"{1e3 * p50:.1f} / {1e3 * p90:.1f} ms (goal p50 < 50 ms: {verdict})")  # fmt: skip


def _cpu_s(pid: int) -> float:
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _server_cpu(tmp_path, *extra: str) -> tuple[float, object, dict]:
    proc, urls = start_serve(tmp_path, *extra)
    urllib.request.urlopen(urls["api"] + "/api/health", timeout=10).read()
    time.sleep(2.0)  # past start-up
    c0, t0 = _cpu_s(proc.pid), time.monotonic()
    time.sleep(CPU_S)
    share = (_cpu_s(proc.pid) - c0) / (time.monotonic() - t0)
    return share, proc, urls


def test_bench_opcua_subscription_rate_and_server_cpu(tmp_path):
    base, proc, _ = _server_cpu(tmp_path / "a")
    stop_serve(proc)
    port = _port()
    with_opc, proc, _ = _server_cpu(tmp_path / "b", "--opcua", str(port))
    times: list[float] = []
    try:

        async def main() -> None:
            async with Client(f"opc.tcp://127.0.0.1:{port}/dualhoist/", timeout=10) as c:
                idx = await c.get_namespace_index(NAMESPACE_URI)

                class Handler:
                    def datachange_notification(self, n, val, data):  # noqa: ANN001
                        times.append(time.monotonic())

                sub = await c.create_subscription(10, Handler())
                await sub.subscribe_data_change(c.get_node(ua.NodeId("Crane.SimTime", idx)))
                await asyncio.sleep(5.0)
                await sub.delete()

        t = threading.Thread(target=lambda: asyncio.run(main()))
        t.start()
        t.join()
    finally:
        stop_serve(proc)
    rate = (len(times) - 2) / (times[-1] - times[1])
    table("serve --opcua: subscription and server CPU (idle crane, no page open)",
          ["Crane.SimTime notifications", "server CPU", "server CPU with --opcua", "extra"],
          [[f"{rate:.1f} /s", f"{100 * base:.1f} %", f"{100 * with_opc:.1f} %",
            f"{100 * (with_opc - base):+.1f} % of a core"]])  # fmt: skip
    verdict = "met" if rate >= 10 else "MISSED"
    readme_row("OPC UA subscription rate (serve --opcua, Crane.SimTime)",
               f"{rate:.1f} notifications/s (goal >= 10: {verdict})")  # fmt: skip
    readme_row("serve CPU idle, without / with --opcua (one core = 100 %)",
               f"{100 * base:.1f} % / {100 * with_opc:.1f} %")  # fmt: skip


def test_bench_plant_link_round_trip():
    """serve --plant's own link: a setpoint leaves on the next 10 ms exchange; time until
    the PLC's measured speed, read back on the link, has moved."""
    from app.opcua.mapping import virtual_plc_map
    from app.opcua.plc_link import PlcLink

    plc = VirtualPlc(nominal(), "127.0.0.1", _port(), watchdog_s=5.0)
    plc.start()
    link = PlcLink(plc.url, virtual_plc_map())
    link.connect()
    try:
        for k in range(TRIALS):
            link.send({"bridge": 0.1 if k % 2 == 0 else 0.0})
            time.sleep(0.3)
        times = list(link.round_trips)
    finally:
        link.close()
        plc.stop()
    p50, p90 = statistics.median(times), statistics.quantiles(times, n=10)[-1]
    table("serve --plant link: setpoint sent -> measured speed moved",
          ["starts", "p50", "p90", "goal p50"],
          [[len(times), f"{1e3 * p50:.1f} ms", f"{1e3 * p90:.1f} ms", "50 ms"]])  # fmt: skip
    verdict = "met" if p50 < 0.050 else "MISSED"
    readme_row("serve --plant link, setpoint -> measured feedback (p50 / p90)",
               f"{1e3 * p50:.1f} / {1e3 * p90:.1f} ms (goal p50 < 50 ms: {verdict})")  # fmt: skip
