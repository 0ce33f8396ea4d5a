"""uvicorn's server, looking at itself once a second instead of ten times.

uvicorn's main loop wakes every 0.1 s to see whether it should exit (and to stamp its
Date header once a second). On an idle `serve` that was 0.3 % of a core, most of what
the server cost beyond its physics thread (issue 32: at most physics + 0.5 %). Here it
wakes once a second, and at once when a signal asks it to stop."""

from __future__ import annotations

import asyncio
import contextlib
from types import FrameType

import uvicorn

TICK_S = 1.0
TENTHS = 10  # uvicorn's on_tick counts its 0.1 s ticks (the Date header: every 10th)


class QuietServer(uvicorn.Server):
    async def main_loop(self) -> None:
        self._quiet_loop = asyncio.get_running_loop()
        self._quiet_wake = asyncio.Event()
        counter = 0
        while not await self.on_tick(counter):
            counter = (counter + TENTHS) % 864000
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(self._quiet_wake.wait(), TICK_S)

    def handle_exit(self, sig: int, frame: FrameType | None) -> None:
        super().handle_exit(sig, frame)
        loop = getattr(self, "_quiet_loop", None)
        if loop is not None:  # the handler runs between the loop's waits: wake it
            loop.call_soon_threadsafe(self._quiet_wake.set)
