"""Schemathesis against the real `dualhoist serve`: a few generated requests per
operation, valid and invalid (NaN, huge integers, odd strings, wrong types), and
zero server errors. `make bench` runs the long version (tests/bench/test_bench_rest.py).
"""

from __future__ import annotations

import pytest
from fuzzing import server_errors
from serving import start_serve, stop_serve

EXAMPLES = 30  # per operation and mode: ~1500 requests in ~20 s; fewer missed huge ids


@pytest.fixture(scope="module")
def fuzz_server(tmp_path_factory):
    proc, urls = start_serve(tmp_path_factory.mktemp("fuzz"))
    yield urls
    stop_serve(proc)


def test_no_generated_request_makes_a_server_error(fuzz_server):
    errors, sent = server_errors(fuzz_server["api"], EXAMPLES)
    assert sent >= 1000  # every operation was reached, many times
    assert errors == [], "\n".join(errors[:10])
