"""One exit path for bad input on the command line: one line on stderr, exit 2."""

from __future__ import annotations

import argparse
import sys


class UsageError(Exception):
    """Bad input from the user, reported as one line."""


class OneLineParser(argparse.ArgumentParser):
    """argparse that reports a bad command line in one line (and exit code 2)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        sys.stderr.write(f"{self.prog}: error: {message} (see --help)\n")
        raise SystemExit(2)


def fail(message: str) -> None:
    """Print one line to stderr and exit with code 2."""
    sys.stderr.write(f"dualhoist: error: {' '.join(str(message).split())}\n")
    raise SystemExit(2)
