"""Request bodies parse strictly: an unknown field is a 422 naming it, and nothing is
coerced that would surprise a user (`true` is no number of seconds, "yes" no boolean,
"1" no number). Tuples still come from JSON lists (they are marked lax field by field)."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict


class StrictBody(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
