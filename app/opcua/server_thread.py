"""An asyncua server in a thread of its own: the lifetime, the variables and the
periodic write of what changed, shared by the live crane's server and the virtual PLC.

A subclass builds its address space in `_build(idx)` (with `_var` and `_add_method`),
fills `self._values` in `_refresh()` and may read what clients wrote in `_take_writes()`;
every UPDATE period the values that changed are written, so a subscription delivers at
that rate and an unchanged value costs nothing.
"""

from __future__ import annotations

import asyncio
import contextlib
import sys
import threading
import traceback
from collections.abc import Callable

from app.opcua.names import NAMESPACE_URI
from app.opcua.security import OpcCredentials, PasswordUsers, secure

_UNSET = object()


class OpcServerThread:
    """start() binds and returns once it answers (ValueError says why it could not);
    stop() closes it; url is its endpoint."""

    NAME = "dualhoist"
    UPDATE_HZ = 20.0
    FLAG = "--opcua"  # how the user named the port, for error lines

    def __init__(self, host: str, port: int, creds: OpcCredentials | None = None) -> None:
        if not 0 < port <= 65535:
            raise ValueError(f"{self.FLAG}: the port must be 1-65535, got {port}")
        self._host, self._port = host, port
        self._creds = creds or OpcCredentials()
        self._thread: threading.Thread | None = None
        self._ready = threading.Event()
        self._error: BaseException | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._stop: asyncio.Event | None = None
        self._nodes: dict[str, tuple] = {}  # NodeId string -> (node, variant type)
        self._values: dict[str, object] = {}  # what _refresh wants the nodes to hold
        self._written: dict[str, object] = {}  # what they hold now
        self._faults = 0  # update rounds that raised (printed, the server goes on)
        self.url = f"opc.tcp://{host}:{port}/dualhoist/"

    # -- lifetime ---------------------------------------------------------------------
    def start(self, timeout: float = 30.0) -> None:
        self._check_port()
        self._thread = threading.Thread(target=self._thread_main, name=f"{self.NAME}-opcua",
                                        daemon=True)  # fmt: skip
        self._thread.start()
        if not self._ready.wait(timeout):
            raise ValueError(f"{self.FLAG}: the OPC UA server did not start in {timeout:g} s")
        if self._error is not None:
            raise ValueError(f"{self.FLAG} {self._port}: {self._error}") from None

    def _check_port(self) -> None:
        """A busy port or a bad host in one line, before asyncua logs a traceback."""
        import socket

        try:
            family = socket.getaddrinfo(self._host, self._port, type=socket.SOCK_STREAM)[0][0]
            with socket.socket(family, socket.SOCK_STREAM) as s:
                s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
                s.bind((self._host, self._port))
        except OSError as exc:
            raise ValueError(f"{self.FLAG} {self._port}: {exc.strerror or exc}") from None

    def stop(self) -> None:
        if self._loop is not None and self._stop is not None:
            self._loop.call_soon_threadsafe(self._stop.set)
        if self._thread is not None:
            self._thread.join(timeout=5)

    def _thread_main(self) -> None:
        try:
            asyncio.run(self._main())
        except BaseException as exc:  # noqa: BLE001 - told to start(), which raises it
            self._error = exc
            self._ready.set()

    async def _main(self) -> None:
        from asyncua import Server

        self._loop = asyncio.get_running_loop()
        self._stop = asyncio.Event()
        creds = self._creds
        users = None if creds.anonymous else PasswordUsers(creds.user, creds.password)
        server = Server(user_manager=users)
        await server.init()
        server.set_endpoint(self.url)
        server.set_server_name(self.NAME)
        await secure(server, creds)
        self._server = server
        idx = await server.register_namespace(NAMESPACE_URI)
        self._idx = idx
        await self._build(idx)
        self._refresh()
        await self._write_changed()
        async with server:
            self._ready.set()
            period = 1.0 / self.UPDATE_HZ
            while not self._stop.is_set():
                with contextlib.suppress(TimeoutError):
                    await asyncio.wait_for(self._stop.wait(), period)
                try:
                    await self._take_writes()
                    self._refresh()
                    await self._write_changed()
                except Exception:  # noqa: BLE001 - a bug here must not close the server
                    self._faults += 1
                    if self._faults <= 3:  # said, not repeated 100 times a second
                        traceback.print_exc(file=sys.stderr)

    # -- for subclasses ---------------------------------------------------------------
    async def _build(self, idx: int) -> None:
        raise NotImplementedError

    def _refresh(self) -> None:
        raise NotImplementedError

    async def _take_writes(self) -> None:
        """Read what clients wrote (setpoints, a watchdog); nothing by default."""

    async def _object(self, parent, path: str, name: str):  # noqa: ANN001, ANN202
        from asyncua import ua

        return await parent.add_object(
            ua.NodeId(path, self._idx), ua.QualifiedName(name, self._idx)
        )

    async def _var(self, parent, path: str, value: object, vtype=None, writable: bool = False):  # noqa: ANN001, ANN202
        """A variable with NodeId string `path` (its browse name: the last part)."""
        from asyncua import ua

        vt = vtype or (ua.VariantType.Boolean if isinstance(value, bool)
                       else ua.VariantType.Double if isinstance(value, float)
                       else ua.VariantType.String if isinstance(value, str)
                       else ua.VariantType.Int32)  # fmt: skip
        name = path.rsplit(".", 1)[-1]
        idx = self._idx
        node = await parent.add_variable(
            ua.NodeId(path, idx), ua.QualifiedName(name, idx), ua.Variant(value, vt)
        )
        if writable:
            await node.set_writable()
        self._nodes[path] = (node, vt)
        self._values[path] = value
        return node

    def _read_stamped(self, path: str) -> tuple[object, float | None, float | None]:
        """A node's value, when its writer says it held (the source timestamp) and when
        the write arrived (the server's), epoch s; None where not stamped."""
        node, _ = self._nodes[path]
        dv = self._server.read_attribute_value(node.nodeid)
        src, srv = dv.SourceTimestamp, dv.ServerTimestamp
        return (dv.Value.Value, None if src is None else src.timestamp(),
                None if srv is None else srv.timestamp())  # fmt: skip

    def _read(self, path: str) -> object:
        """A node's value as a client last wrote it (local: no round trip)."""
        node, _ = self._nodes[path]
        return self._server.read_attribute_value(node.nodeid).Value.Value

    async def _add_method(self, parent, path: str, fn: Callable, args: list, out: list,
                          refused: Callable[[str], None]) -> None:  # noqa: ANN001 # fmt: skip
        from asyncua import ua

        name = path.rsplit(".", 1)[-1]
        await parent.add_method(ua.NodeId(path, self._idx), ua.QualifiedName(name, self._idx),
                                _method(fn, refused), args, out)  # fmt: skip

    async def _write_changed(self) -> None:
        from asyncua import ua

        for key, (node, vt) in self._nodes.items():
            value = self._values.get(key, _UNSET)
            if value is _UNSET or self._written.get(key, _UNSET) == value:
                continue
            self._written[key] = value
            if value is None:  # hidden (a blind trial): no value, and a status saying so
                dv = ua.DataValue(StatusCode_=ua.StatusCode(ua.StatusCodes.BadNotReadable))
            else:
                dv = ua.DataValue(ua.Variant(value, vt))
            await self._server.write_attribute_value(node.nodeid, dv)


def _method(fn: Callable, refused: Callable[[str], None]) -> Callable:
    """An asyncua method callback: Variants in and out. A ValueError (a bad axis,
    direction or lease) is the client's BadInvalidArgument with its reason logged;
    never a dead server or a traceback."""

    def call(parent, *args):  # noqa: ANN001, ANN202
        from asyncua import ua

        try:
            out = fn(*[a.Value for a in args])
        except (ValueError, TypeError) as exc:
            refused(str(exc))
            return ua.StatusCode(ua.StatusCodes.BadInvalidArgument)
        if out is None:
            return []
        return [ua.Variant(out, ua.VariantType.Boolean)]

    return call
