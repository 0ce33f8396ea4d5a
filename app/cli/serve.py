"""`dualhoist serve`: the live crane: physics thread, viser scene and the REST API."""

from __future__ import annotations

import argparse
from pathlib import Path

EPILOG = """Open the 3D scene (viser URL) to drive the crane with its pendant panel; the
stand-alone pendant page is at API_URL/static/pendant.html; REST docs at API_URL/docs.
Ports 0 pick free ports."""


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "serve",
        help="run the live crane (3D scene + REST API)",
        description="Start the simulated crane with its viser scene and REST API.",
        epilog=EPILOG,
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
    p.add_argument("--preset", default="nominal", choices=["nominal", "study"], help="crane setup")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import uvicorn

    from app.api import create_app
    from app.live.runtime import Runtime
    from app.study.session import StudySlot
    from app.sysid.live import LiveRuns
    from app.viser.app import ViserApp
    from plant import preset

    for name in ("api_port", "viser_port"):
        if not 0 <= getattr(args, name) <= 65535:
            raise ValueError(f"--{name.replace('_', '-')} must be 0-65535")
    Path(args.data_dir).mkdir(parents=True, exist_ok=True)
    from app.storage import Store

    store = Store(args.data_dir)
    n = store.abort_running()
    if n:
        print(f"dualhoist: marked {n} trial(s) left running by a stopped server as aborted")
    rt = Runtime(preset(args.preset), rate_hz=args.rate)
    rt.start()
    sysid = LiveRuns(rt)  # one identification slot for the panel and the API
    study = StudySlot(rt, store)  # one study session for the panel and the API
    vis = ViserApp(rt, store, host=args.host, port=args.viser_port, sysid=sysid, study=study)
    viser_url = f"http://{args.host}:{vis.port}"
    api = create_app(rt, viser_url, store, sysid, study)
    api.state.design_panel = vis.design  # GET /api/design/panel reads it
    config = uvicorn.Config(api, host=args.host, port=args.api_port, log_level="warning")
    server = uvicorn.Server(config)

    import socket

    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((args.host, args.api_port))
    except OSError as exc:
        raise ValueError(f"--api-port {args.api_port}: {exc.strerror}") from None
    api_url = f"http://{args.host}:{sock.getsockname()[1]}"
    print(f"dualhoist 3D scene + pendant: {viser_url}", flush=True)
    print(f"dualhoist REST API:           {api_url}/docs", flush=True)
    print(f"dualhoist stand-alone pendant: {api_url}/static/pendant.html", flush=True)
    try:
        server.run(sockets=[sock])
    finally:
        vis.stop()
        rt.stop()
    return 0
