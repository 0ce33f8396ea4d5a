"""The API's access policy on viser's port too, which viser 1.1 has none of.

Viser serves its page, its assets and its websocket from one `websockets` server, with
no authentication and no Origin check: any web page the user visits could open
ws://127.0.0.1:8080 and press the pendant's buttons, and with a token required the
scene would still open without it. Viser builds that server inside ViserServer(); while
one is being built we hand websockets' `serve` a process_request that applies the same
AccessPolicy as the API's middleware to every request (Host; Origin on the websocket;
the token on everything), then gives viser's own handler the request as before. A page
opened with ?token= gets the token as the same cookie the API sets, so its assets and
its websocket carry it. The gate also reads whose page it is (app/viser/roles.py).

Why a gate and not a proxy through the API's port: the gate adds no hop to the 30 Hz
scene stream and no second copy of viser's protocol to keep in step with viser.
"""

from __future__ import annotations

import threading
from collections.abc import Iterator
from contextlib import contextmanager

import websockets.asyncio.server as ws_server

from app.infra.access import AccessPolicy
from app.viser.roles import page_role, route

_patching = threading.Lock()


@contextmanager
def access_checked(policy: AccessPolicy) -> Iterator[None]:
    """Servers `websockets` starts inside this block apply `policy` to every request."""
    original = ws_server.serve

    def serve(*args, process_request=None, **kwargs):
        def gate(connection, request):
            headers = {k.lower(): v for k, v in request.headers.raw_items()}
            upgrade = headers.get("upgrade", "").lower() == "websocket"
            refusal = policy.request_refusal(headers, request.path, websocket=upgrade)
            if refusal is not None:
                status, why = refusal
                return connection.respond(status, why + "\n")
            role, served = route(request.path)
            page_role.set(role)  # this connection's task, and the tasks its handler starts
            request.path = served  # /participant is viser's page, as / is
            response = process_request(connection, request) if process_request else None
            cookie = policy.cookie_for(request.path)
            if response is not None and cookie is not None:
                response.headers["Set-Cookie"] = cookie
            return response

        return original(*args, process_request=gate, **kwargs)

    with _patching:
        ws_server.serve = serve
        try:
            yield
        finally:
            ws_server.serve = original
