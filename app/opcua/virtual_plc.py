"""`dualhoist virtual-plc`: the simulated crane behind the interface a crane PLC offers
a supervisory system, to develop and test against before a real one.

In: a speed setpoint per axis (m/s; hoists: the cable's rate, + = longer), optionally
its acceleration (m/s^2: between two setpoints the drive ramps on, for at most
EXTRAPOLATE_MAX_S, so a late one does not hold the speed), and a watchdog counter the
client must change at least every WATCHDOG_S. Out: each axis'
actual position and speed, the payload's angles (rad: exact, or with Gaussian noise of
--noise-deg per sample, as an angle sensor's), the cable lengths, the load each hoist
carries (tension / g, as a load cell reads it), and the PLC's status.

Each axis is a drive: it follows its setpoint within its acceleration, speed and travel
limits (plant.drives.AxisServo, the same law as the live crane's). On watchdog loss
every axis stops at full deceleration and the PLC latches "watchdog" (setpoints are
ignored) until a Reset, as a drive's fault does. A slack cable or numerical fault
latches the same way, with its name.
"""

from __future__ import annotations

import math
import threading
import time
from collections import deque

import numpy as np

from app.live.runtime import DRIVE_INDEX  # each channel's place in the plant's drives
from app.opcua.names import ANGLES, CATEGORY, DEVICES, angle_node
from app.opcua.security import OpcCredentials
from app.opcua.server_thread import OpcServerThread
from plant import CraneConfig, Simulator
from plant.drives import crane_servos

# the counter must change this often, or the PLC stops the crane: 1 s, a usual setting
# for a supervisor's link (on a loaded 2-core machine a Python supervisor can pause for
# tenths of a second without being gone)
WATCHDOG_S = 1.0
# a speed setpoint comes with its acceleration: between two exchanges the drive ramps on
# from the last one for at most this long (a late setpoint does not hold the speed)
EXTRAPOLATE_MAX_S = 0.1
PLC_UPDATE_HZ = 100.0  # inputs read and outputs written per second
HISTORY = 1000  # setpoints kept per axis for the playout (a second at 1 kHz of writes)
MAX_PLAYOUT_S = 0.2
# a source stamp this far after its arrival is still the same clock's (its rounding)
CLOCK_SLACK_S = 0.002
RATE_HZ = 1000.0  # plant steps per second
G = 9.80665


def setpoint_time(source: float | None, arrived: float | None) -> float | None:
    """When a setpoint held (epoch s), for the playout: the writer's source timestamp
    where it is plausibly on our clock (not after its arrival, and at most
    MAX_PLAYOUT_S before it: one host, or a PTP/NTP-synced cell), else its arrival."""
    if (
        source is not None
        and arrived is not None
        and (arrived - MAX_PLAYOUT_S <= source <= arrived + CLOCK_SLACK_S)
    ):
        return source
    return arrived if arrived is not None else source


class PlantDrives:
    """The crane and its five drives, stepped on the wall clock in a thread of its own;
    `command()` sets the setpoints, `state()` reads a consistent copy."""

    def __init__(self, config: CraneConfig, rate_hz: float = RATE_HZ) -> None:
        self._sim = Simulator(config)
        self._servos = crane_servos(config, self._sim.dp)
        self._h = 1.0 / rate_hz
        self._rate = rate_hz
        self._lock = threading.Lock()
        self._setpoints = dict.fromkeys(DRIVE_INDEX, 0.0)
        self._accels = dict.fromkeys(DRIVE_INDEX, 0.0)
        self._stamps = dict.fromkeys(DRIVE_INDEX, 0.0)  # epoch s each setpoint was written
        # with a playout delay: the setpoints as they came, (stamp, speed, accel), each
        # applied at its stamp + playout_s (oldest first; at most a second's worth)
        self._history: dict[str, deque] = {ch: deque(maxlen=HISTORY) for ch in DRIVE_INDEX}
        self.playout_s = 0.0
        self._stopping = False  # full deceleration to rest, setpoints ignored
        self._status = "ok"
        self._running = False
        self._thread: threading.Thread | None = None

    def command(self, setpoints: dict[str, tuple[float, float, float]]) -> None:
        """New setpoints per channel: (speed m/s, its acceleration m/s^2, the epoch time
        it was written), bounded by the drive's limits; a non-finite value is 0."""
        with self._lock:
            for ch, (v, a, stamp) in setpoints.items():
                servo = self._servos[ch]
                v = float(v) if math.isfinite(v) else 0.0
                a = float(a) if math.isfinite(a) else 0.0
                v = max(-servo.max_velocity, min(servo.max_velocity, v))
                a = max(-servo.max_accel, min(servo.max_accel, a))
                self._setpoints[ch], self._accels[ch], self._stamps[ch] = v, a, stamp
                hist = self._history[ch]
                if self.playout_s > 0.0 and (not hist or hist[-1] != (stamp, v, a)):
                    hist.append((stamp, v, a))  # kept only for a playout that reads it

    def _due(self, ch: str, at: float) -> tuple[float, float, float]:
        """The setpoint that holds at epoch time `at`: the latest stamped at or before
        it (none yet: the oldest kept); without a playout delay, the last written."""
        if self.playout_s <= 0.0:
            return self._stamps[ch], self._setpoints[ch], self._accels[ch]
        hist = self._history[ch]
        while len(hist) > 1 and hist[1][0] <= at:
            hist.popleft()  # superseded: the next one already holds
        return hist[0] if hist else (at, 0.0, 0.0)

    def stop_all(self, why: str) -> None:
        """Stop every axis at full deceleration and latch `why` (until reset)."""
        with self._lock:
            self._stopping = True
            if self._status == "ok":
                self._status = why

    def reset(self) -> None:
        """Clear a latched stop; ValueError while an axis still moves (a plant fault
        stays: it is the plant's, and no reset mends it)."""
        with self._lock:
            if np.any(self._sim.dv != 0.0):
                raise ValueError("the crane is still stopping: reset once it is at rest")
            if self._sim.status == "ok":
                self._stopping, self._status = False, "ok"
                self._setpoints = dict.fromkeys(DRIVE_INDEX, 0.0)
                self._accels = dict.fromkeys(DRIVE_INDEX, 0.0)
                for hist in self._history.values():
                    hist.clear()

    def state(self) -> dict:
        with self._lock:
            sim = self._sim
            pose = sim.pose()
            return {
                "time": sim.t,
                "dp": sim.dp.copy(),
                "dv": sim.dv.copy(),
                "angles": {k: float(pose.angles[k]) for k in ANGLES},
                "tensions": np.array(sim.tensions, float),
                "body": sim.y.copy(),
                "status": self._status,
            }

    def start(self) -> None:
        self._running = True
        self._thread = threading.Thread(target=self._loop, name="plc-plant", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._running = False
        if self._thread is not None:
            self._thread.join(timeout=2)

    @property
    def running(self) -> bool:
        """The plant's thread steps it."""
        return self._thread is not None and self._thread.is_alive()

    def _steps(self, n: int) -> None:
        sim, h = self._sim, self._h
        a = np.zeros(6)
        now = time.time()
        for k in range(n):
            for ch, i in DRIVE_INDEX.items():
                if self._stopping:
                    target = 0.0
                else:  # the setpoint, ramped on by its acceleration since it held
                    at = now - (n - 1 - k) * h - self.playout_s
                    stamp, v0, acc = self._due(ch, at)
                    target = v0 + acc * min(max(at - stamp, 0.0), EXTRAPOLATE_MAX_S)
                    if v0 * target < 0:  # a ramp down ends at rest, never reverses
                        target = 0.0
                a[i] = self._servos[ch].accel_at(target, h, float(sim.dp[i]), float(sim.dv[i]))
            a[1] = a[0]  # one rigid bridge
            if sim.step(a, h) != "ok":
                self._stopping, self._status = True, sim.status
                return

    def _loop(self) -> None:
        t0, done = time.monotonic(), 0
        while self._running:
            due = int((time.monotonic() - t0) * self._rate) - done
            if due > self._rate * 0.25:  # a quarter second behind: skip it, as the live loop
                t0, done, due = time.monotonic(), 0, 0
            if due > 0:
                with self._lock:
                    self._steps(due)
                done += due
            time.sleep(0.002)


class VirtualPlc(OpcServerThread):
    """The PLC's OPC UA face over PlantDrives, with the communication watchdog."""

    NAME = "dualhoist virtual PLC"
    UPDATE_HZ = PLC_UPDATE_HZ
    FLAG = "--port"

    def __init__(
        self,
        config: CraneConfig,
        host: str,
        port: int,
        creds: OpcCredentials | None = None,
        watchdog_s: float = WATCHDOG_S,
        noise_deg: float = 0.0,
        seed: int | None = None,
        playout_s: float = 0.0,
    ) -> None:
        if not 0 <= playout_s <= MAX_PLAYOUT_S:
            raise ValueError(f"--playout-ms must be within 0-{1000 * MAX_PLAYOUT_S:g} ms,"
                             f" got {1000 * playout_s:g}")  # fmt: skip
        if not 0.05 <= watchdog_s <= 10:
            raise ValueError(f"--watchdog-s must be within 0.05-10 s, got {watchdog_s:g}")
        if not 0 <= noise_deg <= 5:
            raise ValueError(f"--noise-deg must be within 0-5 degrees, got {noise_deg:g}")
        super().__init__(host, port, creds)
        self.plant = PlantDrives(config)
        self.plant.playout_s = float(playout_s)
        self.watchdog_s = float(watchdog_s)
        self._noise = math.radians(noise_deg)
        self._rng = np.random.default_rng(seed)
        self._counter: object = 0
        self._counter_seen = 0.0  # monotonic time the counter last changed
        self._armed = False  # the watchdog runs from the counter's first change
        self._tripped = False

    def start(self, timeout: float = 30.0) -> None:
        self.plant.start()
        try:
            super().start(timeout)
        except ValueError:
            self.plant.stop()
            raise

    def stop(self) -> None:
        super().stop()
        self.plant.stop()

    async def _build(self, idx: int) -> None:
        from asyncua import ua

        plc = await self._object(self._server.nodes.objects, "PLC", "PLC")
        for dev, (_ch, category) in DEVICES.items():
            d = await self._object(plc, dev, dev)
            await self._var(d, f"{dev}.MotionDeviceCategory", CATEGORY[category])
            await self._var(d, f"{dev}.SpeedSetpoint", 0.0, writable=True)
            await self._var(d, f"{dev}.AccelSetpoint", 0.0, writable=True)
            await self._var(d, f"{dev}.ActualPosition", 0.0)
            await self._var(d, f"{dev}.ActualSpeed", 0.0)
            if category == "HOIST":
                await self._var(d, f"{dev}.ActualLoad.Mass", 0.0)
        load = await self._object(plc, "Load", "Load")
        for name in ANGLES:
            await self._var(load, angle_node(name), 0.0)
        await self._var(load, "Load.CableLengths", [0.0, 0.0], ua.VariantType.Double)
        wd = await self._object(plc, "Watchdog", "Watchdog")
        await self._var(wd, "Watchdog.Counter", 0, ua.VariantType.UInt32, writable=True)
        await self._var(wd, "Watchdog.TimeS", self.watchdog_s)
        await self._var(wd, "Watchdog.Tripped", False)
        # the payload body's state (position, quaternion w x y z, rates): a simulated
        # crane's extra, so a supervisor's scene can show it exactly (no real PLC has it)
        plant = await self._object(plc, "Plant", "Plant")
        await self._var(plant, "Plant.BodyState", [0.0] * 13, ua.VariantType.Double)
        await self._var(plc, "PLC.Status", "ok")
        await self._var(plc, "PLC.Time", 0.0)
        await self._add_method(plc, "PLC.Reset", self._reset, [], [], lambda why: None)
        await self._var(plc, "PLC.PlayoutS", self.plant.playout_s)
        from asyncua.common.callback import CallbackType

        # a client's write is taken at once, each one (polled, two writes inside one
        # period would keep only the second, and each would wait up to a period)
        self._server.subscribe_server_callback(CallbackType.PostWrite, self._client_wrote)

    async def _client_wrote(self, event, dispatcher) -> None:  # noqa: ANN001
        if event.is_external:  # a client's (our own outputs are written 100 times a second)
            await self._take_writes()

    def _reset(self) -> None:
        self.plant.reset()  # refused (BadInvalidArgument) while the crane still moves
        self._tripped, self._armed = False, False

    async def _take_writes(self) -> None:
        now = time.monotonic()
        counter = self._read("Watchdog.Counter")
        if counter != self._counter:
            self._counter, self._counter_seen, self._armed = counter, now, True
        elif self._armed and not self._tripped and now - self._counter_seen > self.watchdog_s:
            self._tripped = True  # the supervisor went silent: stop, as a drive does
            self.plant.stop_all("watchdog")
        setpoints = {}
        for dev, (ch, _) in DEVICES.items():
            v, source, arrived = self._read_stamped(f"{dev}.SpeedSetpoint")
            a = self._read(f"{dev}.AccelSetpoint")
            held = arrived if self.plant.playout_s <= 0 else setpoint_time(source, arrived)
            setpoints[ch] = (float(v) if isinstance(v, int | float) else 0.0,
                             float(a) if isinstance(a, int | float) else 0.0,
                             time.time() if held is None else held)  # fmt: skip
        self.plant.command(setpoints)

    def _refresh(self) -> None:
        s = self.plant.state()
        v = self._values
        for dev, (ch, category) in DEVICES.items():
            i = DRIVE_INDEX[ch]
            v[f"{dev}.ActualPosition"] = float(s["dp"][i])
            v[f"{dev}.ActualSpeed"] = float(s["dv"][i])
            if category == "HOIST":
                v[f"{dev}.ActualLoad.Mass"] = float(s["tensions"][i - 4]) / G
        for name in ANGLES:
            noise = self._rng.normal(0.0, self._noise) if self._noise else 0.0
            v[angle_node(name)] = s["angles"][name] + noise
        v["Load.CableLengths"] = [float(s["dp"][4]), float(s["dp"][5])]
        v["Plant.BodyState"] = [float(x) for x in s["body"]]
        v["Watchdog.Tripped"] = self._tripped
        v["PLC.Status"] = s["status"]
        v["PLC.Time"] = float(s["time"])
