"""`dualhoist study run|calibrate|export|replay`: operator studies from the command line."""

from __future__ import annotations

import argparse
import json
import sys
import time

from app.study.export import write_csv

EPILOG = """examples:
  dualhoist study run --protocol cbo --bot --participants 2 --seed 1 --json
  dualhoist study run --protocol mbo --bot --participants 4
  dualhoist study run --protocol my_protocol.json --bot
  dualhoist study export --trials trials.csv --events events.csv
  dualhoist study replay 12 --out trial-12.viser
Trials, their event logs and motion records are stored in DATA_DIR/dualhoist.sqlite3
as each one ends."""


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "study",
        help="operator studies on the obstacle course",
        description="Run study protocols headless with the operator bot, "
        "and export what is stored.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ss = p.add_subparsers(dest="study_command", metavar="ACTION", required=True)
    r = ss.add_parser(
        "run",
        help="run a protocol",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    r.add_argument("--protocol", required=True, help="mbo, cbo, pmbt, or a protocol JSON file")
    r.add_argument("--bot", action="store_true", help="the operator bot drives (required headless)")
    r.add_argument("--participants", type=int, default=2, help="how many (default 2)")
    r.add_argument("--seed", type=int, default=0, help="orders and distances follow this seed")
    r.add_argument(
        "--sway", type=float, help="bot: median perception threshold on sway, deg"
        " (default: the calibrated population's)",
    )  # fmt: skip
    r.add_argument("--reaction", type=float, help="bot: median reaction time, s (default: fit)")
    r.add_argument("--crane", metavar="PRESET", help="the crane the trials run on (default: the"
                   " protocol's, study-measured: the thesis' crane as measured; `study` is the"
                   " Table 4.1 model)")  # fmt: skip
    r.add_argument("--practice-s", type=float, metavar="S", help="practice per setting, s"
                   " (default: the protocol's, 120 s as the thesis gave; 0: none)")  # fmt: skip
    r.add_argument("--course", metavar="FILE", help="course JSON (default: the thesis-like one)")
    r.add_argument("--data-dir", default="data", help="where the SQLite file lives")
    r.add_argument("--plot", metavar="FILE.png", help="box plots and time vs distance as PNG")
    r.add_argument("--json", action="store_true", help="print the statistics as JSON")
    r.set_defaults(func=run)
    k = ss.add_parser(
        "calibrate",
        help="fit the operator population to the thesis' human figures",
        description=(
            "Search the virtual participants' median reaction time, sway threshold, patience"
            " with sway, misjudgment of a swinging load, the share of the shaper's lag they"
            " allow for and the share who drive both legs at once, so the bot's CBO times"
            " (35 s unshaped, 18 s shaped), MBO cut (47 %), the spread of both (the ANOVAs'"
            " eta^2) and their fewer pushes shaped match the thesis' operators, in studies"
            " of the thesis' size; store the fit with its provenance in"
            " app/study/operators.json (the bot uses it from then on). 13-25 points, 15-25"
            " minutes on two cores."
        ),  # fmt: skip
    )
    k.add_argument("--seed", type=int, default=0, help="the virtual participants (default 0)")
    k.add_argument(
        "--cbo-participants",
        type=int,
        default=15,
        metavar="N",
        help="virtual participants in each CBO study (default 15, the thesis')",
    )
    k.add_argument(
        "--mbo-participants",
        type=int,
        default=7,
        metavar="N",
        help="virtual participants in each MBO study (default 7, the thesis')",
    )
    k.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    k.add_argument("--dry-run", action="store_true", help="print the fit, store nothing")
    k.add_argument(
        "--show",
        action="store_true",
        help="print the stored fit and the command that made it; search nothing",
    )
    k.add_argument("--json", action="store_true", help="print the fit as JSON")
    k.set_defaults(func=calibrate)
    e = ss.add_parser("export", help="write stored trials and events as CSV")
    e.add_argument("--trials", metavar="FILE", help="trials CSV")
    e.add_argument("--events", metavar="FILE", help="events CSV")
    e.add_argument("--study", type=int, help="only this study id")
    e.add_argument("--data-dir", default="data")
    e.set_defaults(func=export)
    v = ss.add_parser(
        "replay",
        help="write a trial's motion as a .viser recording",
        description="Write a stored trial's motion record as a standalone .viser "
        "recording that viser's own client plays back, offline: copy the client once "
        "(viser-build-client --out-dir client --no-cached), put the file beside it, serve "
        "the folder "
        "(python -m http.server) and open client/?playbackPath=/trial-ID.viser. "
        "GET /api/trials/ID/record gives the same record as CSV or Parquet.",
    )
    v.add_argument("trial", type=int, metavar="ID", help="the trial's id (dualhoist study export)")
    v.add_argument("--out", metavar="FILE.viser", help="default: trial-ID.viser")
    v.add_argument("--data-dir", default="data", help="where the SQLite file lives")
    v.set_defaults(func=replay)


def _bar(done: int, total: int, t0: float, last: dict, unit: str = "trials") -> None:
    w = 30
    k = int(w * done / total)
    status = last.get("status", "")
    ct = last.get("completion_time_s")
    info = f"{status} {ct:.1f} s" if ct is not None else status
    sys.stderr.write(
        f"\r[{'#' * k}{'.' * (w - k)}] {done}/{total} {unit}  "
        f"{time.perf_counter() - t0:5.1f} s  last: {info:<16}"
    )
    if done == total:
        sys.stderr.write("\n")
    sys.stderr.flush()


def run(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from app.infra.storage import Store
    from app.study.bot import Population
    from app.study.protocols import load_protocol, with_settings
    from app.study.runner import run_study

    if not args.bot:
        raise ValueError("headless studies need --bot (people run studies in the viser panel)")
    if args.participants < 1 or args.participants > 200:
        raise ValueError("--participants must be 1-200")
    protocol = with_settings(load_protocol(args.protocol, args.seed), args.crane, args.practice_s)
    store = Store(args.data_dir)
    _say_aborted(store)
    t0 = time.perf_counter()
    population = Population.calibrated()
    try:
        if args.sway is not None:
            population = replace(population, sway_deg=args.sway)
        if args.reaction is not None:
            population = replace(population, reaction_s=args.reaction)
    except ValueError as exc:
        raise ValueError(f"--sway / --reaction: {exc}") from None
    from app.study.course import Course

    try:
        course = Course.load(args.course) if args.course else Course()
    except (OSError, ValueError, TypeError) as exc:
        raise ValueError(f"--course: {exc}") from None
    stats = run_study(
        protocol,
        args.participants,
        args.seed,
        store,
        course=course,
        population=population,
        progress=lambda d, n, r: _bar(d, n, t0, r),
    )
    stats["elapsed_s"] = time.perf_counter() - t0
    if args.plot:
        from app.figures.study import study_png

        study_png(args.plot, store.trials(stats["study_id"]))
        stats["plot"] = args.plot
    if args.json:
        from app.infra.jsonsafe import json_safe

        print(json.dumps(json_safe(stats), indent=2))
        return 0
    c = stats["conditions"]
    print(
        f"study {stats['study_id']} ({stats['protocol']}): "
        f"{stats['completed']}/{stats['recorded']} trials done"
        f" (and {stats['practice_trials']} practice trials before them)"
    )
    for cond in ("unshaped", "shaped"):
        ct, bp, co = c[cond]["completion_time_s"], c[cond]["button_pushes"], c[cond]["collisions"]
        if ct["n"]:
            print(
                f"  {cond:9s} time {ct['mean']:6.1f} +/- {ct['sd']:5.1f} s"
                f"   pushes {bp['mean']:4.1f}"
                f"   collisions {co['mean']:4.2f}   (n={ct['n']})"
            )
    for key, what in (("anova", "completion time"), ("anova_button_pushes", "button pushes")):
        a = stats[key]
        if a["F"] is not None:
            print(f"  one-way ANOVA on {what}: F({a['df'][0]},{a['df'][1]}) = {a['F']:.1f},"
                  f" p = {a['p']:.2g}")  # fmt: skip
        else:
            print(f"  one-way ANOVA on {what}: undefined ({a['undefined']})")
    mm = stats["mixed_model"]
    if mm["effect"] is not None:
        p = "" if mm["p"] is None else f", p = {mm['p']:.2g}"
        note = f"; {mm['note']}" if mm.get("note") else ""
        print(f"  mixed model (participant random): shaping {mm['effect']:+.1f}"
              f" +/- {mm['se']:.1f} s{p}{note}")  # fmt: skip
    else:
        print(f"  mixed model: undefined ({mm['undefined']})")
    if "completion_time_reduction" in stats:
        print(f"  shaping cut completion time by {100 * stats['completion_time_reduction']:.0f} %")
    return 0


def calibrate(args: argparse.Namespace) -> int:
    from app.study.calibrate import SEARCHED, STEPS, SWEEPS, calibrate, save

    if args.show:
        from app.study.bot import FIT_FILE

        fit = json.loads(FIT_FILE.read_text())
        print(json.dumps(fit, indent=2) if args.json else _fit_lines(fit))
        if not args.json:
            print(f"  from `{fit['provenance']['command']}`, stored in app/study/operators.json")
        return 0
    counts = {"cbo": args.cbo_participants, "mbo": args.mbo_participants}
    if not all(1 <= n <= 50 for n in counts.values()) or not 1 <= args.workers <= 32:
        raise ValueError("--cbo-participants and --mbo-participants must be 1-50, --workers 1-32")
    t0 = time.perf_counter()
    planned = 1 + SWEEPS * len(SEARCHED) * len(STEPS)  # at most

    def bar(done: int, res: dict) -> None:
        _bar(min(done, planned), planned, t0, {"status": f"J {res['objective']:.3f}"}, "points")

    fit = calibrate(args.seed, counts, args.workers, progress=bar)
    if not args.dry_run:
        save(fit)
    if args.json:
        print(json.dumps(fit, indent=2))
        return 0
    print(_fit_lines(fit))
    print("  stored in app/study/operators.json" if not args.dry_run else "  (dry run)")
    return 0


def _fit_lines(fit: dict) -> str:
    p, a = fit["population"], fit["achieved"]
    return (
        f"fit: median reaction {p['reaction_s']:g} s, median sway threshold"
        f" {p['sway_deg']:g} deg, median patience {p['patience_s']:g} s, judgment sd"
        f" {p['judge_sd']:g} of the swing, lag known {p['lag_known']:g}, both legs at once"
        f" {p['together_p']:g} (J = {fit['objective']:.4f}, {len(fit['tried'])} points)\n"
        f"  CBO {a['cbo_unshaped_s']:.1f} s -> {a['cbo_shaped_s']:.1f} s (thesis 35 -> 18 s),"
        f" eta^2 {a['cbo_eta2']:.2f} (thesis 0.59); MBO cut {100 * a['mbo_cut']:.0f} %"
        f" (thesis 47 %), eta^2 {a['mbo_eta2']:.2f} (thesis 0.34); pushes shaped /"
        f" unshaped CBO {a['cbo_push_ratio']:.2f}, MBO {a['mbo_push_ratio']:.2f}"
    )  # fmt: skip


def export(args: argparse.Namespace) -> int:
    from app.infra.storage import Store

    store = Store(args.data_dir)
    _say_aborted(store)
    if not args.trials and not args.events:
        raise ValueError("give --trials FILE and/or --events FILE")
    if args.trials:
        rows = store.trials(args.study)
        write_csv(args.trials, rows)
        print(f"{len(rows)} trials -> {args.trials}")
    if args.events:
        ids = {t["id"] for t in store.trials(args.study)}
        rows = [e for e in store.events() if args.study is None or e["trial_id"] in ids]
        write_csv(args.events, rows)
        print(f"{len(rows)} events -> {args.events}")
    return 0


def replay(args: argparse.Namespace) -> int:
    from pathlib import Path

    from app.infra.storage import Store
    from app.live.record import RCOL, unpack
    from app.viser.replay_file import viser_recording
    from plant import CraneConfig

    if not Path(args.data_dir, "dualhoist.sqlite3").exists():
        raise ValueError(f"--data-dir: no dualhoist.sqlite3 in {args.data_dir}")
    store = Store(args.data_dir)
    row = next((t for t in store.trials() if t["id"] == args.trial), None)
    stored = None if row is None else store.record(args.trial)
    if stored is None:
        raise ValueError(f"ID: no trial {args.trial} with a motion record in {args.data_dir}")
    rows = unpack(stored[2])
    if rows.shape[0] == 0:
        raise ValueError(f"ID: trial {args.trial}'s record is empty (the crane never moved)")
    cfg = CraneConfig.from_dict(row["details"]["config"])
    out = Path(args.out or f"trial-{args.trial}.viser")
    out.write_bytes(viser_recording(rows, cfg))
    span = rows[-1, RCOL["t"]] - rows[0, RCOL["t"]]
    print(f"trial {args.trial}: {rows.shape[0]} samples, {span:.1f} s -> {out}")
    return 0


def _say_aborted(store) -> None:
    if store.aborted_at_open:
        print(f"dualhoist: marked {store.aborted_at_open} trial(s) left running by a stopped"
              " process as aborted", file=sys.stderr)  # fmt: skip
