"""End to end: hold a pendant button in a real browser and see the crane move."""

from __future__ import annotations

import json
import re
import time
import urllib.request

import numpy as np
import page_plots as plots
import pytest
from conftest import ARTIFACTS, PAGE_TIMEOUT_MS, api, open_viser, until

pytestmark = pytest.mark.e2e


def open_pendant(server, browser):
    """The stand-alone pendant page, linked, over a crane at rest."""
    page = browser.new_page(viewport={"width": 800, "height": 900})
    page.goto(server["api"] + "/static/pendant.html")
    page.locator("#link.ok").wait_for(timeout=20000)
    settle(server)
    return page


def bridge_x(server) -> float:
    return api(server, "/api/state")["axes"]["bridge"]["position"]


def settle(server, timeout=20.0) -> None:
    """Wait until the bridge stands still (shaped stops take a few seconds); fail if not."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        if abs(api(server, "/api/state")["axes"]["bridge"]["velocity"]) < 1e-9:
            return
        time.sleep(0.2)
    pytest.fail(f"the bridge still moves after {timeout:g} s")


@pytest.fixture(scope="module")
def first_config(server) -> dict:
    return api(server, "/api/config")


@pytest.fixture(autouse=True)
def fresh_crane(server, first_config):
    """Every test starts from the same crane, whatever ran before it: no e-stop, the
    server's first configuration hanging at rest at its start, hold-to-run, its default
    shapers switched on."""
    api(server, "/api/pendant/release", {})
    api(server, "/api/pendant/reset", {})
    settle(server)
    api(server, "/api/runtime/reset", {})  # a load still swinging from the test before
    api(server, "/api/pendant", {"mode": "hold"}, method="PUT")
    # rebuilds the default shapers (the start is where the crane stands: not sent)
    keep = {k: v for k, v in first_config.items() if k not in ("start_x", "start_y")}
    api(server, "/api/config", keep, method="PUT")
    api(server, "/api/runtime", {"paused": False, "time_scale": 1.0}, method="PUT")
    for axis in ("bridge", "trolley", "hoist"):
        api(server, f"/api/shapers/{axis}", {"enabled": True}, method="PUT")
    api(server, "/api/runtime/reset", {})


def test_viser_pendant_hold_moves_bridge(server, browser):
    # a modest viewport: software WebGL on two cores must keep its 20 Hz hold ticks
    page = open_viser(browser, server["viser"], 800, 640)
    button = page.get_by_role("button", name="Bridge +x")
    button.wait_for(timeout=30000)
    settle(server)
    x0 = bridge_x(server)
    since = api(server, "/api/pendant/events")["next"]  # this hold's entries come after
    box = button.bounding_box()
    page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    page.mouse.down()
    peak = 0.0
    for _ in range(10):  # hold for about 2 s, watching the drive through REST
        page.wait_for_timeout(200)
        peak = max(peak, api(server, "/api/state")["axes"]["bridge"]["velocity"])
    page.screenshot(path=str(ARTIFACTS / "viser_pendant_hold.png"))
    page.mouse.up()
    # Software WebGL on two cores can delay the 20 Hz ticks past the 0.3 s dead-man
    # gap, which (correctly) cuts the motion, so ask for clear motion, not full speed.
    assert peak > 0.03
    settle(server)
    x1 = bridge_x(server)
    assert x1 - x0 > 0.05
    events = api(server, f"/api/pendant/events?since={since}")["events"]
    viser_events = [e for e in events if e["source"].startswith("viser")]
    # (how many pushes a stalling page's hold counts is tests/test_push_counting.py's,
    # on tick gaps measured in chromium under load: a page stalled past STUTTER_MERGE_S
    # here, as CI's can be, rightly counts a second push)
    presses = [(e["axis"], e["direction"]) for e in viser_events if e["action"] == "press"]
    assert presses and set(presses) == {("bridge", 1)}
    # the hold ended at the pointer-up: viser's click there is the release (a tick gap,
    # if the screenshot stalled the page first, may also log one before it)
    releases = [e for e in viser_events if e["action"] == "release"]
    assert releases and releases[-1]["detail"] == "button up"
    assert {e["detail"] for e in releases} <= {"button up", "tick gap"}
    page.close()


def test_standalone_pendant_key_moves_bridge(server, browser):
    page = open_pendant(server, browser)
    x0 = bridge_x(server)
    page.keyboard.down("ArrowLeft")
    moving = until(lambda: (s := api(server, "/api/state"))["axes"]["bridge"]["velocity"]
                   < -0.3 and s, 10, "the bridge at speed toward -x")  # fmt: skip
    page.screenshot(path=str(ARTIFACTS / "standalone_pendant_key.png"))
    page.keyboard.up("ArrowLeft")
    assert moving["axes"]["bridge"]["velocity"] < -0.05
    settle(server)
    assert bridge_x(server) - x0 < -0.2
    page.close()


def test_standalone_pendant_lost_connection_stops(server, browser):
    page = browser.new_page()
    page.goto(server["api"] + "/static/pendant.html")
    page.locator("#link.ok").wait_for(timeout=20000)
    settle(server)
    page.keyboard.down("ArrowRight")
    until(lambda: api(server, "/api/state")["axes"]["bridge"]["velocity"] > 0.05, 10,
          "the bridge moving toward +x")  # fmt: skip
    # the link drops with the key still down (the page gets no chance to release)
    page.evaluate("ws.onclose = null; ws.close()")
    settle(server)
    assert abs(api(server, "/api/state")["axes"]["bridge"]["velocity"]) < 1e-9
    events = api(server, "/api/pendant/events")["events"]
    assert any(e["action"] == "deadman" and e["source"].startswith("ws:") for e in events)
    page.close()


def test_design_panel_frequency_change_redraws_curve(server, browser):
    page = open_viser(browser, server["viser"], 900, 800)
    page.get_by_role("tab", name="Design").click()
    before = api(server, "/api/design/panel")
    assert before["result"] is not None
    f1 = page.get_by_label("f1 (Hz)")
    f1.fill("0.5")
    f1.press("Enter")
    deadline = time.time() + 15
    state = before
    while time.time() < deadline:
        state = api(server, "/api/design/panel")
        if (
            state["request"]["modes"][0]["frequency_hz"] == 0.5
            and state["drawn_generation"] >= state["generation"]
        ):
            break
        time.sleep(0.1)
    page.screenshot(path=str(ARTIFACTS / "design_panel.png"))
    page.close()
    assert state["request"]["modes"][0]["frequency_hz"] == 0.5
    f = state["result"]["curve"]["f_hz"]
    v_new, v_old = state["result"]["curve"]["v"], before["result"]["curve"]["v"]
    assert v_new != v_old
    # the redrawn ZV design now zeroes 0.5 Hz (a grid point of the 0-3 Hz curve)
    assert v_new[f.index(0.5)] < 1e-9


def test_identify_panel_runs_on_the_live_crane(server, browser):
    page = open_viser(browser, server["viser"], 900, 900)
    page.get_by_role("tab", name="Identify").click()
    record = page.get_by_label("Record (s)")
    record.fill("15")
    record.press("Enter")
    page.get_by_label("Speed").click()  # a Mantine select: open it, pick the option
    page.get_by_role("option", name="16x").click()
    page.get_by_label("Amplitudes").check()
    x0 = api(server, "/api/state")["axes"]["bridge"]["position"]
    # the panel's values travel on the same websocket ahead of the click: in order
    page.get_by_role("button", name="Identify").click()
    seen = set()

    def ended():
        st = api(server, "/api/sysid/run")
        seen.add(st["state"])
        return st if st["state"] in ("done", "aborted", "failed") else None

    st = until(ended, 150, "the identification run to end", every=0.2)
    page.get_by_text("Done.").wait_for(timeout=10000)
    page.get_by_text("per impulse (deg)").wait_for(timeout=10000)  # the amplitude column
    page.get_by_text("spectrum of the last run").scroll_into_view_if_needed()
    page.screenshot(path=str(ARTIFACTS / "identify_panel.png"))
    # the Design tab overlays the run's spectrum on the bridge curve, its peak at a mode
    page.get_by_role("tab", name="Design").click()
    title = "residual vibration (%) vs frequency"
    plots.wait(page, title, "c.data[c.series.findIndex(s => s.label === "
               "'unshaped run % of peak')].some(v => v > 99)")  # fmt: skip
    f = plots.series(page, title, "f (Hz)")
    f_peak = f[np.argmax(plots.series(page, title, "unshaped run % of peak"))]
    page.close()
    assert st["state"] == "done", st["message"]
    assert st["settings"]["record_s"] == 15 and st["settings"]["speed"] == 16
    assert st["settings"]["amplitudes"] is True
    assert all(len(m["per_impulse_deg"]) == 2 for m in st["modes"])  # the SMA runs happened
    assert "recording" in seen  # followed live, not only the end
    modal = api(server, "/api/modes")
    f_model = [m["frequency_hz"] for m in modal["modes"]]
    # the record is 15 s (4x padded FFT bins of 1/60 Hz) and the curve's grid 0.005 Hz
    assert min(abs(f_peak - f) for f in f_model) < 0.02
    for m in st["modes"]:  # every identified mode is a model mode (within 1 %)
        assert min(abs(m["frequency_hz"] - f) / f for f in f_model) < 0.01
    assert abs(api(server, "/api/state")["axes"]["bridge"]["position"] - x0) < 0.1


def test_viser_page_follows_changes_made_over_rest(server, browser):
    """Issue 11: a change made elsewhere shows in the open page within 2 s, no reload.
    The conditions run inside the page (wait_for_function): software WebGL keeps the
    page's main thread busy, and a locator round trip can itself take a second."""
    page = open_viser(browser, server["viser"], 800, 640)
    page.get_by_label("Shape bridge").wait_for(timeout=30000)

    def shows(js: str, timeout_ms: float = 2000) -> None:
        # polled on a timer: animation frames are scarce under software WebGL
        page.wait_for_function(js, polling=50, timeout=timeout_ms)

    checkbox = """label => { const l = [...document.querySelectorAll('label')]
        .find(x => x.textContent.trim() === label);
        const i = l && (document.getElementById(l.htmlFor) || l.querySelector('input'));
        return i ? i.checked : null; }"""
    has_input = "v => [...document.querySelectorAll('input')].some(i => i.value === v)"
    button_disabled = """name => { const b = [...document.querySelectorAll('button')]
        .find(x => x.textContent.trim() === name); return b ? b.disabled : null; }"""
    # the freshly loaded page stalls for seconds once (scene, software WebGL): toggle the
    # hoist's shaping until the page has shown three changes in a row within 0.5 s each
    deadline, on, quick = time.time() + 60, True, 0
    while quick < 3:
        if time.time() > deadline:
            pytest.fail("the page never showed three changes in a row within 0.5 s each")
        on = not on
        api(server, "/api/shapers/hoist", {"enabled": on}, method="PUT")
        t0 = time.time()
        shows(f"() => ({checkbox})('Shape hoist') === {str(on).lower()}", timeout_ms=30000)
        quick = quick + 1 if time.time() - t0 < 0.5 else 0
    shows(f"() => ({checkbox})('Shape bridge') === true")
    api(server, "/api/shapers/bridge", {"enabled": False}, method="PUT")
    shows(f"() => ({checkbox})('Shape bridge') === false")
    shows(f"() => ({has_input})('hold-to-run')")
    api(server, "/api/pendant", {"mode": "step"}, method="PUT")
    shows(f"() => ({has_input})('fixed-step')")
    api(server, "/api/pendant/estop", {})
    shows("() => document.body.innerText.includes('E-STOP LATCHED: drives stopped')")
    shows(f"() => ({button_disabled})('Bridge +x') === true")
    page.screenshot(path=str(ARTIFACTS / "drive_tab_estop.png"))
    api(server, "/api/pendant/reset", {})
    shows(f"() => ({button_disabled})('Bridge +x') === false")
    # a new configuration: the Design tab's frequencies are the new crane's modes
    page.get_by_role("tab", name="Design").click()
    api(server, "/api/config", {"cable_length_1": 1.0, "cable_length_2": 1.0}, method="PUT")
    new = api(server, "/api/design/modes/bridge")["modes"][0]["frequency_hz"]
    shows(f"() => ({has_input})('{round(new, 4):g}')")
    page.screenshot(path=str(ARTIFACTS / "design_tab_after_config.png"))
    page.close()


def test_standalone_pendant_stalled_link_turns_red_and_lets_go(server, browser):
    """Issue 13: the page shows the link's age, and when the server's updates stop
    reaching it (a stalled link, not a closed one) it turns red and lets go."""
    page = browser.new_page(viewport={"width": 800, "height": 900})
    stall = {"on": False}
    from_page: list[dict] = []

    def route(ws) -> None:  # a proxy between page and server we can stall
        srv = ws.connect_to_server()
        srv.on_message(lambda m: None if stall["on"] else ws.send(m))

        def up(m) -> None:
            from_page.append(json.loads(m))
            srv.send(m)

        ws.on_message(up)

    page.route_web_socket(re.compile(r".*/api/stream.*"), route)
    page.goto(server["api"] + "/static/pendant.html")
    page.wait_for_function(
        "() => { const l = document.getElementById('link');"
        " return l.className === 'ok' && /^link \\d+ ms$/.test(l.textContent); }",
        timeout=20000,
    )
    settle(server)
    x0 = float(page.locator("#x").text_content())
    plus_x = page.locator("button.jog[data-axis=bridge][data-dir='1']")
    box = plus_x.bounding_box()
    page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    page.mouse.down()
    # held past two leases: the page's heartbeats keep it going (the page shows x)
    moved = f"() => parseFloat(document.getElementById('x').textContent) > {x0 + 0.3}"
    page.wait_for_function(moved, timeout=10000)
    beats = sum(m["type"] == "heartbeat" for m in from_page)
    assert beats >= 5 and "held" in plus_x.get_attribute("class")
    stall["on"] = True  # the mouse stays down
    page.wait_for_function("() => document.getElementById('link').className === 'bad'",
                           timeout=2000)  # fmt: skip
    age = int(page.locator("#link").get_attribute("data-age"))
    assert 300 < age < 1000 and "link lost" in page.locator("#link").text_content()
    page.wait_for_function("() => !document.querySelector('button.jog.held')", timeout=2000)
    assert from_page[-1]["type"] == "release" and from_page[-1]["axis"] == "bridge"
    n = len(from_page)
    page.wait_for_timeout(400)  # a stale page sends no more heartbeats
    assert all(m["type"] != "heartbeat" for m in from_page[n:])
    page.mouse.up()
    stall["on"] = False
    settle(server)
    page.close()


def test_standalone_pendant_shows_where_a_shaped_bridge_will_stop(server, browser):
    page = open_pendant(server, browser)
    x0 = float(page.locator("#x").text_content())
    page.keyboard.down("ArrowRight")
    moved = f"() => parseFloat(document.getElementById('x').textContent) > {x0 + 0.2}"
    page.wait_for_function(moved, timeout=10000)
    page.keyboard.up("ArrowRight")
    # coasting through the bridge shaper, the release seen by the server: the page says
    # where it ends (while held, it says where it would end if let go at that moment)
    told = (
        "() => { const s = document.getElementById('stop');"
        " return s.textContent.startsWith('stops at') && s.dataset.held === '0'; }"
    )
    page.wait_for_function(told, timeout=3000)
    predicted = float(page.locator("#stop").get_attribute("data-x"))
    page.screenshot(path=str(ARTIFACTS / "standalone_pendant_stop.png"))
    settle(server)
    assert bridge_x(server) == pytest.approx(predicted, abs=0.01)
    page.wait_for_function("() => document.getElementById('stop').textContent === ''", timeout=3000)
    page.close()


def test_identify_tab_reads_an_uploaded_lab_record(server, browser):
    """A lab's CSV, uploaded in the Identify tab: the tab shows the modes and the next
    run's shaper, the same answer GET /api/sysid/records gives every other surface."""
    from lab_records import GOOD, MODES

    page = open_viser(browser, server["viser"], 900, 1000)
    page.get_by_role("tab", name="Identify").click()
    page.get_by_text("Records from a real crane").click()  # open the folder
    with page.expect_file_chooser() as chooser:
        page.get_by_role("button", name="Add a record (CSV)").click()
    chooser.value.set_files(
        files=[{"name": "lab1.csv", "mimeType": "text/csv", "buffer": GOOD.encode()}]
    )
    page.get_by_text("Next run's shaper").wait_for(timeout=30000)
    page.get_by_text("(lab1.csv)").wait_for(timeout=30000)  # this upload's answer
    out = api(server, "/api/sysid/records")
    page.get_by_text(out["next_shaper"]).wait_for(timeout=5000)
    page.screenshot(path=str(ARTIFACTS / "identify_records.png"))
    page.close()
    assert [r["name"] for r in out["records"]] == ["lab1.csv"]
    for m, (f, _, _) in zip(out["modes"], MODES):
        assert abs(m["frequency_hz"] - f) / f < 0.005


def test_the_pages_ask_for_nothing_missing(server, browser):
    """Issue 18: neither page meets a 404 (the favicon included); the scene with its
    direction labels is kept as a screenshot."""
    missing = []
    page = browser.new_page(viewport={"width": 1280, "height": 800})
    page.set_default_timeout(PAGE_TIMEOUT_MS)
    page.on("response", lambda r: missing.append(r.url) if r.status == 404 else None)
    page.goto(server["viser"])
    page.get_by_role("button", name="Bridge +x").wait_for(timeout=30000)
    page.wait_for_load_state("networkidle")
    page.screenshot(path=str(ARTIFACTS / "scene_directions.png"))
    page.goto(server["api"] + "/static/pendant.html")
    page.locator("#link.ok").wait_for(timeout=20000)
    page.wait_for_load_state("networkidle")
    page.close()
    assert missing == []
    icon = urllib.request.urlopen(server["api"] + "/favicon.ico", timeout=10)
    assert icon.headers["content-type"].startswith("image/svg") and b"<svg" in icon.read()


def test_the_live_plot_csv_download_has_the_last_60_s(server, browser):
    """Issue 18: *Export CSV* on the Drive tab downloads the live record's last 60 s of
    simulated time, one row per snapshot."""
    import csv as csv_module
    import io

    deadline = time.time() + 90
    while api(server, "/api/health")["sim_time"] < 62 and time.time() < deadline:
        time.sleep(0.5)  # the crane must have run for a minute first (it runs in real time)
    page = open_viser(browser, server["viser"], 1280, 900)
    button = page.get_by_role("button", name="Export CSV (last 60 s)")
    button.wait_for(timeout=30000)
    with page.expect_download(timeout=30000) as info:
        button.click()
    from pathlib import Path

    text = Path(info.value.path()).read_text()
    page.close()
    rows = list(csv_module.DictReader(io.StringIO(text)))
    t = [float(r["t_s"]) for r in rows]
    assert list(rows[0])[:2] == ["t_s", "phi_1_deg"] and "hoist_1_up_m_s" in rows[0]
    assert 59.0 <= t[-1] - t[0] <= 60.0 and t == sorted(t)
    assert len(rows) >= 60 * 10  # snapshots at about 30 Hz (10 Hz at the least)


def test_start_next_trial_is_disabled_while_a_trial_runs(server, browser, studying):
    """Issue 18: the Study tab's *Start next trial* greys out as a trial starts (started
    over REST here) and comes back when it is aborted."""
    page = open_viser(browser, server["viser"], 1280, 900)
    page.get_by_role("tab", name="Study").click()
    api(server, "/api/study/session", {"protocol": "mbo", "participant": "E2E", "seed": 1})
    start = page.get_by_role("button", name="Start next trial")
    page.wait_for_function(
        "() => { const b = [...document.querySelectorAll('button')].find("
        "x => x.textContent.includes('Start next trial')); return b && !b.disabled; }",
        timeout=20000,
    )
    api(server, "/api/study/session/next", {})
    page.wait_for_function(
        "() => [...document.querySelectorAll('button')].find("
        "x => x.textContent.includes('Start next trial')).disabled", timeout=20000,
    )  # fmt: skip
    assert start.is_disabled()
    # the trial started over REST put its posts and target in the page's scene too
    course = ["/course/post0", "/course/post1", "/course/target"]
    page.wait_for_function("(names) => names.every(k => k in window.__viserSceneTree.getState())",
                           arg=course, timeout=20000)  # fmt: skip
    page.screenshot(path=str(ARTIFACTS / "study_tab.png"))
    api(server, "/api/study/session/abort", {})
    page.wait_for_function(
        "() => ![...document.querySelectorAll('button')].find("
        "x => x.textContent.includes('Start next trial')).disabled", timeout=20000,
    )  # fmt: skip
    page.close()


def test_standalone_pendant_switches_mode_and_lights_shaping(server, browser):
    """Issue 18: the stand-alone pendant's mode switch sets the server's mode, and a
    light per axis says whether its shaper is on (here switched off over REST)."""
    page = browser.new_page()
    page.goto(server["api"] + "/static/pendant.html")
    page.locator("#link.ok").wait_for(timeout=20000)
    page.wait_for_function("() => document.getElementById('shape-bridge').className"
                           " === 'light on'", timeout=10000)  # fmt: skip
    page.select_option("#mode-select", "step")
    deadline = time.time() + 10
    while api(server, "/api/pendant")["mode"] != "step" and time.time() < deadline:
        time.sleep(0.05)
    assert api(server, "/api/pendant")["mode"] == "step"
    api(server, "/api/shapers/bridge", {"enabled": False}, method="PUT")
    page.wait_for_function("() => document.getElementById('shape-bridge').className"
                           " === 'light off'", timeout=10000)  # fmt: skip
    assert page.locator("#shape-trolley").get_attribute("class") == "light on"
    page.close()


def test_space_on_the_viser_page_latches_the_estop_but_not_while_typing(server, browser):
    """Issue 18: Space anywhere on the viser page presses E-STOP (the pendant page does the
    same), a focused checkbox included; typed into a text field it is only a space."""
    page = open_viser(browser, server["viser"], 1280, 800)
    page.get_by_role("button", name="E-STOP", exact=True).wait_for(timeout=30000)
    page.get_by_role("tab", name="Design").click()
    # the design's name field (viser ties no label to a text input): focus it, type
    page.wait_for_function("() => [...document.querySelectorAll('input')].some("
                           "i => i.value === 'my-design')", timeout=20000)  # fmt: skip
    page.evaluate("() => { const i = [...document.querySelectorAll('input')].find("
                  "i => i.value === 'my-design'); i.focus(); "
                  "i.setSelectionRange(i.value.length, i.value.length); }")  # fmt: skip
    page.keyboard.press("Space")
    page.wait_for_function(
        "() => [...document.querySelectorAll('input')].some(i => i.value === 'my-design ')",
        timeout=10000,
    )  # the space went into the field
    assert api(server, "/api/state")["estop"] is False
    # a focused checkbox would toggle on Space: the e-stop takes it instead
    page.get_by_role("tab", name="Drive").click()
    page.get_by_label("Shape bridge").focus()
    shaped = api(server, "/api/shapers/bridge")["enabled"]
    page.keyboard.press("Space")
    deadline = time.time() + 10
    while not api(server, "/api/state")["estop"] and time.time() < deadline:
        time.sleep(0.05)
    assert api(server, "/api/state")["estop"] is True
    assert api(server, "/api/shapers/bridge")["enabled"] is shaped  # not toggled
    events = api(server, "/api/pendant/events")["events"]
    assert any(e["action"] == "estop" and e["source"].startswith("viser") for e in events)
    page.close()


def test_the_scene_in_the_page_labels_the_pendant_directions(server, browser):
    """Issue 18: the page's scene holds the four direction labels (WebGL text, read from
    viser's scene tree in the page), each past the workspace edge its button drives
    toward, and the pendant's buttons carry the same names."""
    page = open_viser(browser, server["viser"], 1280, 800)
    page.get_by_role("button", name="Bridge +x").wait_for(timeout=30000)
    page.wait_for_function("() => window.__viserSceneTree && window.__viserMutable"
                           " && window.__viserMutable.nodePoseData['/directions/my']",
                           timeout=30000)  # fmt: skip
    labels = page.evaluate(
        "() => { const t = window.__viserSceneTree.getState(), p ="
        " window.__viserMutable.nodePoseData; return Object.keys(t).filter("
        "k => k.startsWith('/directions/')).map(k => [t[k].message.props.text,"
        " p[k].position]); }"
    )
    for name in ("Bridge -x", "Trolley +y", "Trolley -y"):
        assert page.get_by_role("button", name=name).count() == 1
    page.close()
    pos = {text: np.asarray(p) for text, p in labels}
    assert set(pos) == {"+x (bridge)", "-x (bridge)", "+y (trolley)", "-y (trolley)"}
    lim = api(server, "/api/config")["limits"]
    assert pos["+x (bridge)"][0] > lim["workspace_x"] and pos["-x (bridge)"][0] < 0
    assert pos["+y (trolley)"][1] > lim["workspace_y"] and pos["-y (trolley)"][1] < 0


def test_standalone_pendant_lays_x_and_y_out_as_a_cross(server, browser):
    """Issue 18: the pendant's x and y buttons sit as the overhead view reads: -x left of
    +x, +y above -y, the x pair between them."""
    page = browser.new_page(viewport={"width": 800, "height": 900})
    page.goto(server["api"] + "/static/pendant.html")
    page.locator("#link.ok").wait_for(timeout=20000)

    def box(axis: str, d: int) -> dict:
        return page.locator(f'button.jog[data-axis="{axis}"][data-dir="{d}"]').bounding_box()

    up, down = box("trolley", 1), box("trolley", -1)
    left, right = box("bridge", -1), box("bridge", 1)
    page.screenshot(path=str(ARTIFACTS / "pendant_page.png"))
    page.close()
    assert left["x"] + left["width"] <= right["x"]
    assert abs(left["y"] - right["y"]) < 1
    assert up["y"] + up["height"] <= left["y"] and left["y"] + left["height"] <= down["y"]
    assert left["x"] + left["width"] <= up["x"] <= right["x"]  # +y centred over the pair


# the page's camera and the world position of named scene nodes (three.js objects)
PROJECTION_JS = """(names) => { const m = window.__viserMutable, cam = m.camera;
  cam.updateMatrixWorld(); const at = {};
  for (const k of names) { const o = m.nodeRefFromName[k]; o.updateMatrixWorld();
    at[k] = Array.from(o.matrixWorld.elements).slice(12, 15); }
  const r = m.canvas.getBoundingClientRect();
  return {at, view: Array.from(cam.matrixWorldInverse.elements),
          proj: Array.from(cam.projectionMatrix.elements), left: r.left, width: r.width}; }"""


@pytest.mark.parametrize("width", [1280, 1400])
def test_the_crane_stays_clear_of_the_panel_from_1280_px(server, browser, width):
    """Issue 18: at 1280-1400 px the panel covered the right rail. Every corner post and
    the payload, projected through the page's own camera, lands left of the panel."""
    page = open_viser(browser, server["viser"], width, 800)
    page.get_by_role("button", name="Bridge +x").wait_for(timeout=30000)
    names = ["/rails/post00", "/rails/post01", "/rails/post10", "/rails/post11", "/payload"]
    page.wait_for_function(
        "(names) => window.__viserMutable && names.every(k =>"
        " window.__viserMutable.nodeRefFromName[k])", arg=names, timeout=30000,
    )  # fmt: skip
    # the camera preset arrives after the page connects: wait until it is the one we send
    page.wait_for_function("() => window.__viserMutable.camera.position.length() > 5",
                           timeout=30000)  # fmt: skip
    r = page.evaluate(PROJECTION_JS, names)
    panel_left = page.get_by_role("tablist").bounding_box()["x"]
    page.screenshot(path=str(ARTIFACTS / f"drive_tab_{width}px.png"))
    page.close()
    view = np.array(r["view"]).reshape(4, 4).T  # three.js stores column-major
    proj = np.array(r["proj"]).reshape(4, 4).T
    for name, pos in r["at"].items():
        clip = proj @ view @ np.r_[pos, 1.0]
        x = r["left"] + (clip[0] / clip[3] + 1) / 2 * r["width"]
        assert 0 < x < panel_left - 10, f"{name} at {x:.0f} px, the panel starts at {panel_left}"
