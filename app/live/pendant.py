"""The pendant: one class every control surface drives (viser buttons, the
stand-alone page over a websocket, REST, tests).

Hold-to-run: a direction is commanded while held and released on release, on a
lost connection, or when the hold's lease runs out. Every hold has a lease on the
wall clock (whatever the simulation's time scale): the viser buttons renew theirs
with every on_hold tick (a tick gap is a release), a websocket client with every
message it sends, a REST client by repeating the press, an in-process driver with
renew(). A lapsed lease is a release: the axis makes its controlled, shaped stop.
Fixed-step: a push queues a BCB move of a set distance. E-stop latches until
reset. Every action is logged with wall and simulation time stamps, and counted;
the in-memory log is a ring of the latest LOG_KEEP entries (trials keep their own).
"""

from __future__ import annotations

import math
import threading
import time
from collections import Counter, deque
from collections.abc import Callable
from dataclasses import dataclass, field

from app.live.limits import (
    DEAD_MAN_GAP_S,
    MAX_HOLD_S,
    REST_LEASE_S,
    SERVER_STALL_S,
    STUTTER_MERGE_S,
    check_step,
)
from app.live.snapshot import PendantState

AXES = ("bridge", "trolley", "hoist")
MODES = ("hold", "step")
ESTOP_REFUSAL = "e-stop latched"
LOG_KEEP = 10_000  # pendant log entries kept in memory


def drive_axes(axis: str, unit: int | str) -> tuple[str, ...]:
    """Pendant axis + unit -> the drive channels it moves.

    Directions: bridge +1 = +x, trolley +1 = +y, hoist +1 = up (cable shortens).
    """
    if axis == "bridge":
        return ("bridge",)
    if axis not in AXES:
        raise ValueError(f"axis must be one of {AXES}, got {axis!r}")
    if unit in (1, "1"):
        return (f"{axis}_1",)
    if unit in (2, "2"):
        return (f"{axis}_2",)
    if unit == "both":
        return (f"{axis}_1", f"{axis}_2")
    raise ValueError(f"unit must be 1, 2 or 'both', got {unit!r}")


def check_direction(direction: int) -> int:
    if direction not in (1, -1) or isinstance(direction, bool):
        raise ValueError(f"direction must be +1 or -1, got {direction!r}")
    return int(direction)


@dataclass
class Hold:
    direction: int
    source: str  # "viser:<client>", "ws:<id>", "rest", "test"
    lease_s: float  # wall-clock seconds a renewal buys
    expires: float  # monotonic time the hold lapses unless renewed


class EventLog:
    """The latest `keep` pendant log entries, numbered from 0 for the pendant's life."""

    def __init__(self, keep: int = LOG_KEEP) -> None:
        self._ring: deque = deque(maxlen=keep)
        self.total = 0  # entries ever logged; the next one gets this number

    def append(self, ev: PendantEvent) -> None:
        self._ring.append(ev)
        self.total += 1

    @property
    def first(self) -> int:
        """Number of the oldest entry still kept."""
        return self.total - len(self._ring)

    def since(self, start: int) -> tuple[int, list[PendantEvent]]:
        """(number of the first entry returned, entries from `start` on that are kept)."""
        start = max(int(start), self.first)
        if start >= self.total:
            return self.total, []
        return start, list(self._ring)[start - self.first :]

    def __len__(self) -> int:
        return self.total

    def __iter__(self):
        return iter(list(self._ring))

    def __getitem__(self, i: int) -> PendantEvent:
        """Entry i counted from the newest (i < 0) or by its number (i >= 0)."""
        return self._ring[i] if i < 0 else self._ring[i - self.first]


def check_lease(hold_s: float | None) -> float:
    """A press's lease: REST_LEASE_S by default, else (0, MAX_HOLD_S] seconds."""
    if hold_s is None:
        return REST_LEASE_S
    if isinstance(hold_s, bool) or not (
        isinstance(hold_s, int | float) and math.isfinite(hold_s) and 0 < hold_s <= MAX_HOLD_S
    ):
        raise ValueError(f"hold_s must be in (0, {MAX_HOLD_S:g}] seconds, got {hold_s!r}")
    return float(hold_s)


@dataclass
class PendantEvent:
    wall_time: float  # unix time, s
    sim_time: float  # runtime clock, s
    source: str
    action: str  # press, release, stutter, step, estop, reset, mode, deadman, refused
    axis: str = ""
    direction: int = 0
    unit: str = ""
    detail: str = ""

    def to_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass
class StepRequest:
    channels: tuple[str, ...]
    direction: int
    distance: float | None = None  # m; None: the pendant's fixed step for the axis


@dataclass
class Pendant:
    """Thread-safe pendant state. sim_clock() gives the runtime's time for the log."""

    sim_clock: Callable[[], float] = lambda: 0.0
    clock: Callable[[], float] = time.monotonic  # the wall clock leases run on
    mode: str = "hold"
    step_x: float = 1.2  # m, fixed-step distance for the bridge (L_x)
    step_y: float = 0.6  # m, for the trolleys (L_y)
    step_z: float = 0.1  # m, for the hoists
    estop: bool = False
    holds: dict = field(default_factory=dict)  # (channel, source) -> Hold
    events: EventLog = field(default_factory=EventLog)
    counts: Counter = field(default_factory=Counter)
    listeners: list = field(default_factory=list)
    on_change: Callable[[str], None] | None = None  # "mode" / "steps" / "estop" changed
    # a new command (press, step, release, e-stop): the physics thread wakes for it at
    # once instead of at its next periodic wake, so press-to-motion stays short
    on_command: Callable[[], None] | None = None
    _refused: set = field(default_factory=set)  # logged once per latch
    # (channel, source) -> (released at, direction): viser holds a tick gap released,
    # which ticks resuming within STUTTER_MERGE_S take up again as the same push
    _gapped: dict = field(default_factory=dict)
    # transport kind (ws, rest) -> when its event loop last ran on time (app.api.loop_watch)
    _alive: dict = field(default_factory=dict)
    _steps: list = field(default_factory=list)
    _lock: threading.RLock = field(default_factory=threading.RLock)

    # -- log -------------------------------------------------------------------------
    def log(self, source: str, action: str, **kw: object) -> PendantEvent:
        """Append to the log (wall and simulation time), count pushes, tell listeners."""
        ev = PendantEvent(time.time(), float(self.sim_clock()), source, action, **kw)
        self.events.append(ev)
        if action in ("press", "step", "estop", "reset"):
            key = (
                action
                if action in ("estop", "reset")
                else f"{action}:{kw.get('axis')}{kw.get('direction', 0):+d}"
            )
            self.counts[key] += 1
            self.counts["total"] += 1
        for fn in list(self.listeners):
            fn(ev)
        return ev

    def _refuse(self, source: str, axis: str, direction: int, unit: int | str) -> bool:
        key = (source, axis, direction, str(unit))
        if key not in self._refused:  # a held button asks 20 times a second: say it once
            self._refused.add(key)
            self.log(source, "refused", axis=axis, direction=direction, unit=str(unit),
                     detail=ESTOP_REFUSAL)  # fmt: skip
        return False

    def _changed(self, what: str) -> None:
        if self.on_change is not None:
            self.on_change(what)

    def _commanded(self) -> None:
        if self.on_command is not None:
            self.on_command()

    @property
    def button_pushes(self) -> int:
        return self.counts["total"]

    # -- actions ---------------------------------------------------------------------
    def press(
        self,
        axis: str,
        direction: int,
        unit: int | str = "both",
        source: str = "rest",
        hold_s: float | None = None,
    ) -> bool:
        """Start a hold (hold mode) or a fixed-step move (step mode). False if refused.

        The hold lapses hold_s wall-clock seconds from now (REST_LEASE_S by default,
        at most MAX_HOLD_S) unless renewed: by the same press again or by renew().
        """
        channels = drive_axes(axis, unit)
        direction = check_direction(direction)
        lease = check_lease(hold_s)
        with self._lock:
            if self.estop:
                return self._refuse(source, axis, direction, unit)
            if self.mode == "step":
                return self.step(axis, direction, unit, source)
            expires = self.clock() + lease
            renewal = all(
                (h := self.holds.get((ch, source))) is not None and h.direction == direction
                for ch in channels
            )
            for ch in channels:
                self.holds[(ch, source)] = Hold(direction, source, lease, expires)
                self._gapped.pop((ch, source), None)
            if not renewal:  # a repeated press renews the lease; it is no new push
                self.log(source, "press", axis=axis, direction=direction, unit=str(unit))
        if not renewal:
            self._commanded()
        return True

    def renew(self, source: str) -> None:
        """The source is alive: every hold it has gets its full lease again."""
        now = self.clock()
        with self._lock:
            for (_, src), h in self.holds.items():
                if src == source:
                    h.expires = now + h.lease_s

    def tick(self, axis: str, direction: int, unit: int | str, source: str) -> None:
        """A viser on_hold tick: press on the first, renew the lease on the rest. Ticks
        that resume within STUTTER_MERGE_S of a tick-gap release (the network or the
        server was late, the hand never let go: no button-up came) take the hold up
        again as the same push, logged as a `stutter`."""
        channels = drive_axes(axis, unit)
        direction = check_direction(direction)
        with self._lock:
            if self.mode == "step":
                return  # fixed-step pushes come from clicks, not from holding
            if self.estop:
                if not any((ch, source) in self.holds for ch in channels):
                    self.press(axis, direction, unit, source)  # logged as refused
                return
            now = self.clock()
            if all((ch, source) in self.holds for ch in channels):
                for ch in channels:
                    self.holds[(ch, source)].expires = now + DEAD_MAN_GAP_S
                return
            gaps = [self._gapped.get((ch, source)) for ch in channels]
            if not all(g is not None and g[1] == direction and 0 <= now - g[0] <= STUTTER_MERGE_S
                       for g in gaps):  # fmt: skip
                self.press(axis, direction, unit, source, hold_s=DEAD_MAN_GAP_S)
                return
            for ch in channels:
                self.holds[(ch, source)] = Hold(direction, source, DEAD_MAN_GAP_S,
                                                now + DEAD_MAN_GAP_S)  # fmt: skip
                del self._gapped[(ch, source)]
            late = now - max(g[0] for g in gaps)
            self.log(source, "stutter", axis=axis, direction=direction, unit=str(unit),
                     detail=f"ticks resumed {late:.3f} s after a tick-gap release")  # fmt: skip
        self._commanded()

    def transport_alive(self, *kinds: str, now: bool = True) -> None:
        """The event loop serving these sources (ws, rest) ran on time just now; with
        now=False it is only watched from here on (not yet seen on time)."""
        t = self.clock() if now else -math.inf
        with self._lock:
            for kind in kinds:
                if now or kind not in self._alive:
                    self._alive[kind] = t

    def _lapsed(self, source: str, h: Hold, now: float) -> bool:
        """The lease ran out because the client went silent: past its deadline, and the
        loop that would have carried a renewal has run on time since (a stalled server
        holds a hold up to SERVER_STALL_S past its lease, never longer)."""
        if h.expires >= now:
            return False
        seen = self._alive.get(source.split(":", 1)[0])
        return seen is None or seen >= h.expires or now >= h.expires + SERVER_STALL_S

    def button_up(self, axis: str, direction: int, unit: int | str, source: str) -> None:
        """viser's click at pointer-up on a held button: the hand let go. The hold ends
        now (not a tick gap later) and a later tick is a new push."""
        channels = drive_axes(axis, unit)
        with self._lock:
            keys = [(ch, source) for ch in channels]
            held = [k for k in keys if k in self.holds]
            gapped = [k for k in keys if self._gapped.pop(k, None) is not None]
            for k in held:
                del self.holds[k]
            if held or gapped:
                self.log(source, "release", axis=axis, direction=int(direction),
                         unit=str(unit), detail="button up")  # fmt: skip
        if held:
            self._commanded()

    def release(
        self, axis: str | None = None, unit: int | str = "both", source: str | None = None
    ) -> None:
        """Release holds: one axis (from one source, or all), or everything."""
        with self._lock:
            chans = None if axis is None else set(drive_axes(axis, unit))
            gone = [
                k
                for k in self.holds
                if (chans is None or k[0] in chans) and (source is None or k[1] == source)
            ]
            for k in gone:
                del self.holds[k]
            for k in [
                k
                for k in self._gapped
                if (chans is None or k[0] in chans) and (source is None or k[1] == source)
            ]:
                del self._gapped[k]  # a released hold is not taken up again by a late tick
            self.log(source or "all", "release", axis=axis or "", unit=str(unit) if axis else "")
        self._commanded()

    def disconnect(self, source: str) -> None:
        """A client went away: drop its holds (dead man)."""
        with self._lock:
            gone = [k for k in self.holds if k[1] == source]
            for k in gone:
                del self.holds[k]
            for k in [k for k in self._gapped if k[1] == source]:
                del self._gapped[k]
            if gone:
                self.log(source, "deadman", detail="connection lost")

    def step(
        self, axis: str, direction: int, unit: int | str = "both", source: str = "rest",
        distance: float | None = None,
    ) -> bool:  # fmt: skip
        """Queue a fixed-step BCB move of step_x / step_y / step_z (or of `distance`)."""
        channels = drive_axes(axis, unit)
        direction = check_direction(direction)
        with self._lock:
            if self.estop:
                return self._refuse(source, axis, direction, unit)
            self._steps.append(StepRequest(channels, direction, distance))
            self.log(source, "step", axis=axis, direction=direction, unit=str(unit))
        self._commanded()
        return True

    def emergency_stop(self, source: str = "rest") -> None:
        with self._lock:
            self.estop = True
            self.holds.clear()
            self._gapped.clear()
            self._steps.clear()
            self.log(source, "estop")
        self._commanded()
        self._changed("estop")

    def reset(self, source: str = "rest") -> None:
        with self._lock:
            self.estop = False
            self._refused.clear()
            self.log(source, "reset")
        self._changed("estop")

    def set_mode(self, mode: str, source: str = "rest") -> None:
        if mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
        with self._lock:
            self.holds.clear()
            self._gapped.clear()
            self.mode = mode
            self.log(source, "mode", detail=mode)
        self._changed("mode")

    def set_steps(
        self, step_x: float | None = None, step_y: float | None = None,
        step_z: float | None = None,
    ) -> None:  # fmt: skip
        """Fixed-step distances, m (app.live.limits); all checked before any changes."""
        given = (("step_x", step_x), ("step_y", step_y), ("step_z", step_z))
        new = {n: check_step(n, v) for n, v in given if v is not None}
        with self._lock:
            for name, v in new.items():
                setattr(self, name, v)
        self._changed("steps")

    def step_distance(self, channel: str) -> float:
        """The signed drive travel of one +1 step on a channel, m (hoist up = shorter)."""
        base = channel.split("_")[0]
        return {"bridge": self.step_x, "trolley": self.step_y}.get(base, -self.step_z)

    def steps_pending(self) -> bool:
        """A step request not yet taken by the physics loop (a move about to start)."""
        with self._lock:
            return bool(self._steps)

    def waiting(self, channel: str) -> int:
        """Step requests for this channel not yet taken by the physics loop."""
        with self._lock:
            return sum(channel in req.channels for req in self._steps)

    # -- read by the runtime ------------------------------------------------------------
    def commands(self) -> tuple[dict[str, int], list[StepRequest]]:
        """Held direction per channel (expired leases dropped) and new step requests."""
        now = self.clock()
        with self._lock:
            expired = [k for k, h in self.holds.items() if self._lapsed(k[1], h, now)]
            for k in expired:
                h = self.holds.pop(k)
                if k[1].startswith("viser"):  # late ticks may take it up again
                    self._gapped[k] = (h.expires, h.direction)
            for src in sorted({k[1] for k in expired}):
                chans = ",".join(sorted(k[0] for k in expired if k[1] == src))
                if src.startswith("viser"):  # viser has no release event: a tick gap is one
                    self.log(src, "release", axis=chans, detail="tick gap")
                else:
                    self.log(src, "deadman", axis=chans, detail="hold lease ran out")
            steps, self._steps = self._steps, []
            return self.held_directions(), steps

    def held_directions(self) -> dict[str, int]:
        """Per channel, the net direction held now (leases as of the last look)."""
        with self._lock:
            dirs: dict[str, int] = {}
            for (ch, _), h in self.holds.items():
                dirs[ch] = dirs.get(ch, 0) + h.direction
        return {ch: (d > 0) - (d < 0) for ch, d in dirs.items()}

    def held_by(self, *kinds: str) -> bool:
        """Some hold comes from a source of these kinds (ws, rest: "ws:3" is a ws)."""
        with self._lock:
            return any(src.split(":", 1)[0] in kinds for _, src in self.holds)

    def state(self) -> PendantState:
        with self._lock:
            return PendantState(
                mode=self.mode,
                estop=self.estop,
                held=tuple(sorted({f"{ch}{h.direction:+d}" for (ch, _), h in self.holds.items()})),
                step_x=self.step_x,
                step_y=self.step_y,
                step_z=self.step_z,
                button_pushes=self.button_pushes,
                counts=dict(self.counts),
                events=self.events.total,
                sources=tuple(sorted({src for _, src in self.holds})),
            )
