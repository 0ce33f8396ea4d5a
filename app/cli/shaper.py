"""`dualhoist shaper TYPE ...`: design a shaper, print it, plot its sensitivity."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import TYPE_CHECKING

import shapers
from app.cli import recommend as recommend_cli
from app.cli.recommend import HELP as RECOMMEND_HELP
from app.infra.jsonsafe import json_safe
from shapers import SHAPER_TYPES  # the table reads without numpy: --help stays light

if TYPE_CHECKING:
    from shapers import ImpulseSequence, TargetMode

EPILOG = (
    """examples:
  dualhoist shaper zv --freq 0.41 --json
  dualhoist shaper zv --freq 0.38 --freq 0.79          (convolved two-mode ZV)
  dualhoist shaper ei --freq 0.4 --vtol 0.05 --zeta 0.02 --plot ei.png
  dualhoist shaper si --range 0.34:0.42:0.065 --range 0.75:0.83:0.03 --vtol 0.05
  dualhoist shaper si --freq 0.3842 --freq 0.7959 --insensitivity 0.1
  dualhoist shaper sma --amplify 0.45:0.65 --suppress 0.38 --suppress 0.79
  dualhoist shaper trapezoid --distance 1.2 --accel 1 --vmax 0.33
  dualhoist shaper --spec 'zv:0.38*zv:0.79' --json
  dualhoist shaper --spec @design.json                 (times and amplitudes from a file)
  dualhoist shaper export zv:0.43 --cycle-ms 10 --format st   (for a PLC: see its --help)
frequencies in Hz, V_tol and V bounds as fractions (0.05 = 5 %).
spec grammar (one factor per type, '*' convolves):
"""
    + "\n".join(f"  {t.grammar}" for t in SHAPER_TYPES.values())
    + "\n"
    + RECOMMEND_HELP
)

TYPES = [*SHAPER_TYPES, "trapezoid", "recommend"]


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "shaper",
        help="design an input shaper and show its sensitivity",
        description="Design an input shaper. Types:\n"
        + "\n".join(f"  {t.name:10s} {t.about}" for t in SHAPER_TYPES.values())
        + "\n  trapezoid  a BCB move as impulses (+1, -1, -1, +1)"
        + "\n  recommend  every candidate over an uncertainty, the shortest that holds marked",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("type", nargs="?", choices=TYPES, help="shaper type")
    p.add_argument("--spec", help="spec string instead of TYPE, e.g. 'zv:0.38*zv:0.79', or @FILE")
    p.add_argument(
        "--freq",
        type=float,
        action="append",
        default=[],
        metavar="HZ",
        help="design frequency; repeat for a multi-mode shaper",
    )
    p.add_argument("--zeta", type=float, default=0.0, help="damping ratio of every mode (0)")
    p.add_argument(
        "--range",
        action="append",
        default=[],
        metavar="LO:HI[:ZETA]",
        help="SI frequency band; repeat for several",
    )
    p.add_argument("--amplify", metavar="HZ[:VA]", help="SMA: mode to amplify and bound V_a")
    p.add_argument(
        "--suppress",
        action="append",
        default=[],
        metavar="HZ[:VJ]",
        help="SMA: mode to suppress (V_j default 0); repeatable",
    )
    seen: set[str] = set()
    for st in SHAPER_TYPES.values():  # every row's parameters, once each
        for prm in st.params:
            if prm.name not in seen:
                seen.add(prm.name)
                p.add_argument(f"--{prm.name}", type=float, default=None, help=prm.about)
    p.add_argument("--distance", type=float, help="trapezoid: move distance, m")
    p.add_argument("--accel", type=float, default=1.0, help="trapezoid: acceleration, m/s^2")
    p.add_argument("--vmax", type=float, default=0.33, help="trapezoid: max velocity, m/s")
    p.add_argument("--plot", metavar="FILE.png", help="write the sensitivity curve as PNG")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    recommend_cli.add_arguments(p)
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


def read_spec(spec: str) -> ImpulseSequence:
    """A spec string, or @FILE with times and amplitudes (the CLI alone reads files)."""
    if spec.strip().startswith("@"):
        path = Path(spec.strip()[1:])
        try:
            return shapers.ImpulseSequence.from_dict(json.loads(path.read_text()))
        except OSError as exc:
            raise ValueError(f"cannot read shaper file {path}: {exc.strerror}") from None
        except json.JSONDecodeError as exc:
            raise ValueError(f"shaper file {path} is not JSON: {exc.msg}") from None
    return shapers.parse_spec(spec)


def targets(args: argparse.Namespace) -> list[TargetMode]:
    """The modes the arguments name: --freq, --range (SI bands), --amplify/--suppress."""
    out = [shapers.TargetMode(f, args.zeta) for f in args.freq]
    for r in args.range:
        parts = r.split(":")
        if len(parts) not in (2, 3):
            raise ValueError(f"--range is LO:HI[:ZETA], got {r!r}")
        try:
            nums = [float(x) for x in parts]
        except ValueError:
            raise ValueError(f"--range is LO:HI[:ZETA] with numbers, got {r!r}") from None
        z = nums[2] if len(nums) == 3 else args.zeta
        out.append(shapers.TargetMode(0.5 * (nums[0] + nums[1]), z, band_hz=(nums[0], nums[1])))
    if args.amplify:
        fa, va = _pair(args.amplify, "--amplify")
        out.append(shapers.TargetMode(fa, args.zeta, "amplify", va))
    for s in args.suppress:
        fs, vj = _pair(s, "--suppress")
        out.append(shapers.TargetMode(fs, args.zeta, "suppress", vj))
    return out


def design(args: argparse.Namespace) -> tuple[ImpulseSequence, dict, list[TargetMode]]:
    """Build the shaper the arguments describe: (sequence, extra JSON fields, modes)."""
    if args.spec:
        seq = read_spec(args.spec)
        return seq, {"spec": args.spec}, [shapers.TargetMode(f, args.zeta) for f in args.freq]
    if not args.type:
        raise ValueError("give a shaper TYPE or --spec")
    if args.type == "trapezoid":
        if args.distance is None:
            raise ValueError("trapezoid needs --distance M")
        seq = shapers.trapezoid_shaper(args.distance, args.accel, args.vmax)
        return seq, {"half_bcb": shapers.half_bcb_shaper(float(seq.times[1])).to_dict()}, []
    st = SHAPER_TYPES[args.type]
    modes = targets(args)
    if not modes:
        raise ValueError(f"{args.type} needs modes: --freq HZ (or --range / --amplify)")
    params = {p.name: getattr(args, p.name) for p in st.params}
    seq = st.design(modes, params)
    extra: dict = {"params": st.checked_params(params)}
    if all(m.bound is None for m in modes):  # per-mode bounds have no spec form
        extra["spec"] = shapers.to_spec(st.name, modes, params)
    return seq, extra, modes


def run(args: argparse.Namespace) -> int:
    if args.type == "recommend":
        return recommend_cli.run(args)
    seq, extra, modes = design(args)
    out = {"type": args.type or "spec", **seq.to_dict(), "n_impulses": seq.n, **extra}
    marks = [m.frequency_hz for m in modes]
    if modes:
        v = [shapers.residual_vibration(seq, m.frequency_hz, m.damping_ratio) for m in modes]
        out["design_frequencies_hz"] = marks
        out["residual_at_design"] = [float(x) for x in v]
        if seq.gain != 0:
            lo, hi, width = shapers.insensitivity(seq, marks[0], modes[0].damping_ratio, 0.05)
            out["insensitivity_5pct"] = {"f_low": lo, "f_high": hi, "relative_width": width}
            out["duration_periods"] = seq.duration * min(marks)
    if args.plot:
        from app.figures.hooks import sensitivity_png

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
