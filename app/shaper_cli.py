"""`dualhoist shaper TYPE ...`: design a shaper, print it, plot its sensitivity."""

from __future__ import annotations

import argparse
import json

import numpy as np

from shapers import (
    SHAPER_TYPES,
    FrequencyRange,
    ImpulseSequence,
    Mode,
    convolve_all,
    half_bcb_shaper,
    insensitivity,
    parse_spec,
    residual_vibration,
    si_shaper,
    sma_design,
    trapezoid_shaper,
)

EPILOG = """examples:
  dualhoist shaper zv --freq 0.41 --json
  dualhoist shaper zv --freq 0.38 --freq 0.79          (convolved two-mode ZV)
  dualhoist shaper ei --freq 0.4 --vtol 0.05 --zeta 0.02 --plot ei.png
  dualhoist shaper si --range 0.34:0.42:0.065 --range 0.75:0.83:0.03 --vtol 0.05
  dualhoist shaper sma --amplify 0.45:0.65 --suppress 0.38 --suppress 0.79
  dualhoist shaper trapezoid --distance 1.2 --accel 1 --vmax 0.33
  dualhoist shaper --spec 'zv:0.38*zv:0.79' --json
frequencies in Hz, V_tol and V bounds as fractions (0.05 = 5 %)."""


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "shaper",
        help="design an input shaper and show its sensitivity",
        description="Design an input shaper. Types:\n"
        + "\n".join(f"  {t.name:10s} {t.about}" for t in SHAPER_TYPES.values()),
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("type", nargs="?", choices=list(SHAPER_TYPES), help="shaper type")
    p.add_argument("--spec", help="compact spec string instead of TYPE, e.g. 'zv:0.38*zv:0.79'")
    p.add_argument(
        "--freq",
        type=float,
        action="append",
        default=[],
        metavar="HZ",
        help="design frequency; repeat for a convolved multi-mode shaper",
    )
    p.add_argument("--zeta", type=float, default=0.0, help="damping ratio (default 0)")
    p.add_argument("--vtol", type=float, default=0.05, help="tolerable vibration (EI, SI)")
    p.add_argument(
        "--range",
        action="append",
        default=[],
        metavar="LO:HI[:ZETA]",
        help="SI frequency range; repeat for several",
    )
    p.add_argument("--amplify", metavar="HZ[:VA]", help="SMA: mode to amplify and bound V_a")
    p.add_argument(
        "--suppress",
        action="append",
        default=[],
        metavar="HZ[:VJ]",
        help="SMA: mode to suppress (V_j default 0); repeatable",
    )
    p.add_argument("--ka", type=float, default=1.0, help="SMA: raise V_a by this factor")
    p.add_argument("--distance", type=float, help="trapezoid: move distance, m")
    p.add_argument("--accel", type=float, default=1.0, help="trapezoid: acceleration, m/s^2")
    p.add_argument("--vmax", type=float, default=0.33, help="trapezoid: max velocity, m/s")
    p.add_argument("--plot", metavar="FILE.png", help="write the sensitivity curve as PNG")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.set_defaults(func=run)


def _pair(text: str, what: str) -> tuple[float, float | None]:
    parts = text.split(":")
    if len(parts) > 2:
        raise ValueError(f"{what} is HZ[:V], got {text!r}")
    try:
        vals = [float(x) for x in parts]
    except ValueError:
        raise ValueError(f"{what} is HZ[:V] with numbers, got {text!r}") from None
    return vals[0], (vals[1] if len(vals) > 1 else None)


def design(args: argparse.Namespace) -> tuple[ImpulseSequence, dict, list[float]]:
    """Build the shaper the arguments describe: (sequence, extra JSON fields, marks)."""
    if args.spec:
        seq = parse_spec(args.spec)
        return seq, {"spec": args.spec}, list(args.freq)
    if not args.type:
        raise ValueError("give a shaper TYPE or --spec")
    st = SHAPER_TYPES[args.type]
    extra: dict = {}
    if st.family in ("single", "ei"):
        if not args.freq:
            raise ValueError(f"{args.type} needs --freq HZ")
        if st.family == "ei":
            parts = [st.build(f, args.zeta, args.vtol) for f in args.freq]
        else:
            parts = [st.build(f, args.zeta) for f in args.freq]
        seq = convolve_all(parts)
        return seq, extra, list(args.freq)
    if st.family == "si":
        if not args.range:
            raise ValueError("si needs at least one --range LO:HI[:ZETA]")
        ranges = []
        for r in args.range:
            parts = r.split(":")
            if len(parts) not in (2, 3):
                raise ValueError(f"--range is LO:HI[:ZETA], got {r!r}")
            try:
                nums = [float(x) for x in parts]
            except ValueError:
                raise ValueError(f"--range is LO:HI[:ZETA] with numbers, got {r!r}") from None
            z = nums[2] if len(nums) == 3 else args.zeta
            ranges.append(FrequencyRange(nums[0], nums[1], z, args.vtol))
        seq = si_shaper(ranges)
        extra["ranges"] = [[r.f_low, r.f_high, r.zeta, r.v_tol] for r in ranges]
        return seq, extra, [0.5 * (r.f_low + r.f_high) for r in ranges]
    if st.family == "sma":
        if not args.amplify or not args.suppress:
            raise ValueError("sma needs --amplify HZ[:VA] and at least one --suppress HZ[:VJ]")
        fa, va = _pair(args.amplify, "--amplify")
        sup = []
        for s in args.suppress:
            fs, vj = _pair(s, "--suppress")
            sup.append(Mode(fs, args.zeta, vj))
        res = sma_design(sup, Mode(fa, args.zeta, va), args.ka)
        extra.update(
            va_initial=res.va_initial,
            va_target=res.va_target,
            initial_guess_duration_s=res.initial_guess.duration,
            initial_guess_impulses=res.initial_guess.n,
        )
        return res.shaper, extra, [fa] + [m.freq_hz for m in sup]
    if args.distance is None:
        raise ValueError("trapezoid needs --distance M")
    seq = trapezoid_shaper(args.distance, args.accel, args.vmax)
    ta = float(seq.times[1])
    extra["half_bcb"] = half_bcb_shaper(ta).to_dict()
    return seq, extra, list(args.freq)


def run(args: argparse.Namespace) -> int:
    seq, extra, marks = design(args)
    out = {"type": args.type or "spec", **seq.to_dict(), "n_impulses": seq.n, **extra}
    if marks:
        v = residual_vibration(seq, np.asarray(marks), args.zeta)
        out["design_frequencies_hz"] = marks
        out["residual_at_design"] = [float(x) for x in v]
        if seq.gain != 0:
            lo, hi, width = insensitivity(seq, marks[0], args.zeta, 0.05)
            out["insensitivity_5pct"] = {"f_low": lo, "f_high": hi, "relative_width": width}
            out["duration_periods"] = seq.duration * min(marks)
    if args.plot:
        from .plots import sensitivity_png

        sensitivity_png(args.plot, seq, f"{out['type']} shaper", marks, args.zeta)
        out["plot"] = args.plot
    if args.json:
        print(json.dumps(json_safe(out), indent=2, allow_nan=False))
    else:
        print(f"{out['type']} shaper: {seq.n} impulses, duration {seq.duration:.4f} s")
        print("   t (s)      A")
        for t, a in zip(seq.times, seq.amplitudes, strict=True):
            print(f"  {t:8.4f}  {a:+.5f}")
        for f, v in zip(out.get("design_frequencies_hz", []), out.get("residual_at_design", [])):
            print(f"  V({f:g} Hz) = {100 * v:.3f} %")
        if args.plot:
            print(f"  sensitivity plot: {args.plot}")
    return 0


def json_safe(x: object) -> object:
    """NaN and inf become null so the output is strict JSON."""
    if isinstance(x, dict):
        return {k: json_safe(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [json_safe(v) for v in x]
    if isinstance(x, float) and not np.isfinite(x):
        return None
    return x
