"""Shaper design, the model behind the design panel and /api/design.

One request (type, modes with frequency/damping/role, and the type's parameters)
gives one result: the impulse sequence, its sensitivity curve, and the figures an
engineer reads off (duration in s and in periods, 5 % insensitivity, V at each
plant mode). Single-mode types become convolved multi-mode shapers, one factor per
included mode.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

import numpy as np
from pydantic import BaseModel, Field, create_model

from app.design.mode_body import ModeBody, mode_body
from app.design.modes import design_target
from app.infra.strict import StrictBody
from plant import CraneConfig
from plant import axis_modes as plant_axis_modes
from shapers import (
    SHAPER_TYPES,
    ImpulseSequence,
    TargetMode,
    check_size,
    insensitivity,
    residual_vibration,
    si_ranges,
    to_spec,
    total_shaper,
    trapezoid_shaper,
)
from shapers.sma import sma_initial_guess

DESIGN_TYPES = list(SHAPER_TYPES)


class ModeSpec(ModeBody):
    """A design target at the edge (REST, panel): a mode plus an include flag and role."""

    include: bool = True
    role: str = Field("suppress", pattern="^(suppress|amplify)$")


class MoveSpec(StrictBody):
    distance: float = Field(gt=0, le=10)
    accel: float = Field(1.0, ge=0.01, le=10)
    v_max: float = Field(0.33, ge=0.01, le=5)


Hz = Annotated[float, Field(ge=0.01, le=50)]
Damping = Annotated[float, Field(ge=0, lt=1)]


def _param_fields() -> dict:
    """One request field per parameter of any table row, with the row's bounds."""
    fields: dict = {}
    for st in SHAPER_TYPES.values():
        for p in st.params:
            if p.name in fields:
                continue
            lo = {"gt": p.low} if p.low_open else {"ge": p.low}
            default = p.default
            kind = float if default is not None else float | None
            fields[p.name] = (kind, Field(default, le=p.high, description=p.about, **lo))
    return fields


class _DesignBase(StrictBody):
    type: str = Field(pattern="^(" + "|".join(DESIGN_TYPES) + ")$")
    modes: list[ModeSpec] = Field(min_length=1, max_length=8)
    ranges: list[tuple[Hz, Hz, Damping]] | None = Field(
        None,
        max_length=8,
        strict=False,  # JSON gives lists
        description="SI: explicit (f_low, f_high, damping_ratio) bands instead of the modes",
    )
    f_max: float = Field(3.0, gt=0, le=50)
    points: int = Field(601, ge=11, le=5000)
    move: MoveSpec | None = None


DesignRequest = create_model("DesignRequest", __base__=_DesignBase, **_param_fields())


@dataclass
class DesignResult:
    request: BaseModel
    shaper: ImpulseSequence
    spec: str | None
    extra: dict

    def curve(self) -> tuple[np.ndarray, np.ndarray]:
        f = np.linspace(0.0, self.request.f_max, self.request.points)
        return f, residual_vibration(self.shaper, f, 0.0)

    def to_dict(self, plant_modes: list[tuple[float, float]] | None = None) -> dict:
        return {
            **self.shaper.to_dict(),
            "spec": self.spec,
            **self.extra,
            **metrics(self.shaper, self.request, plant_modes),
        }


def metrics(
    seq: ImpulseSequence, req: BaseModel, plant_modes: list[tuple[float, float]] | None = None
) -> dict:
    """Curve and figures of merit of a sequence (for a design or a given sequence)."""
    used = [m for m in req.modes if m.include] or req.modes
    f_low = min(m.frequency_hz for m in used)
    f = np.linspace(0.0, req.f_max, req.points)
    out = {
        "type": req.type,
        "n_impulses": seq.n,
        "duration_periods": seq.duration * f_low,
        "curve": {"f_hz": f.tolist(), "v": residual_vibration(seq, f, 0.0).tolist()},
        "v_at_modes": [
            {
                "frequency_hz": m.frequency_hz,
                "damping_ratio": m.damping_ratio,
                "v": float(residual_vibration(seq, m.frequency_hz, m.damping_ratio)),
            }
            for m in req.modes
        ],
    }
    if plant_modes:
        out["v_at_plant_modes"] = [
            {"frequency_hz": fm, "damping_ratio": z, "v": float(residual_vibration(seq, fm, z))}
            for fm, z in plant_modes
        ]
    if seq.gain > 0:
        m0 = min(used, key=lambda m: m.frequency_hz)
        lo, hi, width = insensitivity(seq, m0.frequency_hz, m0.damping_ratio, 0.05)
        out["insensitivity_5pct"] = {
            "f_low": None if np.isnan(lo) else lo,
            "f_high": None if np.isnan(hi) else hi,
            "relative_width": width,
        }
    if req.move is not None:
        trap = trapezoid_shaper(req.move.distance, req.move.accel, req.move.v_max)
        tot = total_shaper(trap, seq)
        out["total_curve"] = {"f_hz": f.tolist(), "v": residual_vibration(tot, f, 0.0).tolist()}
        out["total_shaper_factor"] = [
            {
                "frequency_hz": m.frequency_hz,
                "v": float(residual_vibration(tot, m.frequency_hz, m.damping_ratio)),
            }
            for m in used
        ]
    return out


def request_targets(req: BaseModel) -> list[TargetMode]:
    """The request's included modes (or its explicit SI bands) as design targets."""
    if req.ranges:
        return [
            TargetMode(0.5 * (lo + hi), z, "suppress", None, (lo, hi)) for lo, hi, z in req.ranges
        ]
    roles = SHAPER_TYPES[req.type].roles  # other types ignore a role set for SMA
    return [design_target(m, m.role if roles else "suppress") for m in req.modes if m.include]


def request_params(req: BaseModel) -> dict:
    """The parameters the request's table row takes."""
    return {p.name: getattr(req, p.name) for p in SHAPER_TYPES[req.type].params}


def design(req: BaseModel) -> DesignResult:
    """Build the shaper a request describes. ValueError (with the reason) if impossible."""
    targets = request_targets(req)
    if not targets:
        raise ValueError("modes: include at least one mode")
    st = SHAPER_TYPES[req.type]
    params = request_params(req)
    seq = check_size(st.design(targets, params), "a designed shaper")
    extra: dict = {}
    if st.roles:  # SMA reports its initial guess and the V_a it aimed for
        amp = next(m for m in targets if m.role == "amplify")
        guess = sma_initial_guess([m for m in targets if m.role == "suppress"], amp)
        va0 = float(residual_vibration(guess, amp.frequency_hz, amp.damping_ratio))
        extra.update(
            va_initial=va0,
            va_target=params["ka"] * (va0 if params["va"] is None else params["va"]),
            initial_guess={"n_impulses": guess.n, "duration_s": guess.duration},
        )
    if st.bands:
        extra["ranges"] = [
            [r.f_low, r.f_high, r.zeta]
            for r in si_ranges(targets, params["vtol"], params["insensitivity"])
        ]
    return DesignResult(req, seq, to_spec(req.type, targets, params), extra)


def design_modes(c: CraneConfig, axis: str) -> list[ModeSpec]:
    """The plant's modes an axis excites (plant.axis_modes), as design-request modes."""
    ms = plant_axis_modes(c, axis)
    return [ModeSpec(**mode_body(m).model_dump()) for m in ms]


def robustness(
    seq: ImpulseSequence, c: CraneConfig, axis: str, parameter: str, values: list[float]
) -> dict:
    """V at each of the axis' modes as payload mass or cable length varies (modal analysis)."""
    if parameter not in ("payload_mass", "cable_length"):
        raise ValueError("parameter: payload_mass or cable_length")
    rows = []
    for v in values:
        changes = (
            {"payload_mass": v}
            if parameter == "payload_mass"
            else {"cable_length_1": v, "cable_length_2": v}
        )
        cfg = c.replace(**changes)
        ms = plant_axis_modes(cfg, axis)
        rows.append(
            {
                "value": v,
                "modes": [
                    {
                        "frequency_hz": m.frequency_hz,
                        "v": float(residual_vibration(seq, m.frequency_hz, m.damping_ratio)),
                    }
                    for m in ms
                ],
            }
        )
    return {"parameter": parameter, "axis": axis, "rows": rows}


def _changes(parameter: str, v: float) -> dict:
    if parameter == "payload_mass":
        return {"payload_mass": v}
    return {"cable_length_1": v, "cable_length_2": v}


def _robustness_rows(settings: tuple, chunk: list) -> list[dict]:
    """A sweep task: worst V over the axis' modes at each (p1, p2) point."""
    times, amps, config, axis, names = settings
    seq, c = ImpulseSequence(times, amps), CraneConfig.from_dict(config)
    out = []
    for i, point in chunk:
        changes = {k: v for name in names for k, v in _changes(name, point[name]).items()}
        ms = plant_axis_modes(c.replace(**changes), axis)
        vs = [float(residual_vibration(seq, m.frequency_hz, m.damping_ratio)) for m in ms]
        out.append({"index": i, **point, "worst_v": max(vs), "v": vs,
                    "modes_hz": [m.frequency_hz for m in ms]})  # fmt: skip
    return out


def robustness_map(
    seq: ImpulseSequence, c: CraneConfig, axis: str,
    first: tuple[str, list[float]], second: tuple[str, list[float]],
) -> dict:  # fmt: skip
    """The 2-D robustness map: worst V over the axis' modes (modal analysis at each point)
    as two parameters vary, run by the sweep engine. worst_v[j][i] is at
    (first values[i], second values[j])."""
    from app.sweep.engine import run_sweep

    (p1, xs), (p2, ys) = first, second
    for p in (p1, p2):
        if p not in ("payload_mass", "cable_length"):
            raise ValueError("parameter: payload_mass or cable_length")
    if p1 == p2:
        raise ValueError("parameter_2: must differ from parameter")
    points = [{p1: float(x), p2: float(y)} for y in ys for x in xs]
    rows: list[dict] = []
    settings = (seq.times.tolist(), seq.amplitudes.tolist(), c.to_dict(), axis, (p1, p2))
    run_sweep(settings, points, rows.extend, task=_robustness_rows, in_process=True)
    rows.sort(key=lambda r: r["index"])
    grid = [[rows[j * len(xs) + i]["worst_v"] for i in range(len(xs))] for j in range(len(ys))]
    return {"axis": axis, "parameters": [p1, p2], "values_1": list(xs), "values_2": list(ys),
            "worst_v": grid, "points": rows}  # fmt: skip


TRY_S = 20.0  # simulated after each try-it move, s


def try_move(c: CraneConfig, axis: str, seq: ImpulseSequence, distance: float) -> dict:
    """The Design tab's *Try it*: the same move on crane c unshaped and shaped by seq.

    Residual sway (m p-p, per hook) over TRY_S s after each move, and hook 2's position
    along the axis on a common time grid (t_s, unshaped_m, shaped_m) for a plot.
    """
    from plant import run_batch, simulate_move

    if axis not in ("bridge", "trolley"):
        raise ValueError("axis: bridge or trolley")

    def one(shaper):
        kw = {axis: distance, f"{axis}_shaper": shaper}
        return simulate_move(c, duration=TRY_S, **kw)

    un, sh = run_batch(one, [None, (seq.times, seq.amplitudes)])
    j = 0 if axis == "bridge" else 1
    t = np.linspace(0, max(un.trajectory.t[-1], sh.trajectory.t[-1]), 800)
    return {
        "axis": axis,
        "distance_m": distance,
        "duration_s": TRY_S,
        "residual_pp_m": {"unshaped": un.residual_pp_m, "shaped": sh.residual_pp_m},
        "status": {"unshaped": un.status, "shaped": sh.status},
        "hook2": {
            "t_s": t.tolist(),
            "unshaped_m": np.interp(t, un.trajectory.t, un.trajectory.hook_2[:, j]).tolist(),
            "shaped_m": np.interp(t, sh.trajectory.t, sh.trajectory.hook_2[:, j]).tolist(),
        },
    }
