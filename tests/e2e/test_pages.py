"""Issue 32 in chromium: every page has its own panels; the crane is shared.

Two pages of the shared server: a design picked on page A leaves page B's Design tab as
it was, while a design A applies to the crane shows on B's Drive tab (the owner's event
reaches every page). A participant's page (/participant) has the pendant and no other
tab, and no shaping text to read a condition from.
"""

from __future__ import annotations

import pytest
from conftest import api, open_viser, until

pytestmark = pytest.mark.e2e


def _shaper_value(page) -> str:
    return page.get_by_label("Shaper", exact=True).first.input_value()


def _pick(page, label: str, option: str) -> None:
    page.get_by_label(label, exact=True).first.click()
    page.get_by_role("option", name=option, exact=True).click()


def test_a_design_edited_on_one_page_stays_there_and_an_applied_one_shows_everywhere(
    server, module_browser
):
    before = api(server, "/api/shapers/bridge")
    a = open_viser(module_browser, server["viser"])
    b = open_viser(module_browser, server["viser"])
    try:
        for page in (a, b):
            page.get_by_role("tab", name="Design").click()
            page.get_by_label("Shaper", exact=True).first.wait_for(timeout=30000)
        assert _shaper_value(a) == _shaper_value(b) == "ZV"
        _pick(a, "Shaper", "ZVD")
        # A's panel designed it: by then a shared handle would have reached B as well
        a.wait_for_function(
            "() => /\\bZVD: \\d+ impulses/.test(document.body.innerText)", timeout=30000
        )
        assert _shaper_value(a) == "ZVD"
        # B's panel heard nothing: its page and its request (B opened last: the newest
        # page's panel is what REST reads) are still a ZV
        assert _shaper_value(b) == "ZV"
        assert api(server, "/api/design/panel")["request"]["type"] == "zv"
        b.get_by_role("tab", name="Drive").click()
        b.get_by_text("bridge: on").wait_for(timeout=30000)
        assert "zvd" not in b.get_by_text("bridge: on").inner_text().lower()
        # A applies its ZVD to the crane: B's Drive tab says so (the owner's event)
        apply = a.get_by_role("button", name="Apply to live axis")
        if not apply.is_visible():  # the folder starts open; a closed one opens on a click
            a.get_by_text("Apply / save").click()
        apply.click()
        b.wait_for_function("() => /bridge: on: zvd/i.test(document.body.innerText)", timeout=30000)
        assert api(server, "/api/shapers/bridge")["spec"].lower().startswith("zvd")
    finally:
        a.close()
        b.close()
        api(server, "/api/shapers/bridge", {"spec": before["spec"]}, method="PUT")


def test_a_participant_page_has_the_pendant_and_no_other_tab(server, module_browser):
    page = open_viser(module_browser, server["viser"].rstrip("/") + "/participant")
    try:
        assert page.get_by_role("button", name="E-STOP", exact=True).count() == 1
        for tab in ("Design", "Study", "Identify"):
            assert page.get_by_role("tab", name=tab).count() == 0, tab
        # nothing of the condition: no shaping switch, no shaper text, no readout
        text = page.locator("body").inner_text()
        for word in ("Shape bridge", "Shaping", "Readout", "no shaper", "zv"):
            assert word.lower() not in text.lower(), word
        # and the experimenter's page, beside it, still has every tab
        other = open_viser(module_browser, server["viser"])
        try:
            for tab in ("Drive", "Design", "Study", "Identify"):
                assert other.get_by_role("tab", name=tab).count() == 1, tab
        finally:
            other.close()
        # the participant's buttons drive the crane (watched moving: the click reaches the
        # server after the page has it, and a test after this one needs the crane at rest)
        x0 = api(server, "/api/state")["axes"]["bridge"]["position"]
        page.get_by_role("button", name="Bridge +x").click()
        until(lambda: api(server, "/api/state")["axes"]["bridge"]["position"] > x0 + 1e-3, 30,
              "the participant's click to move the bridge")  # fmt: skip
    finally:
        page.close()
        api(server, "/api/pendant/release", {})
