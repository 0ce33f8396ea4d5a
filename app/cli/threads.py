"""One BLAS thread for the CLI's many small least-squares problems.

identify and report solve thousands of tiny fits (a few hundred rows, a dozen columns).
OpenBLAS then spends more time waking and syncing its threads than computing, and on a
loaded machine the threads contend with every other process: measured here, a 3-run
identification took 10 s with the default threads and 2.4 s with one (issue 15).
"""

from __future__ import annotations

import argparse
import contextlib


def blas_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--blas-threads",
        type=int,
        default=1,
        metavar="N",
        help="BLAS threads for the many small least-squares fits (default 1: more threads"
        " only contend on problems this small; 0 = the library's default)",
    )


def blas_limit(n: int) -> contextlib.AbstractContextManager:
    """A context that holds BLAS to n threads (n = 0: leave it alone)."""
    from threadpoolctl import threadpool_limits

    if n < 0:
        raise ValueError("--blas-threads must be >= 0")
    return contextlib.nullcontext() if n == 0 else threadpool_limits(n, user_api="blas")
