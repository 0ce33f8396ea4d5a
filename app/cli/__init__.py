"""The `dualhoist` command: one entry point, one subcommand per use."""

from __future__ import annotations

import sys

from app.cli import shaper as shaper_cli
from app.cli.errors import OneLineParser, fail


def build_parser() -> OneLineParser:
    p = OneLineParser(
        prog="dualhoist",
        description="Simulated dual-hoist bridge crane: input shapers, plant, live app.",
    )
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineParser)
    shaper_cli.add_parser(sub)
    from app.cli import calibrate as calibrate_cli
    from app.cli import crane as plant_cli
    from app.cli import identify as identify_cli
    from app.cli import report as report_cli
    from app.cli import serve as serve_cli
    from app.cli import study as study_cli
    from app.cli import sweep as sweep_cli
    from app.cli import virtual_plc as plc_cli

    plant_cli.add_parsers(sub)
    calibrate_cli.add_parser(sub)
    serve_cli.add_parser(sub)
    study_cli.add_parser(sub)
    identify_cli.add_parser(sub)
    report_cli.add_parser(sub)
    sweep_cli.add_parser(sub)
    plc_cli.add_parser(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:2] == ["shaper", "export"]:  # a command of its own under `shaper`
        from app.cli import shaper_export

        try:
            return shaper_export.main(argv[2:])
        except ValueError as exc:
            fail(str(exc))
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except ValueError as exc:
        fail(str(exc))
    except KeyboardInterrupt:
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
