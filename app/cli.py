"""The `dualhoist` command: one entry point, one subcommand per use."""

from __future__ import annotations

import sys

from . import shaper_cli
from .errors import OneLineParser, fail


def build_parser() -> OneLineParser:
    p = OneLineParser(
        prog="dualhoist",
        description="Simulated dual-hoist bridge crane: input shapers, plant, live app.",
    )
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineParser)
    shaper_cli.add_parser(sub)
    from . import identify_cli, plant_cli, report_cli, serve_cli, study_cli

    plant_cli.add_parsers(sub)
    serve_cli.add_parser(sub)
    study_cli.add_parser(sub)
    identify_cli.add_parser(sub)
    report_cli.add_parser(sub)
    return p


def main(argv: list[str] | None = None) -> int:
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
