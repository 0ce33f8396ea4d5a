"""The points of a sweep: a product grid of --set values, or a random sample of ranges.

  FIELD=V1,V2,...     these values           FIELD=LO:HI:N   N values, LO to HI
  FIELD=LO:HI         a range, with --random N (uniform, seeded)
FIELD is a crane configuration field (`dualhoist modes --json` lists them) or a move
option: trolley, bridge, pause, duration.
"""

from __future__ import annotations

import itertools
from dataclasses import fields

import numpy as np

from app.move_run import MOVE_FIELDS
from plant import CraneConfig

MAX_POINTS = 2_000_000  # the points (not the rows) are listed up front: keep them in RAM
NON_NUMERIC = ("payload_shape",)


def sweepable() -> tuple[str, ...]:
    cfg = tuple(f.name for f in fields(CraneConfig) if f.name != "limits")
    return cfg + MOVE_FIELDS


def _number(text: str, item: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise ValueError(f"--set {item}: {text.strip()!r} is not a number") from None
    if not np.isfinite(v):
        raise ValueError(f"--set {item}: {text.strip()!r} is not finite")
    return v


def parse_set(item: str) -> tuple[str, list | tuple]:
    """'FIELD=...' -> (field, values) or (field, (lo, hi)) for a random range."""
    key, sep, rest = item.partition("=")
    key = key.strip()
    if not sep or not key or not rest.strip():
        raise ValueError(f"--set takes FIELD=V1,V2 or FIELD=LO:HI:N, got {item!r}")
    if key not in sweepable():
        raise ValueError(f"--set {key}: unknown field; sweepable: {', '.join(sweepable())}")
    if key in NON_NUMERIC or key == "damping":
        vals = [v.strip() for v in rest.split(",")]
        if key == "damping":
            table = {"true": True, "on": True, "false": False, "off": False}
            bad = [v for v in vals if v.lower() not in table]
            if bad:
                raise ValueError(f"--set damping: on/off, got {bad[0]!r}")
            return key, [table[v.lower()] for v in vals]
        return key, vals
    if ":" in rest:
        parts = rest.split(":")
        if len(parts) == 2:
            lo, hi = (_number(p, item) for p in parts)
            return key, (lo, hi)
        if len(parts) != 3:
            raise ValueError(f"--set {item}: a range is LO:HI:N (or LO:HI with --random)")
        lo, hi = _number(parts[0], item), _number(parts[1], item)
        n = _number(parts[2], item)
        if n != int(n) or not 1 <= n <= 100_000:
            raise ValueError(f"--set {item}: N must be a whole number within 1-100000")
        return key, [float(v) for v in np.linspace(lo, hi, int(n))]
    return key, [_number(v, item) for v in rest.split(",")]


def points(sets: list[str], random: int | None = None, seed: int = 0) -> list[dict]:
    """Every point of the sweep, in a fixed order."""
    if not sets:
        raise ValueError("--set: give at least one FIELD=... to sweep")
    axes = [parse_set(s) for s in sets]
    names = [k for k, _ in axes]
    if len(set(names)) != len(names):
        raise ValueError("--set: each field once")
    ranges = {k: v for k, v in axes if isinstance(v, tuple)}
    if random is None:
        if ranges:
            k = next(iter(ranges))
            raise ValueError(f"--set {k}: LO:HI is a random range; add --random N, or use LO:HI:N")
        n = int(np.prod([len(v) for _, v in axes]))
        if n > MAX_POINTS:
            raise ValueError(f"--set: {n} points; at most {MAX_POINTS}")
        return [dict(zip(names, combo)) for combo in itertools.product(*[v for _, v in axes])]
    if not 1 <= random <= MAX_POINTS:
        raise ValueError(f"--random must be within 1-{MAX_POINTS}")
    rng = np.random.default_rng(seed)
    cols = {}
    for k, v in axes:
        if isinstance(v, tuple):
            cols[k] = rng.uniform(v[0], v[1], random).tolist()
        else:
            cols[k] = [v[i] for i in rng.integers(0, len(v), random)]
    return [{k: cols[k][i] for k in names} for i in range(random)]
