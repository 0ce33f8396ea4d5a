"""One point-to-point move from its settings: what `dualhoist move` and every row of
`dualhoist sweep` compute (one function, so a sweep row is exactly that move)."""

from __future__ import annotations

from dataclasses import dataclass

from app.follow import follow_design, parse_follow, schedule
from plant import CraneConfig, simulate_move
from plant.moves import MoveResult, Shaper

MOVE_FIELDS = ("trolley", "bridge", "pause", "duration")  # sweepable beside config fields


@dataclass(frozen=True)
class MoveSettings:
    trolley: float = 0.0
    bridge: float = 0.0
    pause: float = 0.5
    trolley_shaper: str | None = None
    bridge_shaper: str | None = None
    duration: float = 60.0
    hoist_to: tuple[float | None, float | None] = (None, None)


def shaper_for(spec: str | None, cfg: CraneConfig, axis: str, hoist_to: tuple) -> Shaper:
    """A spec (or follow[:TYPE], designed from the modes the crane has) as (times, amps)."""
    from app.cli.shaper import read_spec

    if not spec:
        return None
    kind = parse_follow(spec)
    if kind is not None:
        if hoist_to == (None, None):
            s = follow_design(cfg, axis, kind)
            return s.times, s.amplitudes
        return schedule(cfg, axis, hoist_to, kind)
    s = read_spec(spec)
    return s.times, s.amplitudes


def run_move(cfg: CraneConfig, m: MoveSettings) -> MoveResult:
    if m.trolley == 0 and m.bridge == 0:
        raise ValueError("nothing to move: give --trolley D and/or --bridge D")
    return simulate_move(
        cfg,
        m.trolley,
        m.bridge,
        m.pause,
        shaper_for(m.trolley_shaper, cfg, "trolley", m.hoist_to),
        shaper_for(m.bridge_shaper, cfg, "bridge", m.hoist_to),
        m.duration,
        hoist_to=m.hoist_to,
    )
