"""`dualhoist virtual-plc`: the simulated crane behind a crane PLC's OPC UA interface."""

from __future__ import annotations

import argparse

EPILOG = """The PLC serves opc.tcp://HOST:PORT/dualhoist/ with, per axis (Bridge, Trolley1,
Trolley2, Hoist1, Hoist2), a writable SpeedSetpoint (m/s) and ActualPosition/ActualSpeed;
Load.Phi1 ... Load.Psi (rad) and Load.CableLengths; Watchdog.Counter, which a client must
change at least every --watchdog-s, or every axis stops at full deceleration and the PLC
latches (Watchdog.Tripped, PLC.Status "watchdog") until the PLC.Reset method.

Example: dualhoist virtual-plc --port 4841 --preset study-measured"""


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "virtual-plc",
        help="the simulated crane behind a crane PLC's OPC UA interface",
        description="Run the simulated crane as a virtual PLC: speed setpoints in, measured "
        "positions, speeds, hook angles and cable lengths out, with a communication watchdog.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--host", default="127.0.0.1", help="interface to bind (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=4841, help="OPC UA port (default 4841)")
    p.add_argument("--preset", default="nominal", metavar="NAME",
                   help="nominal, study, study-measured or a saved preset")  # fmt: skip
    p.add_argument("--watchdog-s", type=float, default=None, metavar="S",
                   help="the watchdog time (default 1 s; 0.05-10)")  # fmt: skip
    p.add_argument("--noise-deg", type=float, default=0.0, metavar="DEG",
                   help="noise on the measured angles, deg (default 0: exact)")  # fmt: skip
    p.add_argument("--seed", type=int, default=None, help="the noise's seed")
    p.add_argument("--playout-ms", type=float, default=0.0, metavar="MS",
                   help="apply each speed setpoint at its writer's source timestamp plus "
                   "this delay (0-200; default 0: on arrival). A delay longer than the "
                   "link's jitter reproduces a shaped profile exactly, for that much more "
                   "latency; it needs the writer's clock to be ours (one host, or "
                   "PTP/NTP-synced)")  # fmt: skip
    p.add_argument("--opcua-user", default=None, metavar="NAME",
                   help="require this user (password in $DUALHOIST_OPCUA_PASSWORD); "
                   "needed off loopback")  # fmt: skip
    p.add_argument("--opcua-cert", default=None, metavar="FILE",
                   help="server certificate: encrypt with Basic256Sha256")  # fmt: skip
    p.add_argument("--opcua-key", default=None, metavar="FILE", help="its private key")
    p.add_argument("--print-map", action="store_true",
                   help="print the node mapping `serve --plant-map` reads for this PLC "
                   "(a template for a real PLC's names) and exit")  # fmt: skip
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import threading

    from app.opcua.security import credentials_for
    from app.opcua.virtual_plc import WATCHDOG_S, VirtualPlc
    from plant import preset

    if args.print_map:
        from app.opcua.mapping import map_json, virtual_plc_map

        print(map_json(virtual_plc_map()))
        return 0
    if not 0 < args.port <= 65535:
        raise ValueError("--port must be 1-65535")
    creds = credentials_for(args.host, args.opcua_user, args.opcua_cert, args.opcua_key)
    watchdog = WATCHDOG_S if args.watchdog_s is None else args.watchdog_s
    plc = VirtualPlc(preset(args.preset), args.host, args.port, creds, watchdog_s=watchdog,
                     noise_deg=args.noise_deg, seed=args.seed,
                     playout_s=args.playout_ms / 1000.0)  # fmt: skip
    plc.start()
    playout = f", playout {args.playout_ms:g} ms" if args.playout_ms else ""
    print(f"dualhoist virtual PLC: {plc.url} (watchdog {plc.watchdog_s:g} s{playout})",
          flush=True)  # fmt: skip
    try:
        threading.Event().wait()  # until Ctrl-C or a signal
    finally:
        plc.stop()
    return 0
