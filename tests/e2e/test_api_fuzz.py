"""Schemathesis against the real `dualhoist serve`: a few generated requests per
operation, valid and invalid (NaN, huge integers, odd strings, wrong types), and
zero server errors. `make bench` runs the long version (tests/bench/test_bench_fuzz.py).
"""

from __future__ import annotations

import contextlib

import pytest
import schemathesis
from conftest import start_serve, stop_serve
from hypothesis import HealthCheck, given, settings
from hypothesis.errors import Unsatisfiable

EXAMPLES = 30  # per operation and mode: ~1500 requests in ~20 s; fewer missed huge ids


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


@pytest.fixture(scope="module")
def fuzz_server(tmp_path_factory):
    proc, urls = start_serve(tmp_path_factory.mktemp("fuzz"))
    yield urls
    stop_serve(proc)


def test_no_generated_request_makes_a_server_error(fuzz_server):
    errors, sent = server_errors(fuzz_server["api"], EXAMPLES)
    assert sent >= 1000  # every operation was reached, many times
    assert errors == [], "\n".join(errors[:10])
