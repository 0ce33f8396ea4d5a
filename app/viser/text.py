"""Text for the panels: how numbers and specs read on screen."""

from __future__ import annotations

import re

_NUMBER = re.compile(r"\d+\.\d{5,}")


def short_spec(spec: str) -> str:
    """A spec for reading: numbers to 4 decimals (the stored spec keeps every digit)."""
    return _NUMBER.sub(lambda m: f"{float(m.group()):.4f}", spec)
