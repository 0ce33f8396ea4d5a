"""A wall clock the test moves by hand: the pendant's leases run on it (Runtime(clock=)),
so a test that simulates seconds of crane time never races the real wall clock."""

from __future__ import annotations


class HandClock:
    def __init__(self, start: float = 1000.0) -> None:
        self.now = float(start)

    def __call__(self) -> float:
        return self.now

    def advance(self, seconds: float) -> None:
        self.now += float(seconds)
