"""The live crane's physics loop: the thread that steps the plant at a fixed rate locked
to the wall clock, reads the pendant once per batch and runs the compiled drive chain.

A part of app.live.runtime.Runtime (its state lives there, behind the owner's lock);
nothing outside app/live uses it directly. An exception inside a batch never kills the
thread: it latches a fault (axes stopped, the reason in the state) that reset clears.
"""

from __future__ import annotations

import sys
import threading
import time
import traceback

import numpy as np

from app.infra.thread_name import name_this_thread
from app.live.channels import run_ticks
from app.live.limits import MAX_BATCH, SNAPSHOT_HZ, TIME_SCALE_RANGE, WAKE_SIM_S
from app.live.pendant import StepRequest
from app.live.trial_lock import ConflictError

# A plant that is a real crane (serve --plant) runs on the wall clock: it cannot pause,
# go faster or be stepped ahead, and it must be told to stop (a simulation just stops
# being stepped). It says so by these two members; a Simulator has neither.
#   plant.halt(why): command every drive to rest now (a fault latched on our side)
#   plant.stream_s: the command leaves at least this often (wall s), so a shaped move's
#   accelerations reach the drives within it of when they change
WALL_CLOCK = "a real crane runs on the wall clock"


class PhysicsLoop:
    """Stepping, the thread, pause and time scale (mixed into Runtime)."""

    def _commands(self) -> np.ndarray:
        """Read the pendant once for a batch: e-stop, new fixed steps queued; returns the
        held direction per channel (the drive's sign: hoist up = shorter cable)."""
        held, steps = self._pendant.commands()
        if self._pendant.estop:
            for ch in self._channels.values():
                if not ch.stopping and not ch.idle:
                    ch.emergency_stop()
        for req in steps:
            self._queue_step(req)
        out = np.zeros(len(self.CHANNELS), np.int64)
        if not self._pendant.estop:
            for k, name in enumerate(self.CHANNELS):
                d = held.get(name, 0)
                out[k] = -d if name.startswith("hoist") else d
        return out

    def _queue_step(self, req: StepRequest) -> None:
        for name in req.channels:
            d = self._pendant.step_distance(name) if req.distance is None else req.distance
            self._channels[name].queue_move(req.direction * d)

    def _run(self, n: int) -> None:
        """n physics ticks; an exception latches a fault instead of escaping."""
        try:
            self._run_batches(n)
        except Exception as exc:  # the thread must not die: stop the axes, say why
            self._latch_fault(f"internal_error: {exc!r}")
            traceback.print_exc(file=sys.stderr)
        self._stepped.notify_all()  # state_after's waiters (held: the caller has the lock)

    def _run_batches(self, n: int) -> None:
        """n physics ticks in batches of at most MAX_BATCH: the pendant read once per
        batch, the drive chain compiled (app.live.chain), the plant in one call; a batch
        ends where the observers are due (every OBSERVE_S) and at a fault."""
        every = self._observe_every
        while n > 0:
            if self._fault:
                return
            held = self._commands()
            m = min(n, MAX_BATCH)
            if self._observers:
                m = min(m, every - self._steps % every)
            acc = self._acc[:m]
            chans = [self._channels[name] for name in self.CHANNELS]
            dp, dv = self._sim.dp, self._sim.dv
            run_ticks(chans, held, dp, dv, self._h, self._guard, self.GUARDED, acc)
            done = self._sim.run_steps(acc, self._h)
            for k in range(done):
                if self._accel_log is not None:
                    self._accel_log.append((self._sim_time, float(acc[k, 0]), float(acc[k, 2])))
                self._sim_time += self._h
            self._steps += done
            n -= done
            if self._observers and self._steps % every == 0:
                for fn in list(self._observers):
                    try:
                        fn(self)
                    except Exception as exc:  # an observer's bug must not stop the crane
                        self.remove_observer(fn)
                        self._pendant.log("runtime", "observer_error", detail=repr(exc))
            if self._sim.status != "ok":
                self._latch_fault(self._sim.status)
                return

    def _latch_fault(self, why: str) -> None:
        """Stop every axis at full deceleration and hold the reason until reset."""
        self._fault = why
        for ch in self._channels.values():
            ch.emergency_stop()
        halt = getattr(self._sim, "halt", None)
        if halt is not None:  # no more batches run: a real crane's drives stop now
            halt(why)
        self._pendant.release()
        self._pendant.log("runtime", "fault", detail=why)
        self._bus.publish(self._fault_event(why))

    def advance(self, seconds: float, publish: bool = True) -> None:
        """Step the physics by `seconds` of simulated time at once (tests, headless).
        `publish` False skips the snapshot (a headless study bot reads the pose itself
        and nobody watches: the snapshot would be a fifth of its time)."""
        with self._lock:
            if self._on_wall_clock():
                raise ConflictError(f"stepping ahead: {WALL_CLOCK}")
            self._run(int(round(seconds * self._rate_hz)))
            if publish:
                self._publish()

    # -- thread -------------------------------------------------------------------------
    def start(self) -> None:
        if self._thread is not None:
            return
        self._running = True
        self._thread = threading.Thread(target=self._loop, name="dualhoist-physics", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._running = False
        if self._thread is not None:
            self._thread.join(timeout=2)
            self._thread = None

    def _on_wall_clock(self) -> bool:
        return hasattr(self._sim, "stream_s")

    @property
    def wall_clock_only(self) -> bool:
        """A real crane: no pause, no time scale but 1, no stepping ahead."""
        return self._on_wall_clock()

    def pause(self) -> None:
        with self._lock:
            if self._on_wall_clock():  # the command would freeze with the drives moving
                raise ConflictError(f"pause: {WALL_CLOCK} (stop it with the pendant or e-stop)")
            self._paused = True

    def resume(self) -> None:
        with self._lock:
            self._paused = False

    def set_time_scale(self, scale: float) -> None:
        """Run the clock `scale` times faster than the wall clock (0.1-16)."""
        lo, hi = TIME_SCALE_RANGE
        if isinstance(scale, bool) or not isinstance(scale, int | float):
            raise ValueError(f"time_scale: a number within {lo:g}-{hi:g}, got {scale!r}")
        scale = float(scale)
        if not lo <= scale <= hi:
            raise ValueError(f"time_scale: must be within {lo:g}-{hi:g}, got {scale}")
        with self._lock:
            self._locked("time_scale")
            if scale != 1.0 and self._on_wall_clock():
                raise ConflictError(f"time_scale: {WALL_CLOCK}: only 1")
            self._time_scale = scale

    @property
    def running(self) -> bool:
        """True when the physics thread steps the crane (False: headless, advance())."""
        return self._thread is not None

    def _loop(self) -> None:
        name_this_thread("dh-physics")
        t0 = time.monotonic()  # wall time at which `done` steps would be due
        done = 0
        scale = self._time_scale
        next_pub = t0  # snapshots on their own schedule, SNAPSHOT_HZ, whatever wakes us
        cpu0 = time.thread_time()
        cpu_t0 = t0
        woken = False  # a pendant command woke the loop
        while self._running:
            now = time.monotonic()
            with self._lock:
                if self._paused or self._time_scale != scale:
                    # the wall clock does not run while paused; a new scale starts from now
                    scale = self._time_scale
                    t0, done = now, 0
                due = int((now - t0) * self._rate_hz * scale) - done
                if due > self._rate_hz * scale * 0.25:  # a quarter second behind: skip it
                    self._overruns += 1
                    t0, done, due = now, 0, 0
                if woken and due == 0 and not self._paused:
                    # the command's first tick now, not at the next period: one tick
                    # ahead of the wall clock at most (ahead, due < 0: nothing forced)
                    due = 1
                if due > 0:
                    self._run(due)
                    done += due
                if now >= next_pub:
                    self._cpu_share = (time.thread_time() - cpu0) / max(now - cpu_t0, 1e-9)
                    try:
                        self._publish()
                    except Exception as exc:  # a snapshot bug must not kill the thread
                        if not self._fault:
                            self._latch_fault(f"internal_error: {exc!r}")
                    next_pub = max(next_pub + 1.0 / SNAPSHOT_HZ, now)
            # each wake costs tens of microseconds of CPU here, whatever it does: wake for
            # the next snapshot and step what is due in one go, or at once for a pendant
            # command (press-to-motion does not wait for the period)
            # (and at least every WAKE_SIM_S of simulated time: a fast clock must not
            # run half a second between two looks at the pendant)
            period = min(next_pub - time.monotonic(), WAKE_SIM_S / scale,
                         getattr(self._sim, "stream_s", WAKE_SIM_S))  # fmt: skip
            woken = self._wake.wait(max(0.0, period))
            self._wake.clear()
