"""/api/moves: a headless move on a copy of the plant (same JSON as `dualhoist move`)."""

from __future__ import annotations

from fastapi import APIRouter
from fastapi.concurrency import run_in_threadpool

from app.api.deps import RuntimeDep, config_error, field_error
from app.api.schemas import MoveRequest
from app.jsonsafe import json_safe
from plant import CraneConfig, simulate_move
from shapers import parse_spec

router = APIRouter(prefix="/api", tags=["moves"])


@router.post("/moves")
async def post_move(body: MoveRequest, rt: RuntimeDep) -> dict:
    cfg = rt.config
    if body.config:
        try:
            cfg = CraneConfig.from_dict({**cfg.to_dict(), **body.config})
        except ValueError as exc:
            raise config_error(exc) from None
    shapers = {}
    for name in ("trolley_shaper", "bridge_shaper"):
        spec = getattr(body, name)
        if spec:
            try:
                s = parse_spec(spec)
            except ValueError as exc:
                raise field_error(name, str(exc)) from None
            shapers[name] = (s.times, s.amplitudes)
    if body.trolley == 0 and body.bridge == 0:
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
        )
    except ValueError as exc:
        field = str(exc).split(":")[0] if ":" in str(exc) else "bridge"
        raise field_error(field if field in ("trolley", "bridge") else "bridge", str(exc)) from None
    return json_safe(res.to_dict())
