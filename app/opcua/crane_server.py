"""`dualhoist serve --opcua`: the live crane as an OPC UA server, beside REST and viser.

A supervisory client (an HMI, a PLC's OPC UA client, a script) reads what the pendant
page shows and drives what it drives, through the runtime's face only: the same press
with a lease, step, release, e-stop and reset every other surface calls. A press lapses
OPCUA_LEASE_S (or its own lease) after it is made unless the client calls Renew (or
presses again): a client that goes silent lets go, as a dead man's switch.

The values come from the runtime's 30 Hz snapshots, written into the address space at
UPDATE_HZ when they change, so a subscription delivers at that rate. The server runs
its own asyncio loop in its own thread; the physics thread never waits for it.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from app.live.limits import REST_LEASE_S
from app.opcua.names import (
    ANGLES,
    AXIS_FUNCTION,
    CATEGORY,
    DEVICES,
    OPERATIONAL_MODE_MANUAL,
    angle_node,
    pendant_axis,
)
from app.opcua.security import OpcCredentials
from app.opcua.server_thread import OpcServerThread

OPCUA_LEASE_S = REST_LEASE_S  # a press with LeaseS 0 gets the pendant's default lease
UPDATE_HZ = 20.0  # address-space writes per second (a subscription's fastest rate)
SOURCE = "opcua"  # the pendant log's name for this surface
G = 9.80665  # m/s^2: a load cell reads tension / g


class CraneOpcServer(OpcServerThread):
    """The live crane's OPC UA face (start, stop, url: OpcServerThread)."""

    NAME = "dualhoist live crane"
    UPDATE_HZ = UPDATE_HZ

    def __init__(
        self,
        rt,  # app.live.runtime.Runtime  # noqa: ANN001
        host: str,
        port: int,
        creds: OpcCredentials | None = None,
    ) -> None:
        super().__init__(host, port, creds)
        self._rt = rt

    async def _build(self, idx: int) -> None:
        from asyncua import ua

        crane = await self._object(self._server.nodes.objects, "Crane", "Crane")
        devices = await crane.add_folder(ua.NodeId("Crane.MotionDevices", idx),
                                         ua.QualifiedName("MotionDevices", idx))  # fmt: skip
        for dev, (_channel, category) in DEVICES.items():
            d = await self._object(devices, dev, dev)
            await self._var(d, f"{dev}.MotionDeviceCategory", CATEGORY[category])
            ps = await self._object(d, f"{dev}.ParameterSet", "ParameterSet")
            for name in ("ActualPosition", "ActualSpeed", "CommandedSpeed"):
                await self._var(ps, f"{dev}.{name}", 0.0)
            await self._var(ps, f"{dev}.AntiSwayActive", False)
            op = await self._object(d, f"{dev}.Operational", "Operational")
            await self._var(op, f"{dev}.CraneAxisFunction", AXIS_FUNCTION["RATED_SPEED"])
            if category == "HOIST":
                load = await self._object(d, f"{dev}.ActualLoad", "ActualLoad")
                await self._var(load, f"{dev}.ActualLoad.Mass", 0.0)
        ops = await self._object(crane, "Crane.Operational", "Operational")
        await self._var(ops, "Crane.CraneOperationalMode", OPERATIONAL_MODE_MANUAL)
        await self._var(ops, "Crane.EmergencyStopActive", False)
        await self._var(ops, "Crane.Status", "ok")
        await self._var(ops, "Crane.PendantMode", "hold")
        await self._var(ops, "Crane.SimTime", 0.0)
        await self._var(ops, "Crane.ModesHz", [0.0], ua.VariantType.Double)
        load = await self._object(crane, "Load", "Load")
        for name in ANGLES:
            await self._var(load, angle_node(name), 0.0)
        await self._var(load, "Load.CableLengths", [0.0, 0.0], ua.VariantType.Double)
        S, I, D, B = (ua.VariantType.String, ua.VariantType.Int32, ua.VariantType.Double,
                      ua.VariantType.Boolean)  # fmt: skip
        table: list[tuple[str, Callable, list, list]] = [
            ("Press", self._press, [S, I, D], [B]),
            ("Renew", self._renew, [], []),
            ("Release", self._release, [S], []),
            ("Step", self._step, [S, I], [B]),
            ("EmergencyStop", self._estop, [], []),
            ("Reset", self._reset, [], []),
        ]
        for name, fn, args, out in table:
            await self._add_method(crane, f"Crane.{name}", fn, args, out, self._refused)

    # -- the methods: one line each into the runtime's face -----------------------------
    def _refused(self, why: str) -> None:
        self._rt.log(SOURCE, "refused", detail=why)

    def _press(self, axis: str, direction: int, lease_s: float) -> bool:
        a, unit = pendant_axis(axis)
        lease = None if lease_s == 0 else float(lease_s)  # 0: the default; bounds: the pendant's
        return bool(self._rt.press(a, int(direction), unit, source=SOURCE, hold_s=lease))

    def _renew(self) -> None:
        self._rt.renew(SOURCE)

    def _release(self, axis: str) -> None:
        if not axis:
            self._rt.release(source=SOURCE)
            return
        a, unit = pendant_axis(axis)
        self._rt.release(a, unit, source=SOURCE)

    def _step(self, axis: str, direction: int) -> bool:
        a, unit = pendant_axis(axis)
        return bool(self._rt.step(a, int(direction), unit, source=SOURCE))

    def _estop(self) -> None:
        self._rt.emergency_stop(SOURCE)

    def _reset(self) -> None:
        self._rt.reset_estop(SOURCE)

    # -- values ----------------------------------------------------------------------
    def _refresh(self) -> None:
        """The address space's values from the runtime's last snapshot."""
        snap = self._rt.snapshot() or self._rt.state()
        v = self._values
        step_mode = snap.pendant.mode == "step"
        tensions = snap.tensions_n
        for dev, (ch, category) in DEVICES.items():
            ax = snap.axes[ch]
            v[f"{dev}.ActualPosition"] = float(ax.position)
            v[f"{dev}.ActualSpeed"] = float(ax.velocity)
            # a blind trial hides shaping, and the command beside the motion would show it
            hidden = ax.shaping is None
            v[f"{dev}.CommandedSpeed"] = None if hidden else float(self._rt.drive(ch).commanded)
            v[f"{dev}.AntiSwayActive"] = ax.shaping
            func = ("ANTISWAY" if ax.shaping and category != "HOIST"
                    else "INCHING" if step_mode else "RATED_SPEED")  # fmt: skip
            v[f"{dev}.CraneAxisFunction"] = AXIS_FUNCTION[func] if ax.shaping is not None else None
            if category == "HOIST":
                v[f"{dev}.ActualLoad.Mass"] = float(tensions[int(dev[-1]) - 1]) / G
        v["Crane.EmergencyStopActive"] = bool(snap.estop)
        v["Crane.Status"] = str(snap.status)
        v["Crane.PendantMode"] = str(snap.pendant.mode)
        v["Crane.SimTime"] = float(snap.time)
        v["Crane.ModesHz"] = [float(f) for f in snap.modes_hz] or [0.0]
        for name in ANGLES:
            v[angle_node(name)] = math.radians(float(snap.angles_deg[name]))
        v["Load.CableLengths"] = [float(snap.axes["hoist_1"].position),
                                  float(snap.axes["hoist_2"].position)]  # fmt: skip
