"""/api/moves: a headless move on a copy of the plant: the one move path of
`dualhoist move` (app.move_run), so both give the same JSON and the same refusals."""

from __future__ import annotations

from fastapi import APIRouter
from fastapi.concurrency import run_in_threadpool

from app.api.deps import DesignsDep, RuntimeDep, config_error, field_error, spec_field
from app.api.schemas import MoveRequest
from app.design.follow import parse_follow
from app.infra.jsonsafe import json_safe
from app.move_run import MoveSettings, check_move, run_move
from plant import CraneConfig

router = APIRouter(prefix="/api", tags=["moves"])
FIELDS = ("trolley", "bridge", "hoist_to", "trolley_shaper", "bridge_shaper", "pause")


@router.post("/moves")
async def post_move(body: MoveRequest, rt: RuntimeDep, designs: DesignsDep) -> dict:
    cfg = rt.config
    if body.config:
        try:
            cfg = CraneConfig.from_dict({**cfg.to_dict(), **body.config})
        except ValueError as exc:
            raise config_error(exc) from None
        except TypeError as exc:
            raise config_error(ValueError(f"config: {exc}")) from None
    hoist_to = (
        body.hoist_to_1 if body.hoist_to_1 is not None else body.hoist_to,
        body.hoist_to_2 if body.hoist_to_2 is not None else body.hoist_to,
    )
    shapers = {}
    for name in ("trolley_shaper", "bridge_shaper"):
        spec = getattr(body, name)
        try:
            follow = parse_follow(spec) is not None
        except ValueError as exc:  # worded as the one move path words it
            raise field_error(name, f"{name}: {exc}") from None
        # a design spec is parsed in a child on the time budget; follow is the move's own
        shapers[name] = spec if (follow or not spec) else await spec_field(designs, name, spec)
    move = MoveSettings(body.trolley, body.bridge, body.pause, shapers["trolley_shaper"],
                        shapers["bridge_shaper"], body.duration, hoist_to)  # fmt: skip
    try:
        check_move(move)
        res = await run_in_threadpool(run_move, cfg, move)
    except ValueError as exc:
        field, sep, _ = str(exc).partition(":")
        raise field_error(field if sep and field in FIELDS else "bridge", str(exc)) from None
    return json_safe(res.to_dict())
