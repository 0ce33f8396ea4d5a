"""Sessions are sealed (issue 26), in chromium on the real server: a blind session A runs
to completion (two trials driven over REST at 16x, the rest aborted); its results,
figure and downloads show; then session B is created and no surface (the Study tab, the
Drive tab, the stand-alone pendant page, REST) shows anything of A within 200 ms."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from conftest import api, open_viser, until

STUDY_TAB_TEXT = "() => document.body.textContent"
# true when the page shows nothing of session A: no results, last trial, blind, figure
A_GONE = (
    "() => { const t = document.body.textContent; return !t.includes('Session complete')"
    " && !t.includes('Last trial') && !t.includes('unshaped:')"
    " && !t.includes('Blind study trial')"
    " && ![...document.querySelectorAll('img')].some(i => i.src.startsWith('blob:')); }"
)
CLEAN_WATCH = (
    "() => { window.__cleanAt = null; const gone = " + A_GONE + ";"
    " const obs = new MutationObserver(() => { if (!window.__cleanAt && gone()) {"
    " window.__cleanAt = performance.now(); obs.disconnect(); } });"
    " obs.observe(document.body, {subtree: true, childList: true, characterData: true,"
    " attributes: true}); }"
)


def _drive_trial(server: dict) -> None:
    """The MBO L: one fixed step on the trolley leg, then one on the bridge leg, then
    wait for the marks to settle in the target (the trial ends by itself)."""
    api(server, "/api/pendant/step", {"axis": "trolley", "direction": 1})
    until(lambda: not api(server, "/api/state")["axes"]["trolley_1"]["velocity"] and
          api(server, "/api/state")["axes"]["trolley_1"]["steps_waiting"] == 0,
          60, "the trolleys to stop")  # fmt: skip
    api(server, "/api/pendant/step", {"axis": "bridge", "direction": 1})
    until(lambda: not api(server, "/api/study/session")["running"], 120, "the trial to end")


def _lights(pendant) -> list[str]:
    return pendant.evaluate(
        "() => ['bridge', 'trolley', 'hoist'].map(a => "
        "document.getElementById('shape-' + a).className)"
    )


def test_a_new_session_shows_nothing_of_the_last(server, browser, studying):
    page = open_viser(browser, server["viser"], 1280, 900)
    # the scene's panel up first (a loaded machine has taken 20 s to draw it): then a
    # wait below times the surface's answer, not the page's first load
    page.get_by_role("button", name="Bridge +x").wait_for(timeout=60000)
    pendant = browser.new_page()
    pendant.goto(server["api"] + "/static/pendant.html")
    pendant.locator("#link.ok").wait_for(timeout=20000)
    api(server, "/api/runtime", {"time_scale": 16.0}, method="PUT")
    # (practice under one trial's time: a practice trial per setting, each done once)
    api(server, "/api/study/session", {"protocol": "mbo", "participant": "SEAL-A", "seed": 1,
                                       "blind": True, "practice_s": 0.5})  # fmt: skip
    n = api(server, "/api/study/session")["trials"]
    for k in range(n):
        api(server, "/api/study/session/next", {})
        if k == 0:  # while A runs, blind shows on every surface
            page.wait_for_function(
                "() => document.body.textContent.includes('Blind study trial')",
                timeout=20000,
            )
            until(lambda: set(_lights(pendant)) == {"light hidden"}, 20, "hidden lights")
        if k < 2:
            _drive_trial(server)
        else:
            api(server, "/api/study/session/abort", {})
    a = api(server, "/api/study/session")
    assert a["complete"] and a["ended"] and a["last_result"] is not None
    done = [
        t
        for t in api(server, f"/api/trials?study={a['study_id']}")["trials"]
        if t["status"] == "done"
    ]
    assert len(done) == 2
    # A's outcome shows: results, figure, its downloads
    page.get_by_role("tab", name="Study").click()
    page.wait_for_function("() => document.body.textContent.includes('Session complete')",
                           timeout=30000)  # fmt: skip
    png = page.get_by_role("button", name="Figure PNG")
    png.wait_for(timeout=60000)  # the figure is drawn on the panel's pool
    files = {}
    for fmt, label in (("png", "Figure PNG"), ("svg", "Figure SVG"), ("csv", "Trials CSV")):
        with page.expect_download(timeout=60000) as info:
            page.get_by_role("button", name=label).click()
        files[fmt] = Path(info.value.path()).read_bytes()
        assert info.value.suggested_filename == f"dualhoist-study-{a['study_id']}.{fmt}"
    assert files["png"].startswith(b"\x89PNG\r\n\x1a\n")
    assert b"<svg" in files["svg"][:400] and b"time residuals, unshaped" in files["svg"]
    csv_rows = files["csv"].decode().strip().splitlines()
    assert len(csv_rows) == 1 + a["trials"]  # a header and every trial of A
    # the page shows A (so the check below can fail)
    assert not page.evaluate(A_GONE)
    assert "Session complete" in page.evaluate(STUDY_TAB_TEXT)
    # A is driven: the clock back at 1x (16x of physics competes with the page's updates)
    api(server, "/api/runtime", {"time_scale": 1.0}, method="PUT")
    # B, not blind: nothing of A anywhere within 200 ms of its creation
    # the page notes the moment nothing of A is left (a MutationObserver: no polling)
    page.evaluate(CLEAN_WATCH)
    t0 = page.evaluate("() => performance.now()")
    b = api(server, "/api/study/session",
            {"protocol": "mbo", "participant": "SEAL-B", "seed": 2, "blind": False})  # fmt: skip
    clean_at = page.wait_for_function("() => window.__cleanAt", timeout=10000).json_value()
    print(f"session B: the Study tab showed nothing of A {clean_at - t0:.0f} ms after the POST")
    assert clean_at - t0 <= 200.0
    assert "light hidden" not in _lights(pendant)  # its lights came back when A ended
    page.get_by_role("tab", name="Drive").click()  # the Drive tab: shaping, not blind
    page.wait_for_function("() => document.body.textContent.includes('bridge: on')",
                           timeout=20000)  # fmt: skip
    assert page.evaluate(A_GONE)
    assert b["last_result"] is None and b["index"] == 0 and not b["ended"]
    state = api(server, "/api/state")
    assert state["blind"] is False and state["trial"] is None
    assert np.all([ax["shaping"] is not None for ax in state["axes"].values()])
    results = api(server, "/api/study/session/results")
    assert results["trials"] == 0  # B's own, not A's
    page.close()
    pendant.close()
