"""/api/state, /api/config, /api/modes, /api/runtime: the live crane itself."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Body, HTTPException, Response

from app.api.deps import RuntimeDep, config_error, field_error
from app.live.runtime import ConflictError
from plant import CraneConfig

router = APIRouter(prefix="/api", tags=["crane"])


@router.get("/state")
def state(rt: RuntimeDep) -> Response:
    """The live snapshot (axes, hooks, angles, tensions, pendant), its JSON made once."""
    return Response(rt.snapshot().json, media_type="application/json")


@router.get("/config")
def get_config(rt: RuntimeDep) -> dict:
    return rt.config.to_dict()


@router.put("/config")
def put_config(
    changes: Annotated[dict, Body(examples=[{"payload_mass": 20.0, "damping": True}])],
    rt: RuntimeDep,
) -> dict:
    """Change fields of the configuration (validated); needs the crane at rest."""
    try:
        cfg = CraneConfig.from_dict({**rt.config.to_dict(), **changes})
    except ValueError as exc:
        raise config_error(exc) from None
    except TypeError as exc:
        raise config_error(ValueError(f"config: {exc}")) from None
    try:
        rt.set_config(cfg)
    except ConflictError as exc:
        raise HTTPException(409, detail=str(exc)) from None
    except ValueError as exc:
        # the candidate crane failed as a whole: name the field(s) that made it
        text = str(exc).removeprefix("config: ")
        named = sorted(changes)
        raise field_error(named[0] if len(named) == 1 else "config", text) from None
    return rt.config.to_dict()


@router.get("/modes")
def get_modes(rt: RuntimeDep) -> dict:
    """The modes at the cable lengths the crane has now: they follow hoisting (`exact`:
    a modal analysis at these lengths; false while hoisting: the interpolated map)."""
    f = rt.follower
    return {
        "modes": [m.to_dict() for m in f.modes],
        "cable_lengths": list(f.lengths),
        "exact": f.exact,
        "map_ready": f.has_map,  # the interpolant over cable lengths (built at start)
    }


@router.post("/runtime/{action}")
def runtime_action(action: str, rt: RuntimeDep) -> dict:
    """pause, resume, or reset (back to the start, hanging at rest; clears faults)."""
    if action == "pause":
        rt.pause()
    elif action == "resume":
        rt.resume()
    elif action == "reset":
        rt.reset()
    else:
        raise HTTPException(404, detail=f"unknown action {action!r}: pause, resume or reset")
    return {"paused": rt.paused, "status": rt.status, "time": rt.sim_time}
