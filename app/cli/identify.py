"""`dualhoist identify`: Input-Shaped System Identification, on the simulated crane or on
a lab's own records (--csv)."""

from __future__ import annotations

import argparse
import json
import time

EPILOG = """examples:
  dualhoist identify --json
  dualhoist identify --axis bridge --noise-snr 20 --dropouts 15 --seed 3
  dualhoist identify --estimator fft --set payload_mass=70
  dualhoist identify --noise-peak 4 --dropouts 15      (the thesis' camera faults)
  dualhoist identify --move 2 --amplitudes
  dualhoist identify --confirm 1.1                     (an SMA run for a suspected mode)
  dualhoist identify --csv run1.csv --csv run2.csv     (a real crane's records)
  dualhoist identify --csv run1.csv --columns theta_1,theta_2
The crane's own drives excite it (a 1/2 BCB, or a full move with --move), the camera
measures both hook angles, and found modes are shaped away on the next run until nothing
new appears. A mode is reported only when it stands out of the record's own noise (a
significance test at 0.1 %); a weaker peak becomes a candidate, and an SMA-shaped run
amplifies it to confirm or reject it. Offline the runway has no end: a 60 s coast at
0.33 m/s is 20 m of travel, twice the workspace; --move keeps the crane inside it, as
the live Identify tab must.

--csv reads one file per run, in run order: a header row, a time column t in seconds
(uniform steps), angle columns in degrees (phi_1,phi_2 unless --columns), exact zeros
as dropouts. The answer ends with the next run's shaper (it suppresses every mode found
so far): run it on the crane, record, and add the file."""


def add_parser(sub: argparse._SubParsersAction) -> None:
    from app.cli.crane import config_args
    from app.cli.threads import blas_arg

    p = sub.add_parser(
        "identify",
        help="identify the crane's modes through its own drives",
        description=__doc__,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    config_args(p)
    p.add_argument("--axis", default="bridge", choices=["bridge", "trolley"])
    p.add_argument("--noise-snr", type=float, metavar="DB", help="white noise at this SNR")
    p.add_argument("--noise-peak", type=float, metavar="DEG", help="thesis scaling: noise peak")
    p.add_argument("--dropouts", type=int, default=0, help="camera dropouts per record")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--estimator", default="parametric", choices=["fft", "parametric"])
    p.add_argument("--record", type=float, default=60.0, help="seconds measured per run")
    p.add_argument(
        "--move",
        type=float,
        metavar="M",
        help="reference: a full move of M metres, measured at rest after it (what the live"
        " Identify tab does) instead of the 1/2 BCB measured while coasting",
    )
    p.add_argument(
        "--amplitudes",
        action="store_true",
        help="also identify per-impulse amplitudes with SMA shapers (one run per mode)",
    )
    p.add_argument(
        "--confirm",
        type=float,
        action="append",
        default=[],
        metavar="HZ",
        help="also test this frequency with an SMA run (repeatable)",
    )
    p.add_argument(
        "--csv",
        action="append",
        default=[],
        metavar="FILE",
        help="a recorded run from a real crane (repeatable, in run order)",
    )
    p.add_argument(
        "--columns", metavar="A,B", help="angle columns of the CSV files (default phi_1,phi_2)"
    )
    p.add_argument(
        "--tf-baseline", action="store_true",
        help="also fit a transfer function to the reference move (6 poles, output error, as"
        " MATLAB's tfest: the thesis' baseline) and print its modes beside ISSI's",
    )  # fmt: skip
    blas_arg(p)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from app.cli.threads import blas_limit

    with blas_limit(args.blas_threads):
        out = _from_csv(args) if args.csv else _simulated(args)
    if args.json:
        from app.infra.jsonsafe import json_safe

        print(json.dumps(json_safe(out), indent=2))
        return 0
    _print(out, args)
    return 0


def _simulated(args: argparse.Namespace) -> dict:
    from app.cli.crane import config_from_args
    from app.sysid.camera import Camera
    from app.sysid.procedure import identify_frequencies
    from plant import modes

    if args.tf_baseline and args.axis != "bridge":
        raise ValueError("--tf-baseline fits the bridge's three modes: give --axis bridge")
    if args.columns is not None:
        raise ValueError("--columns names the columns of --csv files; give --csv too")
    if args.noise_snr is not None and args.noise_peak is not None:
        raise ValueError("give --noise-snr or --noise-peak, not both")
    if args.dropouts < 0 or args.record <= 5:
        raise ValueError("--dropouts must be >= 0 and --record > 5 s")
    if args.move is not None and not 0.05 <= args.move <= 20:
        raise ValueError("--move must be within 0.05-20 m")
    _check_confirm(args.confirm)
    cfg = config_from_args(args)
    cam = Camera(
        snr_db=args.noise_snr,
        noise_peak_deg=args.noise_peak,
        dropouts=args.dropouts,
        seed=args.seed,
    )
    t0 = time.perf_counter()
    ident = identify_frequencies(
        cfg, args.axis, cam, args.estimator, args.record, move_m=args.move,
        confirm=tuple(args.confirm),
    )  # fmt: skip
    if args.amplitudes:
        from app.sysid.procedure import identify_amplitudes

        for m, a in zip(ident.modes, identify_amplitudes(cfg, ident, cam, args.record)):
            m["per_impulse_deg"] = a["per_impulse_deg"]
            m["total_shaper_factor"] = a["total_shaper_factor"]
    out = ident.to_dict()
    out["columns"] = ["phi_1", "phi_2"] if args.axis == "bridge" else ["theta_1", "theta_2"]
    out["elapsed_s"] = time.perf_counter() - t0
    out["modal_analysis_hz"] = [m.frequency_hz for m in modes(cfg)]
    if args.tf_baseline:
        from app.sysid.tf_fit import tf_baseline

        out["tf_baseline"] = tf_baseline(cfg, cam, args.record)
    return out


def _check_confirm(freqs: list[float]) -> None:
    if len(freqs) > 4 or not all(0.05 <= f <= 3.0 for f in freqs):
        raise ValueError("--confirm: at most 4 frequencies, each within 0.05-3 Hz")


def _from_csv(args: argparse.Namespace) -> dict:
    from app.sysid.records import identify_records, parse_columns

    simulated = {"--noise-snr": args.noise_snr, "--noise-peak": args.noise_peak,
                 "--move": args.move, "--set": getattr(args, "set", None) or None,
                 "--tf-baseline": args.tf_baseline or None}  # fmt: skip
    given = [k for k, v in simulated.items() if v is not None]
    if given or args.dropouts or args.amplitudes:
        given += ["--dropouts"] * bool(args.dropouts) + ["--amplitudes"] * args.amplitudes
        raise ValueError(f"{', '.join(given)}: for the simulated crane, not for --csv records")
    _check_confirm(args.confirm)
    columns = parse_columns(args.columns)
    texts = []
    for path in args.csv:
        try:
            with open(path, encoding="utf-8-sig") as f:
                texts.append(f.read())
        except (OSError, UnicodeDecodeError) as exc:
            raise ValueError(f"{path}: cannot read it ({exc.__class__.__name__}: {exc})") from None
    t0 = time.perf_counter()
    out = identify_records(texts, list(args.csv), columns, args.estimator, tuple(args.confirm))
    out["elapsed_s"] = time.perf_counter() - t0
    return out


def _print(out: dict, args: argparse.Namespace) -> None:
    cols = out["columns"]
    where = (
        f"in {len(out['records'])} record{'s' * (len(out['records']) > 1)} ({', '.join(cols)})"
        if "records" in out
        else f"on the {args.axis} axis in {len(out['iterations'])} runs"
    )
    print(f"{len(out['modes'])} modes found {where} ({out['elapsed_s']:.1f} s):")
    for m in out["modes"]:
        z = m["damping_ratio"]
        z = 0.0 if z is not None and abs(z) < 5e-5 else z  # no "-0.0000" for an undamped crane
        sd = m.get("frequency_sd_hz")
        amp = " / ".join(f"{a:.3f}" for a in m["amplitude_deg"])
        shape = " : ".join(f"{x:+.3f}" for x in m["shape"][1:])
        print(
            f"  {m['frequency_hz']:.4f} Hz" + (f" +/- {sd:.2g}" if sd else "")
            + f"  zeta {'-' if z is None else f'{z:.4f}'}"
            f"  amplitude {amp} deg  shape 1 : {shape}"
        )  # fmt: skip
        if "per_impulse_deg" in m:
            pi = m["per_impulse_deg"]
            print(f"      per unit impulse {pi[0]:.3f} / {pi[1]:.3f} deg"
                  f" (total shaper factor {m['total_shaper_factor']:.3f})")  # fmt: skip
    for it in out["iterations"]:
        for c in it["confirmed"]:
            print(f"  run {it['iteration']} (SMA) confirmed {c['frequency_hz']:.4f} Hz"
                  f" (p = {c['p']:.1g})")  # fmt: skip
        for c in it["rejected"]:
            print(f"  run {it['iteration']} (SMA) rejected the candidate at "
                  f"{c['candidate_hz']:.4f} Hz (p = {c['p']:.2g})")  # fmt: skip
    if "modal_analysis_hz" in out:
        print(
            "  modal analysis: " + ", ".join(f"{f:.4f}" for f in out["modal_analysis_hz"]) + " Hz"
        )
    if "tf_baseline" in out:
        fit = ", ".join(f"{m['frequency_hz']:.4f}" for m in out["tf_baseline"]) or "none"
        print(f"  transfer-function fit (6 poles, output error, as tfest): {fit} Hz")
    print(f"next run's shaper (suppresses the modes found): {out['next_shaper']}")
    if out.get("stopped"):
        print(f"the search {out['stopped']}")
    if out.get("confirm_shaper"):
        f = ", ".join(f"{x:.4f}" for x in out["candidates_hz"])
        print(f"candidate {f} Hz still open; to settle it run: {out['confirm_shaper']}")
