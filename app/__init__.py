"""Composes plant and shapers: live runtime, web, CLI."""

__version__ = "0.1.0"
