"""Modes across the layers: one protocol and explicit adapters.

A mode is `frequency_hz` (natural, Hz) and `damping_ratio` wherever it lives: the
plant's modal analysis (plant.Mode, with its shape), an identified mode
(app.sysid: `ModeEstimate`, `FittedMode`, with an amplitude, damping possibly unknown),
a design target (shapers.TargetMode, with a role or a band) and a REST body
(`app.design.mode_body`, apart so that identify need not import pydantic). plant and
shapers never import each other, so the conversions live here, once.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Protocol

from shapers import TargetMode


class HasMode(Protocol):
    """Anything that names a mode: plant.Mode, an identified mode, a ModeBody."""

    @property
    def frequency_hz(self) -> float: ...

    @property
    def damping_ratio(self) -> float | None: ...


class IdentifiedMode(HasMode, Protocol):
    """A mode measured on a record (app.sysid): its amplitude per unit command, and
    its damping when the estimator gives one (None otherwise)."""

    @property
    def amplitude(self) -> float: ...


def design_target(m: HasMode, role: str = "suppress", digits: int | None = None) -> TargetMode:
    """The mode as a design target (unknown damping designs undamped); `digits` rounds
    the damping ratio (a spec string carries it)."""
    z = max(float(m.damping_ratio or 0.0), 0.0)
    return TargetMode(float(m.frequency_hz), z if digits is None else round(z, digits), role)


def design_targets(ms: Iterable[HasMode]) -> list[TargetMode]:
    """Every mode as a suppress target, in the order given."""
    return [design_target(m) for m in ms]
