"""`dualhoist serve`: the live crane: physics thread, viser scene and the REST API."""

from __future__ import annotations

import argparse
import gc
import signal
from pathlib import Path

MAX_CRANES = 20
MAP_NICE = 10  # the mode maps' children: background work, below the live cranes

EPILOG = """Open the 3D scene (viser URL) to drive the crane with its pendant panel; the
stand-alone pendant page is at API_URL/static/pendant.html; REST docs at API_URL/docs.
Ports 0 pick free ports. --cranes 3 runs three stations in one process (one database,
the crane in every trial row): http://HOST:8080, :8081 and :8082 for the scenes, and
/api/cranes/2/state for crane 2's state.

Who may drive: requests that change state and websockets are taken from the page's
own origin, from origins given with --allow-origin, and from clients that send no
Origin (curl, scripts). Off loopback (--host 0.0.0.0) a token is required: --token,
$DUALHOIST_TOKEN, or one generated and printed in the URLs. The 3D scene's port sits
behind the same checks (its page, assets and websocket need the token too): open the
printed scene URL, which carries it."""


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "serve",
        help="run the live crane (3D scene + REST API)",
        description="Start the simulated crane with its viser scene and REST API.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--host", default="127.0.0.1", help="interface to bind (default 127.0.0.1)")
    p.add_argument("--api-port", type=int, default=8000, help="REST API port (default 8000)")
    p.add_argument("--viser-port", type=int, default=8080, help="3D scene port (default 8080)")
    p.add_argument(
        "--data-dir", default="data", help="where the SQLite file lives (default ./data)"
    )
    p.add_argument(
        "--rate", type=float, default=1000.0, help="physics steps per second (default 1000)"
    )
    p.add_argument(
        "--preset",
        default="nominal",
        metavar="NAME",
        help="crane setup: nominal, study, study-measured or a saved preset",
    )
    p.add_argument(
        "--cranes", type=int, default=1, metavar="N",
        help=f"run N independent simulated cranes (1-{MAX_CRANES}): crane i's scene on "
        "--viser-port + i - 1, its REST under /api/cranes/i/ (crane 1 also at /api/)",
    )  # fmt: skip
    p.add_argument(
        "--allow-origin",
        action="append",
        default=[],
        metavar="ORIGIN",
        help="another web origin allowed to drive, e.g. http://lab-pc:3000 (repeatable)",
    )
    p.add_argument(
        "--token",
        default=None,
        help="token every client must show (default $DUALHOIST_TOKEN; generated off loopback)",
    )
    g = p.add_argument_group(
        "OPC UA", "the live crane as an OPC UA server (off by default; see README, OPC UA)"
    )
    g.add_argument(
        "--opcua",
        nargs="?",
        type=int,
        const=4840,
        default=None,
        metavar="PORT",
        help="serve the crane over OPC UA on PORT (default 4840) at opc.tcp://HOST:PORT/dualhoist/",
    )
    g.add_argument(
        "--opcua-user",
        default=None,
        metavar="NAME",
        help="require this user (password in $DUALHOIST_OPCUA_PASSWORD); needed off loopback",
    )
    g.add_argument("--opcua-cert", default=None, metavar="FILE",
                   help="server certificate (PEM/DER): encrypt with Basic256Sha256")  # fmt: skip
    g.add_argument("--opcua-key", default=None, metavar="FILE",
                   help="the certificate's private key")  # fmt: skip
    pl = p.add_argument_group(
        "a crane behind OPC UA", "drive a PLC instead of the simulation (see README, OPC UA)"
    )
    pl.add_argument(
        "--plant", default=None, metavar="URL",
        help="the crane's PLC, opc.tcp://HOST:PORT[/path] (default: the simulation)",
    )  # fmt: skip
    pl.add_argument(
        "--plant-map", default=None, metavar="FILE",
        help="JSON: which PLC node is which (default: virtual-plc's names)",
    )  # fmt: skip
    pl.add_argument(
        "--plant-user", default=None, metavar="NAME",
        help="the PLC's user (password in $DUALHOIST_PLANT_PASSWORD)",
    )  # fmt: skip
    p.set_defaults(func=run)


def _shown_host(host: str) -> str:
    """The host name to print in URLs: this machine's name for a wildcard bind."""
    import socket

    return socket.gethostname() if host in ("0.0.0.0", "::", "") else host


def listen_socket(host: str, port: int):
    """The API's listening socket. Made as an IPPROTO_TCP socket with TCP_NODELAY:
    asyncio sets TCP_NODELAY only on connections whose socket says IPPROTO_TCP, and
    without it every kept-alive request waited ~40 ms for a delayed ACK (Nagle)."""
    import socket

    try:
        family = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)[0][0]
    except socket.gaierror as exc:
        raise ValueError(f"--host {host}: {exc.strerror}") from None
    sock = socket.socket(family, socket.SOCK_STREAM, socket.IPPROTO_TCP)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    try:
        sock.bind((host, port))
    except OSError as exc:
        raise ValueError(f"--api-port {port}: {exc.strerror}") from None
    return sock


def _plant_link(args: argparse.Namespace):  # noqa: ANN202 - app.opcua.plc_link.PlcLink
    """The link to --plant's PLC, connected and its nodes checked (ValueError if not)."""
    if args.plant is None:
        if args.plant_map or args.plant_user:
            raise ValueError("--plant-map and --plant-user need --plant URL")
        return None
    import os

    from app.opcua.mapping import load_map
    from app.opcua.plc_link import PASSWORD_ENV, PlcLink

    nodes = load_map(args.plant_map)
    password = os.environ.get(PASSWORD_ENV)
    if args.plant_user is not None and password is None:
        raise ValueError(f"--plant-user {args.plant_user}: set the password in ${PASSWORD_ENV}")
    link = PlcLink(args.plant, nodes, args.plant_user, password)
    link.connect()
    return link


def run(args: argparse.Namespace) -> int:
    import os

    import uvicorn

    from app.cli.quiet_uvicorn import QuietServer
    from app.design.jobs import DesignRunner
    from app.infra.access import TOKEN_ENV, policy_for
    from app.live.mode_follow import SharedMaps
    from app.live.runtime import Runtime
    from plant import ModeMap, preset

    for name in ("api_port", "viser_port"):
        if not 0 <= getattr(args, name) <= 65535:
            raise ValueError(f"--{name.replace('_', '-')} must be 0-65535")
    n = args.cranes
    if not 1 <= n <= MAX_CRANES:
        raise ValueError(f"--cranes must be 1-{MAX_CRANES}, got {n}")
    if n > 1 and (args.plant is not None or args.opcua is not None):
        raise ValueError("--cranes: several simulated cranes; --plant and --opcua drive one")
    if n > 1 and args.viser_port and args.viser_port + n - 1 > 65535:
        raise ValueError(f"--viser-port {args.viser_port}: no room for {n} cranes' ports")
    try:
        access = policy_for(args.host, args.token or os.environ.get(TOKEN_ENV), args.allow_origin)
    except ValueError as exc:
        raise ValueError(f"--allow-origin: {exc}") from None
    opc_creds = None
    if args.opcua is not None:  # refused before anything binds: no half-started server
        from app.opcua.security import credentials_for

        if not 0 < args.opcua <= 65535:
            raise ValueError("--opcua: the port must be 1-65535")
        opc_creds = credentials_for(args.host, args.opcua_user, args.opcua_cert, args.opcua_key)
    # the one full collection, before the PLC link and the physics run: it holds the
    # GIL for 0.15 s here and three times that on a busy host, where, done last, it
    # stalled a running link past its 0.5 s answer timeout (the crane reported
    # link_lost at start-up) and the physics past its quarter-second catch-up. The
    # stations' modules come first, and all of it is frozen, so the collector's own
    # full passes while the stations are built scan only what they build
    from app.api import create_app  # noqa: F401 - imported for the freeze, used below
    from app.viser.app import ViserApp  # noqa: F401

    gc.collect()
    gc.freeze()
    link = _plant_link(args)  # an unreachable PLC or a bad mapping: one line, before all
    # the same access policy gates viser's port (app.viser.origin_gate): host, origin, token
    sock = listen_socket(args.host, args.api_port)  # a bad host or busy port fails first
    Path(args.data_dir).mkdir(parents=True, exist_ok=True)
    from app.infra.storage import Store

    store = Store(args.data_dir)
    if store.aborted_at_open:
        print(f"dualhoist: marked {store.aborted_at_open} trial(s) left running by a stopped"
              " process as aborted")  # fmt: skip
    # each configuration's mode map (modes over cable lengths) is built in a child, one
    # at a time and niced: `--cranes 20` starts 20 maps, which must not starve the
    # physics threads of a core (a crane skips when it falls a quarter second behind)
    maps = DesignRunner(budget_s=120.0, workers=1, nice=MAP_NICE)
    plant = None
    if link is not None:
        from app.opcua.external_plant import PlantBehindOpc

        plant = PlantBehindOpc(link)

    # cranes of one configuration share its map (`--cranes 20` builds one, not 20)
    mode_map = SharedMaps(lambda c: maps.call(ModeMap.build, c, wait=True))

    rt = Runtime(preset(args.preset), rate_hz=args.rate, build_mode_map=mode_map, plant=plant)
    rt.start()
    opc = None
    if opc_creds is not None:  # before the scene and the API: a busy port stops it cleanly
        from app.opcua.crane_server import CraneOpcServer

        opc = CraneOpcServer(rt, args.host, args.opcua, opc_creds)
        try:
            opc.start()
        except ValueError:
            rt.stop()
            raise
    designs = DesignRunner()  # one pool of design children for REST and every Design tab
    stations = [_station(rt, store, args, access, designs, 1, n, watch_loop=True)]
    try:
        for i in range(2, n + 1):  # each its own physics thread, pendant, leases, scene
            crane = Runtime(preset(args.preset), rate_hz=args.rate, build_mode_map=mode_map)
            crane.start()
            stations.append(_station(crane, store.for_crane(i), args, access, designs, i, n))
    except BaseException:
        for st in stations:
            st.stop()
        raise
    if n == 1:
        api = stations[0].api
    else:
        from app.api.cranes import CraneRouter

        api = CraneRouter([st.api for st in stations], [st.rt for st in stations[1:]])
    config = uvicorn.Config(api, host=args.host, port=args.api_port, log_level="warning")
    server = QuietServer(config)

    api_url = f"http://{_shown_host(args.host)}:{sock.getsockname()[1]}"
    q = f"?token={access.token}" if access.token else ""
    viser_url = stations[0].viser_url
    print(f"dualhoist 3D scene + pendant: {viser_url}{q}", flush=True)
    print(f"dualhoist participant's page: {viser_url}/participant{q}", flush=True)
    print(f"dualhoist REST API:           {api_url}/docs{q}", flush=True)
    print(f"dualhoist stand-alone pendant: {api_url}/static/pendant.html{q}", flush=True)
    for st in stations[1:]:
        print(f"dualhoist crane {st.number}: scene {st.viser_url}{q}, REST "
              f"{api_url}/api/cranes/{st.number}/state", flush=True)  # fmt: skip
    if access.token:
        print(
            "dualhoist: a token is required on both ports (Authorization: Bearer TOKEN, "
            "?token=TOKEN, or the cookie a ?token= page load sets)",
            flush=True,
        )
    if opc is not None:
        print(f"dualhoist OPC UA:             {opc.url}", flush=True)
    if link is not None:
        print(f"dualhoist crane behind:       {link.url} (not the simulation)", flush=True)
    # uvicorn shuts down on SIGTERM, then raises it again with the handler it found: the
    # default one would end the process before the clean-up below (a real crane left at
    # its last speed for the PLC's watchdog to stop), so that handler exits cleanly
    signal.signal(signal.SIGTERM, _exit_on_term)
    # start-up's objects (numba, scipy, viser, every crane's state) live as long as the
    # server: frozen out of the collector's sight, a full collection takes ms, where with
    # 8 cranes it took 0.1-0.3 s holding the GIL, past a physics thread's catch-up. No
    # collection first (see above): what the stations left is frozen with the rest
    gc.freeze()
    try:
        server.run(sockets=[sock])
    finally:
        if opc is not None:
            opc.stop()
        for st in stations:
            st.stop()
        if link is not None:
            link.stop_drives()  # we stop the crane, not the PLC's watchdog a second later
            link.close()
    return 0


class _Station:
    """One crane of `serve`: its runtime, viser scene and REST app."""

    def __init__(self, number: int, rt, vis, api, viser_url: str) -> None:  # noqa: ANN001
        self.number, self.rt, self.vis, self.api = number, rt, vis, api
        self.viser_url = viser_url

    def stop(self) -> None:
        self.vis.stop()
        self.rt.stop()


def _station(rt, store, args, access, designs, number: int, of: int,  # noqa: ANN001
             watch_loop: bool = False) -> _Station:  # fmt: skip
    """Crane `number` of `of`: its identification and study slots, its scene (on
    --viser-port + number - 1, or a free port) and its REST app."""
    from app.api import create_app
    from app.study.session import StudySlot
    from app.sysid.live import LiveRuns
    from app.viser.app import ViserApp

    sysid = LiveRuns(rt)  # one identification slot for the crane's panels and its API
    study = StudySlot(rt, store)  # one study session for the crane's panels and its API
    port = args.viser_port + number - 1 if args.viser_port else 0
    try:
        vis = ViserApp(rt, store, host=args.host, port=port, sysid=sysid, study=study,
                       access=access, designs=designs,
                       label="dualhoist" if of == 1 else f"dualhoist crane {number}")  # fmt: skip
    except BaseException:
        rt.stop()
        raise
    url = f"http://{_shown_host(args.host)}:{vis.port}"
    api = create_app(rt, url, store, sysid, study, access=access, designs=designs,
                     watch_loop=watch_loop)  # fmt: skip
    api.state.design_panel = vis.newest_design  # GET /api/design/panel reads it
    api.state.pages = lambda: len(vis.pages())  # GET /api/health says who is watching
    return _Station(number, rt, vis, api, url)


def _exit_on_term(signum: int, frame: object) -> None:
    raise SystemExit(0)  # a service stop is a normal end
