"""/api/pendant: the same pendant the viser buttons and the stand-alone page drive."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query

from app.api.deps import RuntimeDep
from app.api.schemas import PendantSettings, PressRequest, ReleaseRequest, StepRequest

router = APIRouter(prefix="/api/pendant", tags=["pendant"])


@router.get("")
def pendant_state(rt: RuntimeDep) -> dict:
    return rt.pendant.state()


@router.put("")
def pendant_settings(body: PendantSettings, rt: RuntimeDep) -> dict:
    if body.mode is not None:
        rt.pendant.set_mode(body.mode, source="rest")
    rt.pendant.set_steps(body.step_x, body.step_y)
    return rt.pendant.state()


@router.post("/press")
def press(body: PressRequest, rt: RuntimeDep) -> dict:
    """Hold an axis for a lease of hold_s (default 0.5 s); repeat the press to keep it."""
    accepted = rt.pendant.press(
        body.axis, body.direction, body.unit, source="rest", hold_s=body.hold_s
    )
    return {"accepted": accepted, **rt.pendant.state()}


@router.post("/release")
def release(rt: RuntimeDep, body: ReleaseRequest | None = None) -> dict:
    body = body or ReleaseRequest()
    rt.pendant.release(body.axis, body.unit, source=None)
    return rt.pendant.state()


@router.post("/step")
def step(body: StepRequest, rt: RuntimeDep) -> dict:
    accepted = rt.pendant.step(body.axis, body.direction, body.unit, source="rest")
    return {"accepted": accepted, **rt.pendant.state()}


@router.post("/estop")
def estop(rt: RuntimeDep) -> dict:
    rt.pendant.emergency_stop(source="rest")
    return rt.pendant.state()


@router.post("/reset")
def reset(rt: RuntimeDep) -> dict:
    rt.pendant.reset(source="rest")
    return rt.pendant.state()


@router.get("/events")
def events(rt: RuntimeDep, since: Annotated[int, Query(ge=0, le=2**53)] = 0) -> dict:
    """The log from entry `since` on. Memory keeps the latest 10,000 entries: `since`
    in the reply is where the kept part starts when older ones were dropped."""
    start, evs = rt.pendant.events.since(since)
    return {
        "since": start,
        "next": start + len(evs),
        "dropped": max(0, start - since),
        "events": [e.to_dict() for e in evs],
    }
