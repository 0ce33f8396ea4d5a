"""`dualhoist shaper export`: a shaper digitized to a controller's cycle, as code."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from app.cli.errors import OneLineParser

EPILOG = """examples:
  dualhoist shaper export zv:0.43 --cycle-ms 10 --format st --out FB_Trolley.st
  dualhoist shaper export 'zv:0.39*zv:0.4774' --cycle-ms 4 --format c --out bridge_shaper
      (writes bridge_shaper.h and bridge_shaper.c)
  dualhoist shaper export 'si:0.37-0.41@0.065,0.45-0.50@0.03:vtol=0.05' --cycle-ms 20 \\
      --format json

A controller runs its shaper every cycle, so each impulse moves onto the samples:
--method split (default) puts an impulse between two samples on both, weighted so the
residual vibration vector at the design mode is kept (Murphy and Watanabe 1992; each
factor of a convolved spec at its own mode), then scales to unit gain; --method round
moves it to the nearest sample. Every output names the design, the cycle and the
residual left at each design mode. The shaped output is y[n] = sum_j w_j u[n - d_j]
of the commanded velocity u."""


def parser() -> OneLineParser:
    p = OneLineParser(prog="dualhoist shaper export", epilog=EPILOG,
                      description="Digitize a shaper to a cycle and write it as C, IEC 61131-3"
                      " Structured Text, JSON or CSV.",
                      formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    p.add_argument("spec", help="the shaper spec, e.g. zv:0.43 or 'zv:0.39*zv:0.48'")
    p.add_argument("--cycle-ms", type=float, required=True, metavar="T",
                   help="the controller's cycle, ms (0.1-100)")  # fmt: skip
    p.add_argument("--format", choices=("st", "c", "json", "csv"), default="json")
    p.add_argument("--method", choices=("split", "round"), default="split")
    p.add_argument("--name", help="function block (st) or prefix (c) name")
    p.add_argument("--out", metavar="FILE", help="write here (c: FILE.h and FILE.c)")
    return p


def main(argv: list[str]) -> int:
    from shapers.digital import digitize
    from shapers.export import export_files

    args = parser().parse_args(argv)
    d = digitize(args.spec, args.cycle_ms / 1e3, args.method)
    out = Path(args.out) if args.out else None
    default = {"st": "FB_DualhoistShaper", "c": out.name if out else "dh_shaper"}
    files = export_files(d, args.format, args.name or default.get(args.format, "dh_shaper"))
    if out is None:
        sys.stdout.write("\n".join(files.values()))
        return 0
    if args.format != "c":
        _write(out, next(iter(files.values())))
        return 0
    (h_name, header), (_, source) = files.items()  # FILE.h and FILE.c beside each other
    _write(out.with_name(out.name + ".h"), header)
    _write(out.with_name(out.name + ".c"), source.replace(f'"{h_name}"', f'"{out.name}.h"'))
    return 0


def _write(path: Path, text: str) -> None:
    try:
        path.write_text(text)
    except OSError as exc:
        raise ValueError(f"--out {path}: {exc.strerror or exc}") from None
    print(f"wrote {path}", file=sys.stderr)
