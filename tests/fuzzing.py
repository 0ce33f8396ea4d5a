"""Schemathesis over every operation of a running server: the 5xx answers it gets."""

from __future__ import annotations

import contextlib

import schemathesis
from hypothesis import HealthCheck, given, settings
from hypothesis.errors import Unsatisfiable


def server_errors(api: str, examples: int, seed: int = 0) -> tuple[list[str], int]:
    """Run schemathesis over every operation; the 5xx answers and the request count."""
    schema = schemathesis.openapi.from_url(api + "/openapi.json")
    errors: list[str] = []
    sent = [0]
    for result in schema.get_all_operations():
        op = result.ok()
        for mode in schemathesis.GenerationMode:

            @given(case=op.as_strategy(generation_mode=mode))
            @settings(max_examples=examples, deadline=None, database=None, derandomize=True,
                      suppress_health_check=list(HealthCheck))  # fmt: skip
            def one(case) -> None:
                r = case.call(base_url=api, timeout=30)
                sent[0] += 1
                if r.status_code >= 500:
                    errors.append(f"{r.status_code} {case.as_curl_command()} -> {r.text[:200]}")

            with contextlib.suppress(Unsatisfiable):  # no invalid request without inputs
                one()
    return errors, sent[0]
