"""`dualhoist identify`: Input-Shaped System Identification on the simulated crane."""

from __future__ import annotations

import argparse
import json
import time

EPILOG = """examples:
  dualhoist identify --json
  dualhoist identify --axis bridge --noise-snr 20 --dropouts 15 --seed 3
  dualhoist identify --estimator fft --set payload_mass=70
  dualhoist identify --move 2 --amplitudes
The crane's own drives excite it (a 1/2 BCB, or a full move with --move), the camera
measures the hook angles, and found modes are shaped away on the next run until nothing
new appears. Offline the runway has no end: a 60 s coast at 0.33 m/s is 20 m of travel,
twice the workspace; --move keeps the crane inside it, as the live Identify tab must."""


def add_parser(sub: argparse._SubParsersAction) -> None:
    from app.cli.crane import config_args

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
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from app.cli.crane import config_from_args
    from app.jsonsafe import json_safe
    from app.sysid.camera import Camera
    from app.sysid.procedure import identify_frequencies
    from plant import modes

    if args.noise_snr is not None and args.noise_peak is not None:
        raise ValueError("give --noise-snr or --noise-peak, not both")
    if args.dropouts < 0 or args.record <= 5:
        raise ValueError("--dropouts must be >= 0 and --record > 5 s")
    if args.move is not None and not 0.05 <= args.move <= 20:
        raise ValueError("--move must be within 0.05-20 m")
    cfg = config_from_args(args)
    cam = Camera(
        snr_db=args.noise_snr,
        noise_peak_deg=args.noise_peak,
        dropouts=args.dropouts,
        seed=args.seed,
    )
    t0 = time.perf_counter()
    ident = identify_frequencies(cfg, args.axis, cam, args.estimator, args.record, move_m=args.move)
    if args.amplitudes:
        from app.sysid.procedure import identify_amplitudes

        for m, a in zip(ident.modes, identify_amplitudes(cfg, ident, cam, args.record)):
            m["per_impulse_deg"] = a["per_impulse_deg"]
            m["total_shaper_factor"] = a["total_shaper_factor"]
    out = ident.to_dict()
    out["elapsed_s"] = time.perf_counter() - t0
    out["modal_analysis_hz"] = [m.frequency_hz for m in modes(cfg)]
    if args.json:
        print(json.dumps(json_safe(out), indent=2))
        return 0
    print(
        f"{len(ident.modes)} modes found on the {args.axis} axis in {len(ident.iterations)} runs"
        f" ({out['elapsed_s']:.1f} s):"
    )
    for m in ident.modes:
        z = m["damping_ratio"]
        z = 0.0 if z is not None and abs(z) < 5e-5 else z  # no "-0.0000" for an undamped crane
        print(
            f"  {m['frequency_hz']:.4f} Hz  zeta {'-' if z is None else f'{z:.4f}'}"
            f"  amplitude {m['amplitude_deg'][0]:.3f} / {m['amplitude_deg'][1]:.3f} deg"
            f"  shape 1 : {m['shape'][1]:+.3f}"
        )
        if "per_impulse_deg" in m:
            pi = m["per_impulse_deg"]
            print(f"      per unit impulse {pi[0]:.3f} / {pi[1]:.3f} deg"
                  f" (total shaper factor {m['total_shaper_factor']:.3f})")  # fmt: skip
    print("  modal analysis: " + ", ".join(f"{f:.4f}" for f in out["modal_analysis_hz"]) + " Hz")
    return 0
