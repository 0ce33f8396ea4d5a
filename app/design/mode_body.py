"""A mode at the REST edge: its pydantic body, and any mode (app.design.modes.HasMode)
as one."""

from __future__ import annotations

from pydantic import Field

from app.design.modes import HasMode
from app.infra.strict import StrictBody


class ModeBody(StrictBody):
    """A mode at the REST edge."""

    frequency_hz: float = Field(ge=0.01, le=50)
    damping_ratio: float = Field(0.0, ge=0, lt=1)


def mode_body(m: HasMode) -> ModeBody:
    return ModeBody(frequency_hz=m.frequency_hz, damping_ratio=m.damping_ratio or 0.0)
