"""Every string a user or a file supplies reaches the viser page as text, never as
markup: record names (REST), file names (upload), participant and notes (REST and the
Study tab), a saved design's name (the Design tab). Viser renders raw HTML in markdown
and pushes it to every open page, in the origin that may drive the crane."""

from __future__ import annotations

import pytest
from conftest import ARTIFACTS, api, open_viser

pytestmark = pytest.mark.e2e

# each sets a window flag if it ever runs; each reads back as typed once escaped
RECORD = '<img src=x onerror="window.__xss=1"> rec *one*'
FILE = '<iframe srcdoc="<script>parent.__xss=2</script>"></iframe>f.csv'
PARTICIPANT = "<svg onload=window.__xss=3>P"
NOTES = "<script>window.__xss=4</script> [go](javascript:window.__xss=5)"
DESIGN = "<img src=y onerror=window.__xss=6>d_[x](javascript:window.__xss=7)"

NO_FLAG = (
    "() => window.__xss === undefined && (!window.parent || window.parent.__xss === undefined)"
)


def shows_text(page, text: str, timeout_ms: float = 20_000) -> None:
    """Some element's own text is exactly `text` or contains it, as plain text."""
    page.wait_for_function(
        "t => [...document.querySelectorAll('p, td, li, span, div')]"
        ".some(e => e.children.length === 0 ? e.textContent.includes(t)"
        " : [...e.childNodes].filter(n => n.nodeType === 3).map(n => n.textContent)"
        ".join('').includes(t)) || document.body.innerText.includes(t)",
        arg=text,
        timeout=timeout_ms,
    )


def field(page, label: str):
    """A viser text input by its label (the label's `for` names no element there)."""
    row = page.locator(
        f"xpath=//label[normalize-space()='{label}']/ancestor::div[.//input or .//textarea][1]"
    )
    return row.locator("input, textarea").first


def test_no_user_string_runs_as_script_and_each_shows_as_typed(server, browser):
    from lab_records import GOOD

    page = open_viser(browser, server["viser"], 1280, 1000)
    page.get_by_role("tab", name="Identify").click()
    page.get_by_text("Records from a real crane").click()  # open the folder
    # a record name over REST: the tab's text is pushed to every page
    api(server, "/api/sysid/records", {"records": [GOOD], "names": [RECORD]})
    shows_text(page, RECORD)
    # a file name, uploaded in the page itself
    with page.expect_file_chooser() as chooser:
        page.get_by_role("button", name="Add a record (CSV)").click()
    chooser.value.set_files(files=[{"name": FILE, "mimeType": "text/csv", "buffer": GOOD.encode()}])
    shows_text(page, FILE)
    # participant and notes: a session made over REST fills the Study tab's form
    api(server, "/api/study/session", {"protocol": "cbo", "participant": PARTICIPANT,
                                       "blind": False})  # fmt: skip
    api(server, "/api/study/session/notes", {"notes": NOTES}, method="PUT")
    page.get_by_role("tab", name="Study").click()
    page.get_by_role("button", name="New session").wait_for(timeout=20_000)
    page.wait_for_function(
        "v => [...document.querySelectorAll('input')].some(i => i.value === v)",
        arg=PARTICIPANT,
        timeout=20_000,
    )
    page.screenshot(path=str(ARTIFACTS / "escaping_study.png"))
    notes = field(page, "Notes")
    notes.fill(NOTES)
    notes.press("Enter")
    # a design saved under a hostile name, from the Design tab
    page.get_by_role("tab", name="Design").click()
    name = field(page, "name")
    name.fill(DESIGN)
    name.press("Enter")
    page.get_by_role("button", name="Save design").click()
    shows_text(page, f"Saved as {DESIGN}.")
    assert page.evaluate(NO_FLAG)
    saved = [d["name"] for d in api(server, "/api/designs")["designs"]]
    assert DESIGN in saved
    # nothing became an element: no img, iframe or svg came from a payload
    assert (
        page.evaluate(
            "() => document.querySelectorAll('iframe, img[src=x], img[src=y], svg[onload]').length"
        )
        == 0
    )
    leave_as_found(server, page)


def leave_as_found(server, page) -> None:
    """The shared panels as a fresh server has them: the next test, in any order, must
    not meet these strings (the name field, the records, the study form)."""
    from urllib.parse import quote

    name = field(page, "name")
    name.fill("my-design")
    name.press("Enter")
    api(server, f"/api/designs/{quote(DESIGN, safe='')}", method="DELETE")
    page.get_by_role("tab", name="Identify").click()
    page.get_by_role("button", name="Clear records").click()
    page.get_by_text("No records yet.").wait_for(timeout=30_000)
    page.get_by_role("tab", name="Study").click()
    for label, value in (("Participant", "P01"), ("Notes", "")):
        box = field(page, label)
        box.fill(value)
        box.press("Enter")
    page.close()
