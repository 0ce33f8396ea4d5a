"""A real `dualhoist serve` (subprocess, free ports) and Debian's chromium via Playwright."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import threading
import time
import urllib.request
from pathlib import Path

import pytest

ARTIFACTS = Path(__file__).resolve().parents[2] / "test-artifacts"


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


def start_serve(data: Path, *extra: str) -> tuple[subprocess.Popen, dict[str, str]]:
    """`dualhoist serve` on free ports; its URLs once the API answers."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "app.cli", "serve", "--api-port", "0", "--viser-port", "0",
         "--data-dir", str(data), *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )  # fmt: skip
    urls: dict[str, str] = {}
    deadline = time.time() + 60
    lines = []
    while time.time() < deadline and len(urls) < 2:
        line = proc.stdout.readline()
        if not line:
            if proc.poll() is not None:
                break
            continue
        lines.append(line)
        m = re.search(r"3D scene \+ pendant: (http://\S+)", line)
        if m:
            urls["viser"] = m.group(1)
        m = re.search(r"REST API:\s+(http://\S+)/docs(\?token=(\S+))?", line)
        if m:
            urls["api"] = m.group(1).replace("0.0.0.0", "127.0.0.1")
            if m.group(3):
                urls["token"] = m.group(3)
    if len(urls) < 2:
        proc.kill()
        pytest.fail("dualhoist serve did not start:\n" + "".join(lines))
    headers = {"authorization": f"Bearer {urls['token']}"} if "token" in urls else {}
    while time.time() < deadline:  # the API answers before any test talks to it
        try:
            req = urllib.request.Request(urls["api"] + "/api/health", headers=headers)
            urllib.request.urlopen(req, timeout=5).read()
            break
        except OSError:
            time.sleep(0.2)
    # drain the rest of its output so a chatty server never blocks on a full pipe
    threading.Thread(target=proc.stdout.read, daemon=True).start()
    return proc, urls


def stop_serve(proc: subprocess.Popen) -> None:
    proc.terminate()
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()


@pytest.fixture(scope="session")
def server(tmp_path_factory):
    proc, urls = start_serve(tmp_path_factory.mktemp("data"))
    yield urls
    stop_serve(proc)


def api(server: dict, path: str, body: dict | None = None, method: str | None = None) -> dict:
    req = urllib.request.Request(
        server["api"] + path,
        data=None if body is None else json.dumps(body).encode(),
        headers={"content-type": "application/json"},
        method=method or ("POST" if body is not None else "GET"),
    )
    with urllib.request.urlopen(req, timeout=10) as r:
        return json.loads(r.read())


@pytest.fixture
def browser(chromium_path):
    from playwright.sync_api import sync_playwright

    ARTIFACTS.mkdir(exist_ok=True)
    with sync_playwright() as p:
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
        yield b
        b.close()
