"""Several stations behind one API port (`serve --cranes N`, issue 32).

Each crane has its own REST app (its runtime, pendant, leases, trial lock, study slot
and identification slot), built by `create_app` as for one crane. This ASGI router sends
`/api/cranes/{i}/...` to crane i's app as `/api/...` (1-based), and every other path to
crane 1's, so today's `/api/...` paths, `/docs` and the pendant page stay crane 1's. A
number past the last crane is a 404 naming the range. The API's event-loop watch (the
pendant's leases: app.api.loop_watch) runs for every crane's runtime from one lifespan.
"""

from __future__ import annotations

import asyncio
import json
import re
from collections.abc import Awaitable, Callable, Sequence

from app.api import loop_watch
from app.live.runtime import Runtime

Scope = dict
Receive = Callable[[], Awaitable[dict]]
Send = Callable[[dict], Awaitable[None]]
App = Callable[[Scope, Receive, Send], Awaitable[None]]

_CRANE_PATH = re.compile(r"^/api/cranes/(\d{1,4})(/.*)?$")


class CraneRouter:
    def __init__(self, apps: Sequence[App], watched: Sequence[Runtime] = ()) -> None:
        """apps: crane 1's first; watched: runtimes past crane 1's whose leases the
        loop watch serves (crane 1's app watches its own)."""
        if not apps:
            raise ValueError("a crane router needs at least one crane")
        self.apps = list(apps)
        self.watched = list(watched)

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] == "lifespan":
            await self.apps[0](scope, self._with_watches(receive), send)
            return
        m = _CRANE_PATH.match(scope.get("path", ""))
        if m is None:
            await self.apps[0](scope, receive, send)
            return
        i = int(m.group(1))
        if not 1 <= i <= len(self.apps):
            await _not_found(scope, send, f"crane {i}: this server runs cranes 1-{len(self.apps)}")
            return
        path = "/api" + (m.group(2) or "/")
        await self.apps[i - 1]({**scope, "path": path, "raw_path": path.encode()}, receive, send)

    def _with_watches(self, receive: Receive) -> Receive:
        tasks: list[asyncio.Task] = []

        async def wrapped() -> dict:
            msg = await receive()
            if msg["type"] == "lifespan.startup":
                tasks.extend(asyncio.create_task(loop_watch.watch(rt)) for rt in self.watched)
            elif msg["type"] == "lifespan.shutdown":
                for t in tasks:
                    t.cancel()
            return msg

        return wrapped


async def _not_found(scope: Scope, send: Send, why: str) -> None:
    if scope["type"] == "websocket":
        await send({"type": "websocket.close", "code": 4404, "reason": why})
        return
    body = json.dumps({"detail": why}).encode()
    await send({"type": "http.response.start", "status": 404,
                "headers": [(b"content-type", b"application/json"),
                            (b"content-length", str(len(body)).encode())]})  # fmt: skip
    await send({"type": "http.response.body", "body": body})
