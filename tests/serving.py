"""A real `dualhoist serve` in a subprocess on free ports, for e2e tests and benches."""

from __future__ import annotations

import re
import subprocess
import sys
import threading
import time
import urllib.request
from pathlib import Path

import pytest

ARTIFACTS = Path(__file__).resolve().parents[1] / "test-artifacts"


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
            # the URL names this machine; the tests talk to it on loopback only
            urls["api"] = "http://127.0.0.1:" + m.group(1).rsplit(":", 1)[1]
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
    # drain the rest of its output so a chatty server never blocks on a full pipe, into a
    # log to read when a test that used it fails
    ARTIFACTS.mkdir(exist_ok=True)
    log = ARTIFACTS / f"serve-{urls['viser'].rstrip('/').rsplit(':', 1)[1]}.log"
    threading.Thread(target=_drain, args=(proc, log, lines), daemon=True).start()
    return proc, urls


def _drain(proc: subprocess.Popen, log: Path, head: list[str]) -> None:
    with open(log, "w", buffering=1) as out:
        out.writelines(head)
        for line in proc.stdout:
            out.write(f"{time.strftime('%H:%M:%S')} {line}")


def stop_serve(proc: subprocess.Popen) -> None:
    proc.terminate()
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
