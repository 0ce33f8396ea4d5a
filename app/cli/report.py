"""`dualhoist report`: regenerate the thesis' chapter-4 analyses."""

from __future__ import annotations

import argparse


def add_parser(sub: argparse._SubParsersAction) -> None:
    from app.cli.threads import blas_arg

    p = sub.add_parser(
        "report",
        help="regenerate the thesis' chapter-4 analyses",
        description="Residual amplitude vs distance, L-shaped moves, modal "
        "coupling, modes vs mass/width/width ratio, mode shapes, moves while hoisting: "
        "PNG, CSV and summary.md. Every sweep runs on the sweep engine: a Dask "
        "LocalCluster on every core, or the cluster given by --scheduler.",
    )
    p.add_argument("--out", default="report", help="output folder (default ./report)")
    p.add_argument("--quick", action="store_true", help="coarse grids and short records")
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run the sweeps on this Dask scheduler, tcp://host:8786",
    )
    p.add_argument("--workers", type=int, help="LocalCluster workers (default: every core)")
    blas_arg(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from app.cli.threads import blas_limit
    from app.report.document import build_report

    if args.workers is not None and not 1 <= args.workers <= 256:
        raise ValueError("--workers must be within 1-256")
    with blas_limit(args.blas_threads):
        res = build_report(args.out, args.quick, args.scheduler, args.workers)
    print(
        f"report written to {args.out}/ in {res['elapsed_s']:.0f} s (report.html, "
        "report.pdf, summary.md; each figure as PNG, SVG and CSV)"
    )
    return 0
