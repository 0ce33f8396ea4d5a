"""The API's event loop watches itself for the pendant's leases (app.live.limits
SERVER_STALL_S): a websocket heartbeat or a repeated REST press renews a hold only when
this loop reads it, so a loop that stalls (a blocking call, a long garbage collection)
would make a heartbeating client's hold lapse. Every WATCH_S the loop says it ran on time;
after a stall it says nothing for CATCH_UP_S, so the renewals queued meanwhile (and a
client slowed by the same load) are read before the leases are judged again.

With no ws or REST hold in force there is no lease to judge, and the watch looks only
every IDLE_WATCH_S: a press from those sources wakes it at once (issue 32: an idle
server costs its physics thread and next to nothing else)."""

from __future__ import annotations

import asyncio
import contextlib
import sys
import time

from app.live.runtime import Runtime

WATCH_S = 0.05  # how often the loop looks at itself
# a wake this late is still on time: a loop lagging 0.1 s still reads a heartbeat sent
# every 0.1 s well within its 0.5 s lease (a busy machine lags it tens of ms)
PUNCTUAL_S = 0.1
CATCH_UP_S = 0.25  # after a late wake, on time this long before the loop says so again
REPORT_S = 0.25  # a stall this long is told on stderr (the server's log)
KINDS = ("ws", "rest")  # the sources this loop serves
IDLE_WATCH_S = 1.0  # the look with no hold to judge (a press wakes the watch sooner)


async def watch(rt: Runtime) -> None:
    loop = asyncio.get_running_loop()
    rt.transport_alive(*KINDS, now=False)  # watched from here on
    wake = asyncio.Event()
    idle = False

    def heard(ev) -> None:  # a pendant entry, on whichever thread made it
        if idle and ev.source.split(":", 1)[0] in KINDS:
            loop.call_soon_threadsafe(wake.set)

    unsubscribe = rt.subscribe_pendant(heard)
    due = loop.time() + WATCH_S
    on_time_since = loop.time()
    # what a stall was made of: this loop thread's own CPU, and the whole process's
    # (its other threads: physics, the viser scene) over the same span
    cpu, proc = time.thread_time(), time.process_time()
    try:
        while True:
            wake.clear()
            idle = True  # before the look: a press landing during it still wakes the wait
            idle = not rt.held_by(*KINDS)
            if idle:
                due += IDLE_WATCH_S - WATCH_S
                with contextlib.suppress(TimeoutError):
                    await asyncio.wait_for(wake.wait(), max(0.0, due - loop.time()))
                idle = False
                due = min(due, loop.time())  # woken early by a press: on time
            else:
                await asyncio.sleep(max(0.0, due - loop.time()))
            now, cpu_now, proc_now = loop.time(), time.thread_time(), time.process_time()
            if now - due > PUNCTUAL_S:
                on_time_since = now  # a stall: it counts again once it has caught up
                if now - due > REPORT_S:
                    # little CPU of its own: no callback of ours blocked it; it waited for
                    # the GIL (the process busy) or for a core (the process idle too)
                    say = (f"dualhoist: the API's event loop stalled {now - due + WATCH_S:.2f}"
                           f" s: its own CPU {cpu_now - cpu:.2f} s, the process's"
                           f" {proc_now - proc:.2f} s (holds were kept: a stall is not the"
                           " client's silence)")  # fmt: skip
                    print(say, file=sys.stderr, flush=True)
            elif now - on_time_since >= CATCH_UP_S:
                rt.transport_alive(*KINDS)
            due, cpu, proc = now + WATCH_S, cpu_now, proc_now
    finally:
        unsubscribe()
