"""A stand-in for an open page on a viser server, for tests that need one without a
browser: viser's own websocket handshake (its versioned subprotocol), then the camera
message a page sends first (viser counts a client from it), every message read and
dropped on a thread of its own, closed on exit."""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Iterator

import msgspec
import viser
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect


@contextlib.contextmanager
def open_page(port: int, path: str = "") -> Iterator[None]:
    """path: the page's own ("/participant"), which viser's page puts in its websocket's"""
    ws = connect(f"ws://127.0.0.1:{port}{path}", subprotocols=[f"viser-v{viser.__version__}"],
                 max_size=None)  # fmt: skip
    ws.send(msgspec.msgpack.encode({
        "type": "ViewerCameraMessage", "wxyz": [1.0, 0.0, 0.0, 0.0],
        "position": [0.0, -10.0, 3.0], "fov": 1.0, "near": 0.01, "far": 100.0,
        "image_height": 480, "image_width": 640, "look_at": [0.0, 0.0, 0.0],
        "up_direction": [0.0, 0.0, 1.0],
    }))  # fmt: skip

    def drain() -> None:
        with contextlib.suppress(ConnectionClosed, OSError):
            for _ in ws:
                pass

    reader = threading.Thread(target=drain, daemon=True)
    reader.start()
    try:
        yield
    finally:
        ws.close()
        reader.join(timeout=5)
