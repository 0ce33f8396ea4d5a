"""/api/pendant: the same pendant the viser buttons and the stand-alone page drive."""

from __future__ import annotations

from dataclasses import asdict
from typing import Annotated

from fastapi import APIRouter, Query

from app.api.deps import RuntimeDep
from app.api.schemas import PendantSettings, PressRequest, ReleaseRequest, StepRequest

router = APIRouter(prefix="/api/pendant", tags=["pendant"])


def _state(rt) -> dict:
    return asdict(rt.pendant_state())


@router.get("")
def pendant_state(rt: RuntimeDep) -> dict:
    return _state(rt)


@router.put("")
def pendant_settings(body: PendantSettings, rt: RuntimeDep) -> dict:
    if body.mode is not None:
        rt.set_pendant_mode(body.mode, source="rest")
    rt.set_steps(body.step_x, body.step_y, source="rest", step_z=body.step_z)
    return _state(rt)


@router.post("/press")
def press(body: PressRequest, rt: RuntimeDep) -> dict:
    """Hold an axis for a lease of hold_s (default 0.5 s); repeat the press to keep it."""
    accepted = rt.press(body.axis, body.direction, body.unit, source="rest", hold_s=body.hold_s)
    return {"accepted": accepted, **_state(rt)}


@router.post("/release")
def release(rt: RuntimeDep, body: ReleaseRequest | None = None) -> dict:
    body = body or ReleaseRequest()
    rt.release(body.axis, body.unit, source=None)
    return _state(rt)


@router.post("/step")
def step(body: StepRequest, rt: RuntimeDep) -> dict:
    """Queue one fixed step (fixed-step mode). Refused, with the reason, in hold mode,
    while a step already waits on the axis, or when it would end outside the travel."""
    reason = rt.step_refusal(body.axis, body.direction, body.unit)
    accepted = rt.step(body.axis, body.direction, body.unit, source="rest")
    return {"accepted": accepted, "reason": None if accepted else reason, **_state(rt)}


@router.post("/estop")
def estop(rt: RuntimeDep) -> dict:
    rt.emergency_stop(source="rest")
    return _state(rt)


@router.post("/reset")
def reset(rt: RuntimeDep) -> dict:
    rt.reset_estop(source="rest")
    return _state(rt)


@router.get("/events")
def events(rt: RuntimeDep, since: Annotated[int, Query(ge=0, le=2**53)] = 0) -> dict:
    """The log from entry `since` on. Memory keeps the latest 10,000 entries: `since`
    in the reply is where the kept part starts when older ones were dropped."""
    start, evs = rt.pendant_events(since)
    return {
        "since": start,
        "next": start + len(evs),
        "dropped": max(0, start - since),
        "events": [e.to_dict() for e in evs],
    }
