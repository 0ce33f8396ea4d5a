"""/api/moves: a headless move on a copy of the plant (same JSON as `dualhoist move`)."""

from __future__ import annotations

from fastapi import APIRouter
from fastapi.concurrency import run_in_threadpool

from app.api.deps import DesignsDep, RuntimeDep, config_error, field_error, spec_field
from app.api.schemas import MoveRequest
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
    shapers = {}
    for name in ("trolley_shaper", "bridge_shaper"):
        spec = getattr(body, name)
        if spec:
            s = await spec_field(designs, name, spec)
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
