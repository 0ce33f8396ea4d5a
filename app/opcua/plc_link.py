"""The link to a crane PLC over OPC UA (`serve --plant`): one asyncua client in a thread
of its own that, every LINK_PERIOD_S, writes the latest speed setpoints and the
watchdog counter in one request and reads every measured value in another.

The physics thread never waits for it: `send()` leaves setpoints, `measured()` takes
the last reading, and `problem()` says when the link has been silent for too long (a
dead PLC, a cut cable, a frozen process) or has failed, so the plant can latch a fault.
"""

from __future__ import annotations

import asyncio
import contextlib
import math
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from datetime import UTC, datetime

from app.opcua.mapping import CHANNELS, NodeMap

LINK_PERIOD_S = 0.01  # one exchange (write + read) every 10 ms
# a request unanswered for this long: the link is lost. It counts the PLC's silence, not
# our own stalls: a process the machine did not run for a moment sent nothing to wait on
LINK_TIMEOUT_S = 0.5
CONNECT_TIMEOUT_S = 5.0  # an unreachable endpoint fails in this long, never hangs
PASSWORD_ENV = "DUALHOIST_PLANT_PASSWORD"  # the PLC's password, for --plant-user


@dataclass(frozen=True)
class Measured:
    """One reading of the PLC (SI units, our signs: a hoist's + speed lowers)."""

    positions: dict[str, float]
    speeds: dict[str, float]
    angles: dict[str, float] = field(default_factory=dict)
    cable_lengths: tuple[float, float] | None = None
    body_state: tuple[float, ...] | None = None
    received: float = 0.0  # time.monotonic() of the reading


class PlcLink:
    """connect() returns once the PLC has answered every mapped node (ValueError says
    which node or why not, in one line); close() ends it."""

    def __init__(self, url: str, nodes: NodeMap, user: str | None = None,
                 password: str | None = None) -> None:  # fmt: skip
        if not url.startswith("opc.tcp://"):
            raise ValueError(f"--plant: an endpoint is opc.tcp://HOST:PORT[/path], got {url!r}")
        self.url, self.nodes = url, nodes
        self._user, self._password = user, password
        self._lock = threading.Lock()
        self._setpoints = dict.fromkeys(CHANNELS, 0.0)
        self._accels = dict.fromkeys(CHANNELS, 0.0)
        self._pending = 0.0  # time.monotonic() the unanswered request left, 0: none
        self._measured: Measured | None = None
        self._failure = ""  # why the link ended ('link_lost: URL: cause'), '' while up
        self._cause = ""
        self._ready = threading.Event()
        self._running = False
        self._thread: threading.Thread | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._reset_node = None
        # setpoint start -> measured speed moved, s: the last 1000 (a long run keeps no more)
        self.round_trips: deque[float] = deque(maxlen=1000)
        self._sent_at: dict[str, float] = {}
        self._kick: asyncio.Event | None = None  # set by send(): the exchange loop wakes
        self._sent = 0  # send() calls so far
        self._valid_at = time.time()  # epoch s the setpoints were the command's
        self._written = 0  # the send() count the last completed write carried
        self._wrote = threading.Condition(self._lock)  # a write completed, or the link ended
        self._ended = False

    # -- the physics thread's side ----------------------------------------------------
    def send(self, setpoints: dict[str, float], accels: dict[str, float] | None = None) -> None:
        """Speeds (m/s) and, where mapped, their accelerations (m/s^2) for the next
        exchange; a change wakes the link to write it at once."""
        now = time.monotonic()
        acc = {ch: 0.0 if accels is None else accels.get(ch, 0.0) for ch in setpoints}
        with self._lock:
            new = any(self._setpoints[ch] != v or self._accels[ch] != acc[ch]
                      for ch, v in setpoints.items())  # fmt: skip
            for ch, v in setpoints.items():
                if self._setpoints[ch] == 0.0 and v != 0.0:
                    self._sent_at.setdefault(ch, now)  # a start: time it to the feedback
                self._setpoints[ch] = v
                self._accels[ch] = acc[ch]
            self._sent += 1
            self._valid_at = time.time()  # the write's source timestamp: when these held
        loop, kick = self._loop, self._kick
        if new and loop is not None and kick is not None:  # a change: write it now
            with contextlib.suppress(RuntimeError):  # the loop just closed
                loop.call_soon_threadsafe(kick.set)

    def measured(self) -> Measured | None:
        return self._measured

    def problem(self) -> str:
        """'' while the link answers, else why it is lost ('link_lost: ...')."""
        if self._failure:
            return self._failure
        pending = self._pending
        age = time.monotonic() - pending if pending else 0.0
        if age > LINK_TIMEOUT_S:
            return f"link_lost: {self.url}: no answer for {age:.2f} s"
        return ""

    # -- lifetime ---------------------------------------------------------------------
    def connect(self) -> None:
        self._failure = ""
        self._pending = 0.0  # a dead link's unanswered request is not this one's
        self._ready.clear()
        self._running = True
        self._thread = threading.Thread(target=self._thread_main, name="dualhoist-plc-link",
                                        daemon=True)  # fmt: skip
        self._thread.start()
        if not self._ready.wait(CONNECT_TIMEOUT_S + 2.0):
            self._running = False
            raise ValueError(f"--plant {self.url}: no answer within {CONNECT_TIMEOUT_S:g} s")
        if self._failure:
            self._running = False
            raise ValueError(f"--plant {self.url}: {self._cause}")

    @property
    def alive(self) -> bool:
        return self._thread is not None and self._thread.is_alive() and not self._failure

    def stop_drives(self, timeout: float = 1.0) -> bool:
        """Zero every setpoint and wait (at most timeout) until a write has carried
        them: leaving, we stop the crane ourselves rather than leave it to the PLC's
        watchdog a second later. True when the PLC took them."""
        self.send(dict.fromkeys(CHANNELS, 0.0))
        if not self.alive:
            return False
        with self._wrote:
            want = self._sent
            self._wrote.wait_for(
                lambda: self._ended or bool(self._failure) or self._written >= want, timeout
            )
            return self._written >= want

    def close(self) -> None:
        self._running = False
        if self._thread is not None:
            self._thread.join(timeout=3)

    def reset_plc(self, timeout: float = 2.0) -> None:
        """Call the mapped reset method (clears the PLC's latched stop), if any."""
        if self._reset_node is None or self._loop is None or not self.alive:
            return
        parent, method = self._reset_node
        fut = asyncio.run_coroutine_threadsafe(parent.call_method(method), self._loop)
        with contextlib.suppress(Exception):  # a PLC that refuses stays latched: it says so
            fut.result(timeout)

    # -- the link's own thread ----------------------------------------------------------
    def _thread_main(self) -> None:
        try:
            asyncio.run(self._main())
        except Exception as exc:  # noqa: BLE001 - the plant reads it as the link's end
            self._cause = _why(exc)
            self._failure = f"link_lost: {self.url}: {self._cause}"
        finally:
            with self._wrote:
                self._ended = True
                self._wrote.notify_all()
            self._ready.set()

    async def _main(self) -> None:
        from asyncua import Client, ua

        self._loop = asyncio.get_running_loop()
        client = Client(self.url, timeout=LINK_TIMEOUT_S * 3)
        client.session_timeout = (
            600_000  # ms: what servers grant (asyncua asks for more, and says so)
        )
        if self._user is not None:
            client.set_user(self._user)
            client.set_password(self._password or "")
        await asyncio.wait_for(client.connect(), CONNECT_TIMEOUT_S)
        try:
            await self._exchange_loop(client, ua)
        finally:
            with contextlib.suppress(Exception):
                await asyncio.wait_for(client.disconnect(), 1.0)

    async def _resolve(self, client, ua):  # noqa: ANN001, ANN202
        m = self.nodes
        try:
            idx = await client.get_namespace_index(m.namespace)
        except ValueError:
            raise ValueError(f"the PLC has no namespace {m.namespace!r}") from None

        def node(name: str):  # noqa: ANN202
            return client.get_node(ua.NodeId(name, idx))

        reads = [node(n) for n in m.reads()]
        names = m.reads()
        for n, name in zip(reads, names):  # each checked, so the error can name it
            try:
                await n.read_value()
            except Exception:  # noqa: BLE001 - asyncua raises a status per bad node
                raise ValueError(f"the PLC has no readable node {name!r}") from None
        wnames = [m.setpoints[c] for c in CHANNELS] + [m.accels[c] for c in m.accels]
        writes = [node(n) for n in wnames]
        if m.watchdog:
            writes.append(node(m.watchdog))
            wnames.append(m.watchdog)
        for n, name in zip(writes, wnames):
            try:
                await n.read_value()
            except Exception:  # noqa: BLE001
                raise ValueError(f"the PLC has no node {name!r} to write") from None
        if m.reset:
            parent = node(m.reset.rsplit(".", 1)[0])
            self._reset_node = (parent, node(m.reset))
        return reads, writes

    async def _exchange_loop(self, client, ua) -> None:  # noqa: ANN001
        reads, writes = await self._resolve(client, ua)
        m = self.nodes
        sign = 1.0 if m.hoist_lowering_positive else -1.0
        counter = 0
        flip = {c: sign if c.startswith("hoist") else 1.0 for c in CHANNELS}
        await self._read_into(client, reads, sign)
        self._kick = asyncio.Event()
        self._ready.set()
        while self._running:
            t0 = time.monotonic()
            self._kick.clear()
            with self._lock:
                sp, acc, sent = dict(self._setpoints), dict(self._accels), self._sent
                # (a PLC that plays setpoints back at their source time, as the virtual
                # PLC's --playout-ms does, reproduces our profile through the link's jitter)
                stamp = datetime.fromtimestamp(self._valid_at, UTC)
            out = [sp[c] * flip[c] for c in CHANNELS] + [acc[c] * flip[c] for c in m.accels]
            values = [ua.DataValue(ua.Variant(x, ua.VariantType.Double), SourceTimestamp=stamp)
                      for x in out]  # fmt: skip
            if m.watchdog:
                counter = (counter + 1) % 2**32
                values.append(ua.DataValue(ua.Variant(counter, ua.VariantType.UInt32)))
            self._pending = time.monotonic()
            await client.write_values(writes, values)
            with self._wrote:
                self._written = sent
                self._wrote.notify_all()
            await self._read_into(client, reads, sign)
            self._pending = 0.0
            # the next exchange at the period, or as soon as new setpoints come
            left = max(0.0, LINK_PERIOD_S - (time.monotonic() - t0))
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(self._kick.wait(), left)

    async def _read_into(self, client, reads, sign: float) -> None:  # noqa: ANN001
        vals = await client.read_values(reads)
        now = time.monotonic()
        m, n = self.nodes, len(CHANNELS)
        hoist = [1.0 if not c.startswith("hoist") else sign for c in CHANNELS]
        pos = {c: float(vals[i]) for i, c in enumerate(CHANNELS)}
        spd = {c: float(vals[n + i]) * hoist[i] for i, c in enumerate(CHANNELS)}
        k = 2 * n
        angles = {}
        for name in m.angles:
            angles[name] = float(vals[k])
            k += 1
        lengths = body = None
        if m.cable_lengths:
            lengths = tuple(float(x) for x in vals[k][:2])
            k += 1
        if m.body_state:
            body = tuple(float(x) for x in vals[k])
        if not all(math.isfinite(x) for x in (*pos.values(), *spd.values())):
            raise ValueError("the PLC sent a non-finite position or speed")
        with self._lock:
            for ch, t in list(self._sent_at.items()):
                if spd[ch] != 0.0:  # the drive answers the start we sent
                    self.round_trips.append(now - t)
                    del self._sent_at[ch]
                elif self._setpoints[ch] == 0.0:
                    del self._sent_at[ch]  # a tap too short to see
        self._measured = Measured(pos, spd, angles, lengths, body, now)


def _why(exc: BaseException) -> str:
    if isinstance(exc, TimeoutError | asyncio.TimeoutError):
        return "no answer (timed out)"
    text = str(exc) or type(exc).__name__
    if isinstance(exc, OSError) and exc.strerror:
        text = exc.strerror
    return text
