"""A real `dualhoist serve` (subprocess, free ports) and Debian's chromium via Playwright."""

from __future__ import annotations

import json
import os
import shutil
import urllib.error
import urllib.request
from pathlib import Path

import pytest
from serving import start_serve, stop_serve

ARTIFACTS = Path(__file__).resolve().parents[2] / "test-artifacts"


def pytest_collection_modifyitems(config, items) -> None:
    """The browser tests share one server and one chromium: under xdist they run in one
    worker, in order (`--dist loadgroup`). DUALHOIST_E2E_ORDER=reversed (CI) runs them
    last-first: none may lean on what an earlier one left behind."""
    e2e = [i for i in items if "tests/e2e/" in i.nodeid]
    for item in items:
        # the report's tests and report.html in chromium read one `report --quick`
        # (tests/conftest.py): one worker for them, the shared server's tests in another
        if "test_report" in item.nodeid:
            item.add_marker(pytest.mark.xdist_group("report"))
        elif "test_safety" in item.nodeid or "test_api_fuzz" in item.nodeid:
            # their own servers (or a second copy of the shared one): free to run beside
            # the browser tests, each module in order in one worker
            item.add_marker(pytest.mark.xdist_group(item.nodeid.split("::")[0]))
        elif item in e2e:
            item.add_marker(pytest.mark.xdist_group("e2e"))
    if os.environ.get("DUALHOIST_E2E_ORDER") != "reversed":
        return
    rest = [i for i in items if "tests/e2e/" not in i.nodeid]
    items[:] = rest + e2e[::-1]


def _chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.fixture(scope="session")
def chromium_path() -> str:
    path = _chromium()
    if path is None:
        if os.environ.get("CI"):
            pytest.fail("chromium is not installed (.ci/run installs it)")
        pytest.skip("chromium not installed (apt-get install chromium); required in CI")
    return path


@pytest.fixture(scope="session")
def server(tmp_path_factory):
    proc, urls = start_serve(tmp_path_factory.mktemp("data"))
    yield urls
    stop_serve(proc)


# a viser page is built in software WebGL: 3-12 s on an idle two-core host, and past
# 30 s (Playwright's default) while the other xdist worker and three servers share it
PAGE_TIMEOUT_MS = 90_000


def open_viser(browser, url: str, width: int = 1280, height: int = 900):
    """A new page on a viser URL once its panels are built: the Drive tab's pendant, and
    on an experimenter's page the Identify tab, built last. Its actions wait as long."""
    page = browser.new_page(viewport={"width": width, "height": height})
    page.set_default_timeout(PAGE_TIMEOUT_MS)
    page.goto(url)
    page.get_by_role("button", name="Bridge +x").wait_for()
    if not url.rstrip("/").endswith("/participant"):
        page.get_by_role("tab", name="Identify").wait_for()
    return page


def until(pred, timeout: float, what: str, every: float = 0.05):
    """Poll pred() (the server's state, or the page's) until it returns something
    truthy; that value. Fails the test, loudly, at the deadline."""
    import time

    deadline = time.monotonic() + timeout
    while True:
        got = pred()
        if got:
            return got
        if time.monotonic() > deadline:
            pytest.fail(f"timed out after {timeout:g} s waiting for {what}")
        time.sleep(every)


def api(server: dict, path: str, body: dict | None = None, method: str | None = None) -> dict:
    req = urllib.request.Request(
        server["api"] + path,
        data=None if body is None else json.dumps(body).encode(),
        headers={"content-type": "application/json"},
        method=method or ("POST" if body is not None else "GET"),
    )
    # 30 s: the shared server answers in milliseconds, but a machine as loaded as CI's
    # (chromium rendering, the other worker's tests) has been seen to stall it for seconds
    with urllib.request.urlopen(req, timeout=30) as r:
        return json.loads(r.read())


@pytest.fixture
def studying(server):
    """For a browser test that runs a study: the shared server's configuration before
    it; after it, pass or fail, the server as the test found it (a failed assertion
    must not leave the study crane or a session in for the tests after it)."""
    config = api(server, "/api/config")
    yield config
    try:
        api(server, "/api/study/session/end", {})  # its blind ends with it
    except urllib.error.HTTPError as exc:  # 404: it failed before making a session
        assert exc.code == 404, exc
    api(server, "/api/runtime", {"time_scale": 1.0}, method="PUT")
    # the configuration it had (a trial puts the study crane in), hanging at rest
    keep = {k: v for k, v in config.items() if k not in ("start_x", "start_y")}
    api(server, "/api/config", keep, method="PUT")


def _launch(chromium_path: str):
    """Debian's chromium through Playwright: (playwright, browser), both to stop."""
    from playwright.sync_api import sync_playwright

    ARTIFACTS.mkdir(exist_ok=True)
    p = sync_playwright().start()
    b = p.chromium.launch(
        executable_path=chromium_path,
        args=[
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--no-first-run",
            "--disable-sync",
        ],
    )
    return p, b


@pytest.fixture
def browser(chromium_path):
    p, b = _launch(chromium_path)
    yield b
    b.close()
    p.stop()


@pytest.fixture(scope="module")
def module_browser(chromium_path):
    """One chromium for a module whose tests all look at the same page (a viser page
    takes 10-15 s to load under software WebGL); each test still sets it up itself."""
    p, b = _launch(chromium_path)
    yield b
    b.close()
    p.stop()
