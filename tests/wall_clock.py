"""A wall clock the test moves by hand: the pendant's leases run on it (Runtime(clock=)),
so a test that simulates seconds of crane time never races the real wall clock."""

from __future__ import annotations

import threading
import time


class HandClock:
    def __init__(self, start: float = 1000.0) -> None:
        self.now = float(start)

    def __call__(self) -> float:
        return self.now

    def advance(self, seconds: float) -> None:
        self.now += float(seconds)


def clock_pairs(rt, sim_span: float) -> tuple[float, float]:
    """(simulated, wall) seconds between two observer calls sim_span apart, both
    clocks read at the same instant on the physics thread (no sleeps: its own events)."""
    seen: list[tuple[float, float]] = []
    done = threading.Event()

    def watch(r) -> None:
        seen.append((r.sim_time, time.monotonic()))
        if seen[-1][0] - seen[0][0] >= sim_span:
            r.remove_observer(watch)
            done.set()

    rt.add_observer(watch)
    assert done.wait(10 * sim_span + 5), "the physics thread did not run"
    return seen[-1][0] - seen[0][0], seen[-1][1] - seen[0][1]
