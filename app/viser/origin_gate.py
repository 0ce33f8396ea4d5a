"""An origin check for viser's websocket, which viser 1.1 does not have.

Viser serves its page and its websocket from one `websockets` server, with no
authentication and no Origin check, so any web page the user visits could open
ws://127.0.0.1:8080 and press the pendant's buttons. Viser builds that server
inside ViserServer(); while one is being built we hand websockets' `serve` a
process_request that refuses a handshake whose Host or Origin the policy rejects
(403), then give viser's own handler the request as before.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from http import HTTPStatus

import websockets.asyncio.server as ws_server

HandshakeCheck = Callable[[str | None, str, str | None], bool]  # origin, host, fetch site
_patching = threading.Lock()


@contextmanager
def origin_checked(check: HandshakeCheck) -> Iterator[None]:
    """Servers `websockets` starts inside this block refuse handshakes `check` rejects."""
    original = ws_server.serve

    def serve(*args, process_request=None, **kwargs):
        def gate(connection, request):
            h = request.headers
            if h.get("Upgrade", "").lower() == "websocket" and not check(
                h.get("Origin"), h.get("Host", ""), h.get("Sec-Fetch-Site")
            ):
                return connection.respond(HTTPStatus.FORBIDDEN, "foreign origin or host\n")
            return process_request(connection, request) if process_request else None

        return original(*args, process_request=gate, **kwargs)

    with _patching:
        ws_server.serve = serve
        try:
            yield
        finally:
            ws_server.serve = original
