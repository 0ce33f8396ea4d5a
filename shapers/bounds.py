"""Bounds the shaper table and the designers share, importable without numpy."""

SMA_MAX_IMPULSES = 15  # the SMA search bound: every odd count up to this is tried
