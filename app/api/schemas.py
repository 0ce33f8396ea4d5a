"""Request bodies of the REST API, in one place (pydantic models = the OpenAPI schema)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from app.design.mode_body import ModeBody
from app.infra.strict import StrictBody
from app.live.limits import MAX_HOLD_S, REST_LEASE_S, STEP_MAX_M, STEP_MIN_M, TIME_SCALE_RANGE
from shapers import MAX_DURATION_S, MAX_SPEC_IMPULSES
from shapers.registry import MAX_SPEC_CHARS


class PressRequest(StrictBody):
    axis: Literal["bridge", "trolley", "hoist"]
    direction: Literal[1, -1]
    unit: Literal[1, 2, "both"] = "both"
    hold_s: float | None = Field(
        None,
        gt=0,
        le=MAX_HOLD_S,
        description=f"the hold's lease, wall-clock s: it stops by itself this long after the "
        f"last press unless the same press is repeated (default {REST_LEASE_S:g} s)",
    )


class StepRequest(StrictBody):
    axis: Literal["bridge", "trolley", "hoist"]
    direction: Literal[1, -1]
    unit: Literal[1, 2, "both"] = "both"


class ReleaseRequest(StrictBody):
    axis: Literal["bridge", "trolley", "hoist"] | None = None
    unit: Literal[1, 2, "both"] = "both"


class RuntimeSettings(StrictBody):
    time_scale: float | None = Field(
        None, ge=TIME_SCALE_RANGE[0], le=TIME_SCALE_RANGE[1],
        description="simulated seconds per wall second",
    )  # fmt: skip
    paused: bool | None = None


class PendantSettings(StrictBody):
    mode: Literal["hold", "step"] | None = None
    step_x: float | None = Field(
        None, ge=STEP_MIN_M, le=STEP_MAX_M["step_x"], description="fixed-step bridge distance, m"
    )
    step_y: float | None = Field(
        None, ge=STEP_MIN_M, le=STEP_MAX_M["step_y"], description="fixed-step trolley distance, m"
    )
    step_z: float | None = Field(
        None, ge=STEP_MIN_M, le=STEP_MAX_M["step_z"], description="fixed-step hoist distance, m"
    )


SPEC = Field(
    None,
    max_length=MAX_SPEC_CHARS,
    description="compact spec, e.g. 'zv:0.41' or 'zv:0.38*zv:0.79' (no @FILE over REST)",
)


class ShaperUpdate(StrictBody):
    spec: str | None = SPEC
    times: list[float] | None = Field(
        None,
        max_length=MAX_SPEC_IMPULSES,
        description=f"impulse times, s (with amplitudes): at most {MAX_SPEC_IMPULSES} "
        f"impulses over at most {MAX_DURATION_S:g} s",
    )
    amplitudes: list[float] | None = Field(None, max_length=MAX_SPEC_IMPULSES)
    enabled: bool | None = None


class MoveRequest(StrictBody):
    trolley: float = Field(0.0, ge=-100, le=100, description="trolley move (both trolleys), m")
    bridge: float = Field(0.0, ge=-100, le=100, description="bridge move, m")
    pause: float = Field(0.5, ge=0, le=60)
    trolley_shaper: str | None = Field(
        None, max_length=MAX_SPEC_CHARS, description="a spec, or follow[:TYPE] (see the CLI)"
    )
    bridge_shaper: str | None = Field(None, max_length=MAX_SPEC_CHARS)
    duration: float = Field(60.0, gt=0, le=600, description="simulated time after the move, s")
    hoist_to: float | None = Field(
        None, ge=0.3, le=2.6, description="hoist both cables to this length during the move, m"
    )
    hoist_to_1: float | None = Field(None, ge=0.3, le=2.6, description="cable 1 only, m")
    hoist_to_2: float | None = Field(None, ge=0.3, le=2.6, description="cable 2 only, m")
    config: dict | None = Field(None, description="configuration fields to change for this move")


class SequenceBody(StrictBody):
    times: list[float] = Field(min_length=1, max_length=MAX_SPEC_IMPULSES)
    amplitudes: list[float] = Field(min_length=1, max_length=MAX_SPEC_IMPULSES)


class EvaluateRequest(SequenceBody):
    modes: list[dict] | None = Field(None, description="modes as in a design request")
    f_max: float = Field(3.0, gt=0, le=50)
    points: int = Field(601, ge=11, le=5000)
    move: dict | None = None


class RobustnessRequest(SequenceBody):
    axis: Literal["trolley", "bridge"]
    parameter: Literal["payload_mass", "cable_length"]
    low: float = Field(gt=0)
    high: float = Field(gt=0)
    n: int = Field(11, ge=2, le=101)
    parameter_2: Literal["payload_mass", "cable_length"] | None = Field(
        None, description="a second parameter: the answer is a 2-D map (worst V)"
    )
    low_2: float | None = Field(None, gt=0)
    high_2: float | None = Field(None, gt=0)
    n_2: int = Field(11, ge=2, le=41)


class RecommendRequest(StrictBody):
    """The candidates over an uncertainty: +/- a fraction of each mode, or the modes over
    a cable-length range (both cables)."""

    axis: Literal["trolley", "bridge"]
    modes: list[ModeBody] | None = Field(
        None, max_length=4, description="default: the axis' modes on the crane as it is now"
    )
    uncertainty: float = Field(0.1, ge=0, le=0.5, description="each mode within +/- this")
    cable_range: tuple[float, float] | None = Field(
        None, strict=False, description="[low, high] m: the modes over these cable lengths instead"
    )
    vtol: float = Field(0.05, gt=0, lt=1)
    step: float | None = Field(
        None, gt=0, le=10, description="BCB distance for the residual, m (default: the pendant's)"
    )


class TryRequest(SequenceBody):
    axis: Literal["trolley", "bridge"]
    distance: float = Field(gt=0, le=8.0, description="move distance, m")


class SaveDesignRequest(StrictBody):
    name: str = Field(min_length=1, max_length=100)
    request: dict = Field(description="a design request (as for POST /api/design)")


class ApplyRequest(StrictBody):
    axis: Literal["trolley", "bridge", "hoist"]
