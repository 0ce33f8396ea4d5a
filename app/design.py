"""Shaper design, the model behind the design panel and /api/design.

One request (type, modes with frequency/damping/role, and the type's parameters)
gives one result: the impulse sequence, its sensitivity curve, and the figures an
engineer reads off (duration in s and in periods, 5 % insensitivity, V at each
plant mode). Single-mode types become convolved multi-mode shapers, one factor per
included mode.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydantic import BaseModel, Field

from plant import CraneConfig
from plant import axis_modes as plant_axis_modes
from shapers import (
    SHAPER_TYPES,
    FrequencyRange,
    ImpulseSequence,
    Mode,
    convolve_all,
    insensitivity,
    residual_vibration,
    si_shaper,
    sma_design,
    total_shaper,
    trapezoid_shaper,
)

DESIGN_TYPES = [n for n, t in SHAPER_TYPES.items() if t.family != "move"]


class ModeSpec(BaseModel):
    frequency_hz: float = Field(gt=0, le=50)
    zeta: float = Field(0.0, ge=0, lt=1)
    include: bool = True
    role: str = Field("suppress", pattern="^(suppress|amplify)$")


class MoveSpec(BaseModel):
    distance: float = Field(gt=0, le=10)
    accel: float = Field(1.0, gt=0, le=10)
    v_max: float = Field(0.33, gt=0, le=5)


class DesignRequest(BaseModel):
    type: str = Field(pattern="^(" + "|".join(DESIGN_TYPES) + ")$")
    modes: list[ModeSpec] = Field(min_length=1, max_length=8)
    vtol: float = Field(0.05, gt=0, lt=0.5, description="EI / SI tolerable vibration")
    insensitivity: float = Field(
        0.1, gt=0, lt=0.9, description="SI: keep V <= vtol within +/- this fraction of each mode"
    )
    ranges: list[tuple[float, float, float]] | None = Field(
        None, description="SI: explicit (f_low, f_high, zeta) ranges instead of +/- insensitivity"
    )
    va: float | None = Field(None, gt=0, le=9, description="SMA: V_a bound (default V_a0)")
    vj: float = Field(0.0, ge=0, lt=1, description="SMA: V bound on suppressed modes")
    ka: float = Field(1.0, gt=0, le=5, description="SMA: raise V_a by this factor")
    f_max: float = Field(3.0, gt=0, le=50)
    points: int = Field(601, ge=11, le=5000)
    move: MoveSpec | None = None


@dataclass
class DesignResult:
    request: DesignRequest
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
    seq: ImpulseSequence, req: DesignRequest, plant_modes: list[tuple[float, float]] | None = None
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
                "zeta": m.zeta,
                "v": float(residual_vibration(seq, m.frequency_hz, m.zeta)),
            }
            for m in req.modes
        ],
    }
    if plant_modes:
        out["v_at_plant_modes"] = [
            {"frequency_hz": fm, "zeta": z, "v": float(residual_vibration(seq, fm, z))}
            for fm, z in plant_modes
        ]
    if seq.gain > 0:
        m0 = min(used, key=lambda m: m.frequency_hz)
        lo, hi, width = insensitivity(seq, m0.frequency_hz, m0.zeta, 0.05)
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
                "v": float(residual_vibration(tot, m.frequency_hz, m.zeta)),
            }
            for m in used
        ]
    return out


def _num(x: float) -> str:
    return f"{x:.6g}"


def design(req: DesignRequest) -> DesignResult:
    """Build the shaper a request describes. ValueError (with the reason) if impossible."""
    used = [m for m in req.modes if m.include]
    if not used:
        raise ValueError("modes: include at least one mode")
    st = SHAPER_TYPES[req.type]
    extra: dict = {}
    if st.family == "single":
        seq = convolve_all([st.build(m.frequency_hz, m.zeta) for m in used])
        spec = "*".join(f"{req.type}:{_num(m.frequency_hz)}:{_num(m.zeta)}" for m in used)
    elif st.family == "ei":
        seq = convolve_all([st.build(m.frequency_hz, m.zeta, req.vtol) for m in used])
        spec = "*".join(
            f"{req.type}:{_num(m.frequency_hz)}:{_num(req.vtol)}:{_num(m.zeta)}" for m in used
        )
    elif st.family == "si":
        if req.ranges:
            ranges = [FrequencyRange(lo, hi, z, req.vtol) for lo, hi, z in req.ranges]
        else:
            k = req.insensitivity
            ranges = [
                FrequencyRange(m.frequency_hz * (1 - k), m.frequency_hz * (1 + k), m.zeta, req.vtol)
                for m in used
            ]
        seq = si_shaper(ranges)
        spec = (
            "si:"
            + ",".join(f"{_num(r.f_low)}-{_num(r.f_high)}@{_num(r.zeta)}" for r in ranges)
            + f":{_num(req.vtol)}"
        )
        extra["ranges"] = [[r.f_low, r.f_high, r.zeta] for r in ranges]
    else:
        amp = [m for m in used if m.role == "amplify"]
        sup = [m for m in used if m.role == "suppress"]
        if len(amp) != 1:
            raise ValueError(
                "modes: SMA amplifies exactly one mode (set one mode's role to amplify)"
            )
        if not sup:
            raise ValueError("modes: SMA needs at least one mode to suppress")
        res = sma_design(
            [Mode(m.frequency_hz, m.zeta, req.vj) for m in sup],
            Mode(amp[0].frequency_hz, amp[0].zeta, req.va),
            req.ka,
        )
        seq = res.shaper
        spec = None  # per-mode damping does not fit the compact form; impulses are kept
        extra.update(
            va_initial=res.va_initial,
            va_target=res.va_target,
            initial_guess={
                "n_impulses": res.initial_guess.n,
                "duration_s": res.initial_guess.duration,
            },
        )
    return DesignResult(req, seq, spec, extra)


def axis_modes(c: CraneConfig, axis: str) -> list[ModeSpec]:
    """The plant's modes an axis excites (plant.axis_modes), as design-request modes."""
    ms = plant_axis_modes(c, axis)
    return [ModeSpec(frequency_hz=m.frequency_hz, zeta=m.damping_ratio) for m in ms]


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
        ms = axis_modes(cfg, axis)
        rows.append(
            {
                "value": v,
                "modes": [
                    {
                        "frequency_hz": m.frequency_hz,
                        "v": float(residual_vibration(seq, m.frequency_hz, m.zeta)),
                    }
                    for m in ms
                ],
            }
        )
    return {"parameter": parameter, "axis": axis, "rows": rows}
