"""One point-to-point move from its settings: the one path of `dualhoist move`,
`POST /api/moves` and every row of `dualhoist sweep` (so a sweep row, a REST move and
the CLI's move are exactly the same computation, with the same refusals)."""

from __future__ import annotations

from dataclasses import dataclass

from app.design.follow import follow_design, parse_follow, schedule
from plant import CraneConfig, simulate_move
from plant.moves import MoveResult
from shapers import ImpulseSequence, parse_spec

MOVE_FIELDS = ("trolley", "bridge", "pause", "duration")  # sweepable beside config fields
NOTHING_TO_MOVE = "nothing to move: give a trolley and/or bridge distance, or a hoist target"

# a shaper setting: a spec string (or follow[:TYPE]), a sequence already designed (the
# CLI's @FILE, REST's specs parsed on the design budget), or None
ShaperSetting = str | ImpulseSequence | None


@dataclass(frozen=True)
class MoveSettings:
    trolley: float = 0.0
    bridge: float = 0.0
    pause: float = 0.5
    trolley_shaper: ShaperSetting = None
    bridge_shaper: ShaperSetting = None
    duration: float = 60.0
    hoist_to: tuple[float | None, float | None] = (None, None)


def shaper_for(setting: ShaperSetting, cfg: CraneConfig, axis: str, hoist_to: tuple):
    """A setting as (times, amplitudes): follow[:TYPE] is designed from the modes the
    crane has (length-scheduled along a hoist); ValueError reads '<axis>_shaper: ...'."""
    if setting is None or (isinstance(setting, str) and not setting.strip()):
        return None
    if isinstance(setting, ImpulseSequence):
        return setting.times, setting.amplitudes
    try:
        kind = parse_follow(setting)
        if kind is None:
            s = parse_spec(setting)
            return s.times, s.amplitudes
        if hoist_to == (None, None):
            s = follow_design(cfg, axis, kind)
            return s.times, s.amplitudes
        return schedule(cfg, axis, hoist_to, kind)
    except ValueError as exc:
        raise ValueError(f"{axis}_shaper: {exc}") from None


def check_move(m: MoveSettings) -> None:
    """ValueError unless the settings move something."""
    if m.trolley == 0 and m.bridge == 0 and m.hoist_to == (None, None):
        raise ValueError(NOTHING_TO_MOVE)


def run_move(cfg: CraneConfig, m: MoveSettings) -> MoveResult:
    """Simulate the move (plant.simulate_move) with its shapers resolved."""
    check_move(m)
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
