"""A real `dualhoist serve` (subprocess, free ports) and Debian's chromium via Playwright."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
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


@pytest.fixture(scope="session")
def server(tmp_path_factory):
    data = tmp_path_factory.mktemp("data")
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "app.cli",
            "serve",
            "--api-port",
            "0",
            "--viser-port",
            "0",
            "--data-dir",
            str(data),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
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
        m = re.search(r"REST API:\s+(http://\S+)/docs", line)
        if m:
            urls["api"] = m.group(1)
    if len(urls) < 2:
        proc.kill()
        pytest.fail("dualhoist serve did not start:\n" + "".join(lines))
    while time.time() < deadline:  # the API answers before any test talks to it
        try:
            api(urls, "/api/health")
            break
        except OSError:
            time.sleep(0.2)
    yield urls
    proc.terminate()
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()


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
