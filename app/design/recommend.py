"""A recommended shaper: the crane's version of an auto-calibration. Given an axis' modes
and how uncertain they are (a band of +/- a fraction, or a cable-length range), each
candidate type is designed, its worst V over the uncertainty and the residual a BCB move
leaves are measured, and the shortest candidate that holds V_tol over the whole
uncertainty is marked."""

from __future__ import annotations

import numpy as np

from app.design.follow import at_lengths
from app.design.modes import design_targets
from plant import CraneConfig, axis_modes, simulate_move
from shapers import (
    SHAPER_TYPES,
    ImpulseSequence,
    TargetMode,
    parse_design,
    residual_vibration,
    shaper_type,
    to_spec,
)

CANDIDATES = tuple(name for name, st in SHAPER_TYPES.items() if st.recommend)
BAND_POINTS = 201  # frequencies per mode band at which V is evaluated
LENGTH_POINTS = 9  # cable lengths sampled over a cable-length range


def bands_from_fraction(modes: list[TargetMode], uncertainty: float) -> list[TargetMode]:
    """Each mode with its band f (1 -/+ uncertainty)."""
    if not 0 <= uncertainty < 1:
        raise ValueError(f"uncertainty: a fraction in [0, 1), got {uncertainty!r}")
    return [TargetMode(m.frequency_hz, m.damping_ratio,
                       band_hz=(m.frequency_hz * (1 - uncertainty),
                                m.frequency_hz * (1 + uncertainty)))
            for m in modes]  # fmt: skip


def bands_from_lengths(c: CraneConfig, axis: str, lo: float, hi: float) -> list[TargetMode]:
    """The axis' modes over a range of cable lengths (both cables): each mode's band spans
    its frequencies there; it is designed at the band's middle."""
    lim = c.limits
    if not lim.cable_min <= lo <= hi <= lim.cable_max:
        raise ValueError(f"cable_range: within {lim.cable_min:g}-{lim.cable_max:g} m, "
                         f"low <= high, got {lo:g}-{hi:g}")  # fmt: skip
    per = [axis_modes(at_lengths(c, (x, x)), axis) for x in np.linspace(lo, hi, LENGTH_POINTS)]
    n = min(len(ms) for ms in per)
    out = []
    for j in range(n):
        f = [ms[j].frequency_hz for ms in per]
        zeta = float(np.mean([ms[j].damping_ratio for ms in per]))
        out.append(TargetMode(0.5 * (min(f) + max(f)), zeta, band_hz=(min(f), max(f))))
    return out


def worst_v(seq: ImpulseSequence, modes: list[TargetMode]) -> float:
    """The largest V over every mode's band."""
    return max(float(np.max(residual_vibration(seq, np.linspace(*m.band_hz, BAND_POINTS),
                                               m.damping_ratio)))
               for m in modes)  # fmt: skip


def _design(kind: str, modes: list[TargetMode], vtol: float) -> tuple[ImpulseSequence, str]:
    """The candidate and its spec; designed from the spec itself, so that installing the
    spec later gives these very impulses."""
    st = shaper_type(kind)
    params = {"vtol": vtol} if any(p.name == "vtol" for p in st.params) else {}
    # SI holds V_tol over the bands themselves; the others take the bands' modes
    spec = to_spec(kind, modes if st.bands else design_targets(modes), params)
    st, parsed, checked = parse_design(spec)
    return st.design(parsed, checked), spec


def recommend(
    modes: list[TargetMode], vtol: float, c: CraneConfig | None = None,
    axis: str = "bridge", step: float | None = None,
) -> dict:  # fmt: skip
    """Every candidate (type, times, amplitudes, duration_s, worst_v, holds, and the
    residual p-p of a BCB move of `step` m on crane c along the axis, if given) and the
    recommended one: the shortest that holds V_tol over every band (None if none does)."""
    if not 0 < vtol < 1:
        raise ValueError(f"vtol: a fraction in (0, 1), got {vtol!r}")
    out = []
    for kind in CANDIDATES:
        try:
            seq, spec = _design(kind, modes, vtol)
        except ValueError as exc:  # e.g. an SI band too wide to meet
            out.append({"type": kind, "error": str(exc)})
            continue
        row = {"type": kind, "spec": spec, **seq.to_dict(), "duration_s": seq.duration,
               "n_impulses": seq.n, "worst_v": worst_v(seq, modes)}  # fmt: skip
        row["holds"] = row["worst_v"] <= vtol * (1 + 1e-6)
        if c is not None and step:
            move = {axis: step, f"{axis}_shaper": (seq.times, seq.amplitudes)}
            r = simulate_move(c, duration=30.0, **move)
            row["residual_pp_m"] = max(r.residual_pp_m[h]["total"] for h in ("hook1", "hook2"))
        out.append(row)
    ok = [r for r in out if r.get("holds")]
    best = min(ok, key=lambda r: r["duration_s"]) if ok else None
    return {"candidates": out, "recommended": best, "vtol": vtol,
            "bands_hz": [list(m.band_hz) for m in modes],
            "band_zetas": [m.damping_ratio for m in modes]}  # fmt: skip


def recommend_payload(payload: dict) -> dict:
    """recommend() from plain values (REST runs it in a design child): config, axis,
    modes [[Hz, zeta]] or cable_range, uncertainty, vtol, step."""
    c = CraneConfig.from_dict(payload["config"])
    axis = payload["axis"]
    if payload.get("cable_range"):
        modes = bands_from_lengths(c, axis, *payload["cable_range"])
    else:
        base = [TargetMode(f, z) for f, z in payload["modes"]]
        modes = bands_from_fraction(base, payload["uncertainty"])
    return recommend(modes, payload["vtol"], c, axis, payload["step"])
