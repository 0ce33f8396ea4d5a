"""/docs works with no internet: chromium with every request off this machine blocked
renders the Swagger UI and every operation of the OpenAPI document."""

from __future__ import annotations

from urllib.parse import urlparse

import pytest
from conftest import api

pytestmark = pytest.mark.e2e


def test_docs_render_every_operation_with_the_network_blocked(server, browser):
    spec = api(server, "/openapi.json")
    ops = sum(
        1
        for item in spec["paths"].values()
        for method in item
        if method in ("get", "put", "post", "delete", "patch")
    )
    assert ops >= 30
    page = browser.new_page()
    outside = []

    def only_loopback(route) -> None:
        host = urlparse(route.request.url).hostname
        if host in ("127.0.0.1", "localhost"):
            route.continue_()
        else:  # the plant network: nothing beyond this machine answers
            outside.append(route.request.url)
            route.abort()

    page.route("**/*", only_loopback)
    page.goto(server["api"] + "/docs")
    page.wait_for_selector(".opblock", timeout=20_000)
    page.wait_for_function(f"document.querySelectorAll('.opblock').length >= {ops}")
    assert page.locator(".opblock").count() == ops
    assert "dualhoist" in page.locator(".info .title").inner_text()
    assert outside == []  # it never even tried the internet
