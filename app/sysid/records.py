"""Records from a real crane: CSV files in, the same modes out, and the next run's shaper.

A record is one run of the ISSI procedure measured by the lab's own camera:
  - a header row naming the columns;
  - a time column `t` in seconds, uniformly sampled;
  - angle columns in degrees (`phi_1,phi_2` by default);
  - exact zeros where the camera lost the marker (dropouts).
The files are read in the order of the runs. Each is searched as a simulated run is, the
open candidates are tested on the next file, and the answer carries `next_shaper`: the
spec of a run that suppresses every mode found so far (and `confirm_shaper`, the SMA run
that would settle an open candidate). A lab runs the procedure with this tool between
runs on its own crane.
"""

from __future__ import annotations

import csv
import io
import math

import numpy as np

from app.sysid.estimators import hooks_spectrum_pct
from app.sysid.issi import Issi, fit_channels

DEFAULT_COLUMNS = ("phi_1", "phi_2")
TIME_COLUMN = "t"
MIN_SAMPLES = 100
MAX_SAMPLES = 500_000
MAX_FILES = 12
MAX_ANGLE_DEG = 360.0
MAX_TIME_S = 1e7  # about four months of record: past that t is not in seconds
STEP_TOL = 0.01  # a time step may differ from the median by 1 % (clock jitter)


class RecordError(ValueError):
    """A record that cannot be read; the message names the file and says why."""


def parse_columns(text: str | None) -> tuple[str, ...]:
    """'phi_1,phi_2' -> ('phi_1', 'phi_2'); None -> the default."""
    if text is None:
        return DEFAULT_COLUMNS
    cols = tuple(c.strip() for c in text.split(","))
    if not cols or any(not c for c in cols) or len(set(cols)) != len(cols):
        raise RecordError(f"--columns: a comma-separated list of distinct names, got {text!r}")
    if TIME_COLUMN in cols:
        raise RecordError(f"--columns: '{TIME_COLUMN}' is the time column, not an angle")
    if len(cols) > 8:
        raise RecordError("--columns: at most 8 angle columns")
    return cols


def _number(text: str, name: str, line: int, col: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise RecordError(
            f"{name} line {line}: {text.strip()!r} in column {col} is not a number"
        ) from None
    if not math.isfinite(x):
        raise RecordError(f"{name} line {line}: {text.strip()!r} in column {col} is not finite")
    return x


def read_record(
    text: str, name: str = "record", columns: tuple[str, ...] = DEFAULT_COLUMNS
) -> tuple[np.ndarray, np.ndarray]:
    """(t, angles in degrees as samples x columns) of one CSV record, or RecordError."""
    rows = list(csv.reader(io.StringIO(text)))
    rows = [r for r in rows if any(c.strip() for c in r)]  # blank lines carry nothing
    if not rows:
        raise RecordError(f"{name}: empty file")
    header = [h.strip() for h in rows[0]]
    if all(_is_number(h) for h in header):
        raise RecordError(
            f"{name}: no header row; the first line must name the columns, "
            f"e.g. {TIME_COLUMN},{','.join(columns)}"
        )
    for col in (TIME_COLUMN, *columns):
        if col not in header:
            raise RecordError(f"{name}: no column {col!r} (it has: {', '.join(header)})")
    n = len(rows) - 1
    if n < MIN_SAMPLES:
        raise RecordError(f"{name}: {n} samples; a record needs at least {MIN_SAMPLES}")
    if n > MAX_SAMPLES:
        raise RecordError(f"{name}: {n} samples; at most {MAX_SAMPLES} are read")
    idx = [header.index(c) for c in (TIME_COLUMN, *columns)]
    data = np.empty((n, len(idx)))
    for i, row in enumerate(rows[1:]):
        line = i + 2
        if len(row) < len(header):
            raise RecordError(f"{name} line {line}: {len(row)} fields, the header has "
                              f"{len(header)}")  # fmt: skip
        for j, k in enumerate(idx):
            data[i, j] = _number(row[k], name, line, header[k])
    t, Y = data[:, 0], data[:, 1:]
    big = np.abs(Y) > MAX_ANGLE_DEG
    if big.any():
        i, j = np.argwhere(big)[0]
        raise RecordError(f"{name} line {i + 2}: {Y[i, j]:g} in column {columns[j]} is not "
                          f"an angle in degrees (at most {MAX_ANGLE_DEG:g})")  # fmt: skip
    if np.abs(t).max() > MAX_TIME_S:
        raise RecordError(f"{name}: times beyond {MAX_TIME_S:g} s; give t in seconds")
    _check_time(t, name)
    for j, col in enumerate(columns):
        if not np.any(Y[:, j] != 0.0):
            raise RecordError(f"{name}: column {col} has no data (exact zeros are dropouts)")
    return t, Y


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _check_time(t: np.ndarray, name: str) -> None:
    dt = np.diff(t)
    if np.any(dt <= 0):
        k = int(np.argmax(dt <= 0))
        raise RecordError(f"{name} line {k + 3}: time {t[k + 1]:g} s does not increase "
                          f"(previous {t[k]:g} s)")  # fmt: skip
    step = float(np.median(dt))
    off = np.abs(dt - step) > STEP_TOL * step
    if off.any():
        k = int(np.argmax(off))
        raise RecordError(
            f"{name} line {k + 3}: uneven time steps ({dt[k]:.4g} s here, {step:.4g} s "
            "typical); resample the record uniformly first"
        )
    if 1.0 / step < 2.0:
        raise RecordError(f"{name}: sampled at {1 / step:.3g} Hz; the modes need at least 2 Hz")


def _spectrum_of(t: np.ndarray, Y: np.ndarray) -> dict | None:
    spec = hooks_spectrum_pct(t, Y[:, 0], Y[:, 1] if Y.shape[1] > 1 else Y[:, 0])
    return None if spec is None else {"f_hz": spec[0].tolist(), "pct": spec[1].tolist()}


def identify_records(
    texts: list[str],
    names: list[str] | None = None,
    columns: tuple[str, ...] = DEFAULT_COLUMNS,
    estimator: str = "parametric",
    confirm: tuple[float, ...] = (),
) -> dict:
    """The ISSI procedure over a lab's records (in run order); JSON-ready."""
    if not texts:
        raise RecordError("records: give at least one record")
    if len(texts) > MAX_FILES:
        raise RecordError(f"records: at most {MAX_FILES} records, got {len(texts)}")
    names = names or [f"record {i + 1}" for i in range(len(texts))]
    recs = [read_record(x, nm, columns) for x, nm in zip(texts, names)]
    issi = Issi(estimator, max_runs=len(recs), confirm=confirm)
    for t, Y in recs:
        issi.take(t, Y)
    modes = fit_channels(*issi.first, issi.found) if issi.found else []
    return {
        "columns": list(columns),
        "records": [
            {
                "name": nm,
                "samples": int(t.size),
                "rate_hz": float(1 / np.median(np.diff(t))),
                "dropouts": int(np.sum(np.any(Y == 0.0, axis=1))),
            }
            for nm, (t, Y) in zip(names, recs)
        ],  # fmt: skip
        "modes": modes,
        # the first record's (a lab's first ISSI run is the unshaped one), for overlays
        "spectrum": _spectrum_of(*recs[0]),
        "iterations": issi.iterations,
        **issi.to_dict(),
    }
