"""CLI for the plant (modes, move): filled in with the plant."""

from __future__ import annotations

import argparse


def add_parsers(sub: argparse._SubParsersAction) -> None:
    return None
