"""What every report page shares: progress on stderr, CSV writing, and running a page's
sweep on the report's sweep engine."""

from __future__ import annotations

import csv
import sys
import time
from pathlib import Path

from app.sweep.engine import Engine


class Progress:
    def __init__(self, label: str, total: int) -> None:
        self.label, self.total, self.done, self.t0 = label, max(total, 1), 0, time.perf_counter()

    def step(self, *_: object) -> None:
        self.at(self.done + 1)

    def at(self, done: int, *_: object) -> None:
        self.done = done
        k = int(30 * self.done / self.total)
        sys.stderr.write(
            f"\r{self.label:<28} [{'#' * k}{'.' * (30 - k)}] {self.done}/{self.total}"
            f" {time.perf_counter() - self.t0:5.1f} s"
        )
        if self.done >= self.total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def write_csv(path: Path, header: list[str], rows: list[list]) -> None:
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)


def sweep(engine: Engine, label: str, task, points: list[dict], per_chunk: int = 0) -> list:
    """Run a report sweep on the engine with a progress bar; rows in point order.
    per_chunk 0: chunks small enough for about 40 progress updates."""
    bar = Progress(label, len(points))
    rows: list[dict] = []
    engine.run(None, points, rows.extend, task=task,
               chunk=per_chunk or max(1, len(points) // 40), progress=bar.at)  # fmt: skip
    return sorted(rows, key=lambda r: r["index"])
