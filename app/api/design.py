"""/api/design and /api/designs: design, evaluate, robustness, saved designs, apply."""

from __future__ import annotations

from typing import Annotated

import numpy as np
from fastapi import APIRouter, Depends, HTTPException, Request
from fastapi.concurrency import run_in_threadpool
from pydantic import ValidationError

from app.api.deps import DesignsDep, RuntimeDep, budget_error, config_error, conflict, field_error
from app.api.schemas import (
    ApplyRequest,
    EvaluateRequest,
    RecommendRequest,
    RobustnessRequest,
    SaveDesignRequest,
    TryRequest,
)
from app.design.jobs import DesignBudgetError, DesignBusyError, DesignRunner
from app.design.mode_body import mode_body
from app.design.recommend import recommend_payload
from app.design.service import (
    DesignRequest,
    ModeSpec,
    design_modes,
    metrics,
    robustness,
    robustness_map,
    try_move,
)
from app.infra.jsonsafe import json_safe
from app.infra.storage import Store
from app.live.runtime import ConflictError
from plant import select_axis_modes
from shapers import ImpulseSequence

router = APIRouter(tags=["design"])


def get_store(request: Request) -> Store:
    return request.app.state.store


StoreDep = Annotated[Store, Depends(get_store)]


def _plant_modes(rt) -> list[tuple[float, float]]:
    return [(m.frequency_hz, m.damping_ratio) for m in rt.modes]


def _sequence(body) -> ImpulseSequence:
    try:
        return ImpulseSequence(body.times, body.amplitudes)
    except ValueError as exc:
        raise field_error("times", str(exc)) from None


async def run_design(req: DesignRequest, rt, designs: DesignRunner) -> dict:
    """The design in its own process (time budget, GIL untouched), then its curves."""
    try:
        plant = await run_in_threadpool(_plant_modes, rt)
        _, out = await run_in_threadpool(designs.run_dict, req, plant)
        return out
    except ValueError as exc:
        # the optimizers explain themselves: "SI infeasible: ...", "modes: ..."
        text = str(exc)
        field = text.split(":")[0] if text.split(":")[0] in DesignRequest.model_fields else "type"
        raise field_error(field, text) from None
    except (DesignBudgetError, DesignBusyError) as exc:
        raise budget_error(exc, "modes") from None


@router.get("/api/design/modes/{axis}")
def modes_for_axis(axis: str, rt: RuntimeDep) -> dict:
    """The plant modes an axis excites, ready to pre-fill a design request."""
    try:
        ms = design_modes(rt.current_config(), axis)  # at the cable lengths it has now
        return {"axis": axis, "modes": [m.model_dump() for m in ms]}
    except ValueError as exc:
        raise HTTPException(404, detail=str(exc)) from None


@router.get("/api/design/panel")
def panel_state(request: Request) -> dict:
    """The Design tab's current request and curve on the newest open page (each page has
    its own; 404 with no page open)."""
    newest = getattr(request.app.state, "design_panel", None)  # () -> the panel or None
    panel = newest() if newest is not None else None
    if panel is None:
        raise HTTPException(
            404, detail="no design panel: start with `dualhoist serve` and open its page"
        )
    return panel.state()


@router.post("/api/design")
async def post_design(req: DesignRequest, rt: RuntimeDep, designs: DesignsDep) -> dict:
    """Design a shaper. Bounded: at most 8 modes or ranges, 5000 curve points, and a
    10 s time budget past which the design is cancelled (422); 503 when busy."""
    return await run_design(req, rt, designs)


@router.post("/api/design/evaluate")
def evaluate(body: EvaluateRequest, rt: RuntimeDep) -> dict:
    seq = _sequence(body)
    try:
        mode_specs = (
            [ModeSpec(**m) for m in body.modes]
            if body.modes
            else [ModeSpec(frequency_hz=f, damping_ratio=z) for f, z in _plant_modes(rt)]
        )
        req = DesignRequest(
            type="zv", modes=mode_specs, f_max=body.f_max, points=body.points, move=body.move
        )
    except ValidationError as exc:
        raise field_error("modes", str(exc.errors()[0]["msg"])) from None
    out = metrics(seq, req, _plant_modes(rt))
    out.pop("type")
    return {**seq.to_dict(), **out}


@router.post("/api/design/recommend")
async def post_recommend(body: RecommendRequest, rt: RuntimeDep, designs: DesignsDep) -> dict:
    """Every candidate shaper (zv, zvd, ei, ei2, ei3, si) for the axis' modes over the
    uncertainty: duration, worst V over it, the residual of a BCB move of the step; and
    the recommended one, the shortest holding V_tol everywhere (null if none does)."""
    if body.cable_range is not None and body.modes is not None:
        raise field_error("cable_range", "give modes or cable_range, not both")
    if body.cable_range is not None and not body.cable_range[0] <= body.cable_range[1]:
        raise field_error("cable_range", "low must not exceed high")
    modes = body.modes
    current = rt.current_config()
    if modes is None:
        axis_now = select_axis_modes(rt.modes, body.axis)
        modes = [mode_body(m) for m in axis_now]
    p = rt.pendant_state()
    step = body.step or (p.step_x if body.axis == "bridge" else p.step_y)
    payload = {"config": current.to_dict(), "axis": body.axis, "uncertainty": body.uncertainty,
               "modes": [[m.frequency_hz, m.damping_ratio] for m in modes], "vtol": body.vtol,
               "cable_range": body.cable_range, "step": step}  # fmt: skip
    try:
        out = await run_in_threadpool(designs.call, recommend_payload, payload)
    except ValueError as exc:
        raise field_error("cable_range" if body.cable_range else "modes", str(exc)) from None
    except (DesignBudgetError, DesignBusyError) as exc:
        raise budget_error(exc, "uncertainty") from None
    return json_safe(out)


@router.post("/api/design/robustness")
async def post_robustness(body: RobustnessRequest, rt: RuntimeDep, designs: DesignsDep) -> dict:
    """V at the axis' modes as one parameter varies; with parameter_2, the 2-D map of the
    worst V (modal analysis at every point, in a child process on the design budget)."""
    if body.high <= body.low:
        raise field_error("high", "must exceed low")
    seq = _sequence(body)
    if body.parameter_2 is not None:
        if body.low_2 is None or body.high_2 is None or body.high_2 <= body.low_2:
            raise field_error("high_2", "give low_2 < high_2 with parameter_2")
        if body.parameter_2 == body.parameter:
            raise field_error("parameter_2", "must differ from parameter")
        first = (body.parameter, list(np.linspace(body.low, body.high, body.n)))
        second = (body.parameter_2, list(np.linspace(body.low_2, body.high_2, body.n_2)))
        try:
            out = await run_in_threadpool(designs.call, robustness_map, seq, rt.config,
                                          body.axis, first, second)  # fmt: skip
        except ValueError as exc:
            raise config_error(exc) from None
        except (DesignBudgetError, DesignBusyError) as exc:
            raise budget_error(exc, "n_2") from None
        return json_safe(out)
    try:  # modal analyses at every point: seconds, in a child (never on the event loop)
        out = await run_in_threadpool(designs.call, robustness, seq, rt.config, body.axis,
                                      body.parameter,
                                      list(np.linspace(body.low, body.high, body.n)))  # fmt: skip
    except ValueError as exc:
        raise config_error(exc) from None
    except (DesignBudgetError, DesignBusyError) as exc:
        raise budget_error(exc, "n") from None
    return json_safe(out)


@router.post("/api/design/try")
async def post_try(body: TryRequest, rt: RuntimeDep) -> dict:
    """The Design tab's *Try it*: the move unshaped and shaped by the given sequence on
    the crane as configured (20 s after each move)."""
    seq = _sequence(body)
    try:
        return await run_in_threadpool(try_move, rt.config, body.axis, seq, body.distance)
    except ValueError as exc:
        raise field_error("distance", str(exc)) from None


@router.get("/api/designs")
def list_designs(store: StoreDep) -> dict:
    return {"designs": store.designs()}


@router.post("/api/designs")
async def save_design(
    body: SaveDesignRequest, rt: RuntimeDep, store: StoreDep, designs: DesignsDep
) -> dict:
    try:
        req = DesignRequest(**body.request)
    except ValidationError as exc:
        err = exc.errors()[0]
        raise field_error(str(err["loc"][-1]) if err["loc"] else "request", err["msg"]) from None
    result = await run_design(req, rt, designs)
    store.save_design(
        body.name, req.model_dump(), result["times"], result["amplitudes"], result["spec"]
    )
    return {"name": body.name, **result}


@router.get("/api/designs/{name}")
def get_design(name: str, store: StoreDep) -> dict:
    d = store.design(name)
    if d is None:
        raise HTTPException(404, detail=f"no saved design named {name!r}")
    return d


@router.delete("/api/designs/{name}")
def delete_design(name: str, store: StoreDep) -> dict:
    if not store.delete_design(name):
        raise HTTPException(404, detail=f"no saved design named {name!r}")
    return {"deleted": name}


@router.post("/api/designs/{name}/apply")
def apply_design(name: str, body: ApplyRequest, rt: RuntimeDep, store: StoreDep) -> dict:
    d = store.design(name)
    if d is None:
        raise HTTPException(404, detail=f"no saved design named {name!r}")
    seq = ImpulseSequence(d["times"], d["amplitudes"])
    try:
        return rt.set_shaper(body.axis, seq, d["spec"] or f"design:{name}", True)
    except ConflictError as exc:
        raise conflict(exc) from None
    except ValueError as exc:
        raise field_error("amplitudes", str(exc)) from None
