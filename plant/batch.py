"""Many simulations at once, on every core: the compiled kernel releases the GIL."""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from concurrent.futures import ThreadPoolExecutor
from typing import TypeVar

T = TypeVar("T")
R = TypeVar("R")


def run_batch(
    fn: Callable[[T], R],
    tasks: Iterable[T],
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[R]:
    """fn over tasks on `workers` threads (default: all cores), results in order."""
    items = list(tasks)
    n = workers or os.cpu_count() or 1
    out: list = [None] * len(items)
    with ThreadPoolExecutor(max_workers=n) as pool:
        futs = {pool.submit(fn, t): i for i, t in enumerate(items)}
        for done, f in enumerate(list(futs), start=1):
            out[futs[f]] = f.result()
            if progress:
                progress(done, len(items))
    return out
