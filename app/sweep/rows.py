"""One sweep row: the move of `dualhoist move` at one point (app.move_run), or the
reason it could not run. A fault is a row, never the end of the sweep."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from app.move_run import MOVE_FIELDS, MoveSettings, run_move
from plant import preset


@dataclass(frozen=True)
class SweepSettings:
    """What every row shares (picklable: it travels to the workers)."""

    preset: str = "nominal"
    config: dict = field(default_factory=dict)  # --set FIELD=VALUE fixed for the sweep
    move: MoveSettings = field(default_factory=MoveSettings)


def run_row(s: SweepSettings, point: dict, index: int) -> dict:
    moves = {k: v for k, v in point.items() if k in MOVE_FIELDS}
    cfg_changes = {k: v for k, v in point.items() if k not in MOVE_FIELDS}
    row: dict = {"index": index, **point}
    try:
        cfg = preset(s.preset).replace(**{**s.config, **cfg_changes})
        res = run_move(cfg, replace(s.move, **moves))
    except (ValueError, TypeError) as exc:  # a refused configuration or move
        return {**row, "residual_pp_m": None, "max_tension_n": None, "min_tension_n": None,
                "constraint_drift_m": None, "command_end_s": None, "status": "refused",
                "reason": str(exc)}  # fmt: skip
    out = res.to_dict()
    return {**row, **out, "reason": "" if out["status"] == "ok" else out["status"]}


def run_chunk(s: SweepSettings, chunk: list[tuple[int, dict]]) -> list[dict]:
    """A worker's task: many rows, so the per-task overhead is paid once per chunk."""
    return [run_row(s, p, i) for i, p in chunk]
