"""`dualhoist serve`: start the API (and, once it lands, the viser scene)."""

from __future__ import annotations

import argparse


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "serve",
        help="run the web app",
        description="Start the REST API (OpenAPI docs at /docs) on --api-port.",
    )
    p.add_argument("--host", default="127.0.0.1", help="interface to bind (default 127.0.0.1)")
    p.add_argument("--api-port", type=int, default=8000, help="REST API port (default 8000)")
    p.add_argument("--viser-port", type=int, default=8080, help="3D scene port (default 8080)")
    p.add_argument("--data-dir", default="data", help="where the SQLite file lives")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import uvicorn

    from .api import create_app

    if not 0 <= args.api_port <= 65535:
        raise ValueError(f"--api-port must be 0-65535, got {args.api_port}")
    print(f"dualhoist API: http://{args.host}:{args.api_port}/docs", flush=True)
    uvicorn.run(create_app(), host=args.host, port=args.api_port, log_level="warning")
    return 0
