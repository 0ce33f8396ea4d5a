"""/api/moves: a headless move on a copy of the plant (same JSON as `dualhoist move`)."""

from __future__ import annotations

from fastapi import APIRouter
from fastapi.concurrency import run_in_threadpool

from app.api.deps import DesignsDep, RuntimeDep, config_error, field_error, spec_field
from app.api.schemas import MoveRequest
from app.follow import follow_design, parse_follow, schedule
from app.jsonsafe import json_safe
from plant import CraneConfig, simulate_move

router = APIRouter(prefix="/api", tags=["moves"])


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
        axis = name.removesuffix("_shaper")
        try:
            kind = parse_follow(spec)
            if kind is not None and hoist_to == (None, None):  # the modes it has
                s = follow_design(cfg, axis, kind)
                shapers[name] = (s.times, s.amplitudes)
            elif kind is not None:  # designed along the hoist (length scheduling)
                shapers[name] = schedule(cfg, axis, hoist_to, kind)
        except ValueError as exc:
            raise field_error(name, str(exc)) from None
        if kind is None and spec:
            s = await spec_field(designs, name, spec)
            shapers[name] = (s.times, s.amplitudes)
    if body.trolley == 0 and body.bridge == 0 and hoist_to == (None, None):
        raise field_error("bridge", "nothing to move: give trolley and/or bridge distances")
    try:
        res = await run_in_threadpool(
            simulate_move,
            cfg,
            body.trolley,
            body.bridge,
            body.pause,
            shapers.get("trolley_shaper"),
            shapers.get("bridge_shaper"),
            body.duration,
            hoist_to=hoist_to,
        )
    except ValueError as exc:
        field = str(exc).split(":")[0] if ":" in str(exc) else "bridge"
        known = ("trolley", "bridge", "hoist_to")
        raise field_error(field if field in known else "bridge", str(exc)) from None
    return json_safe(res.to_dict())
