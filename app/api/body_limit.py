"""A cap on request bodies, checked before any route parses one.

Parsing JSON holds the GIL: a 15 MB body stalls the 1 kHz physics thread for half
a second before validation could refuse it. The largest legitimate body (a
1000-impulse shaper) is about 40 kB, so anything over MAX_BODY_BYTES gets 413
unread (by Content-Length) or as soon as the stream passes the cap.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

from app.infra.json_depth import MAX_DEPTH, too_deep

MAX_BODY_BYTES = 1_000_000


@dataclass
class BodyLimit:
    app: object
    limit: int = MAX_BODY_BYTES

    async def __call__(self, scope, receive, send) -> None:
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        length = dict(scope["headers"]).get(b"content-length")
        if length is not None and (not length.isdigit() or int(length) > self.limit):
            return await self._refuse(send)
        chunks, size = [], 0
        while True:  # read the (bounded) body here, then hand it on whole
            msg = await receive()
            if msg["type"] != "http.request":
                chunks = None  # disconnected: let the app see it
                first = msg
                break
            size += len(msg.get("body", b""))
            if size > self.limit:
                return await self._refuse(send)
            chunks.append(msg.get("body", b""))
            if not msg.get("more_body", False):
                break
        if chunks is None:
            pending = [first]
        else:
            body = b"".join(chunks)
            where = too_deep(body)
            if where is not None:  # parsing it would overflow the recursion limit: a 422
                return await self._too_deep(send, where)
            pending = [{"type": "http.request", "body": body, "more_body": False}]

        async def replay():
            return pending.pop(0) if pending else await receive()

        return await self.app(scope, replay, send)

    async def _too_deep(self, send, field: str) -> None:
        msg = f"nested deeper than {MAX_DEPTH} levels: no dualhoist body does"
        loc = ["body", field] if field else ["body"]
        body = json.dumps({"detail": [{"loc": loc, "msg": msg, "type": "value_error"}]}).encode()
        await send({"type": "http.response.start", "status": 422,
                    "headers": [(b"content-type", b"application/json"),
                                (b"content-length", str(len(body)).encode())]})  # fmt: skip
        await send({"type": "http.response.body", "body": body})

    async def _refuse(self, send) -> None:
        body = json.dumps(
            {"detail": f"request body over {self.limit} bytes (a 1000-impulse shaper is ~40 kB)"}
        ).encode()
        await send({"type": "http.response.start", "status": 413,
                    "headers": [(b"content-type", b"application/json"),
                                (b"content-length", str(len(body)).encode())]})  # fmt: skip
        await send({"type": "http.response.body", "body": body})
