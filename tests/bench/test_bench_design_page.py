"""Design tab redraws as a user sees them (issue 29): in chromium, on a real
`dualhoist serve`, from the input event that carries a new frequency (the page's own
clock) to the animation frame whose chart holds the new curve, with one other process keeping a core
busy. Playwright's own fill-to-wait time is shown beside it, not judged. Then the export
from the command line, whole commands."""

from __future__ import annotations

import multiprocessing as mp
import shutil
import statistics
import subprocess
import sys
import time

import pytest
from conftest import ROOT, readme_row, table
from serving import start_serve, stop_serve

TITLE = "residual vibration (%) vs frequency"
GOALS_S = {"ZV": None, "SI": 0.200, "SMA": 1.0}  # issue 29's targets (ZV has none)
EDITS = 7


def _spin() -> None:  # the other busy process of the "2-core machine"
    while True:
        pass


def _chart(expr: str) -> str:
    return (
        "(() => { const r = (window.__viserTestpoints || {}).uplots || {};"
        " const c = Object.values(r).map(x => x.chart)"
        f".find(c => c.root.querySelector('.u-title')?.textContent === {TITLE!r});"
        f" return c ? ({expr}) : null; }})()"
    )


CURVE = _chart("Array.from(c.data[1]).join(',')")


def _redraw_s(page, value: str) -> tuple[float, float]:
    """A new f1 typed in (viser sends a text field's value on each input event: the
    design starts there, Enter adds nothing), then wait, each animation frame, for the
    design curve to change.

    (in the page, Playwright's) seconds: the page's own clock from the input event it
    received to the frame whose chart holds the new curve (what a user sees), and the
    harness' clock around fill() and the wait (which adds Playwright's actionability
    checks and round trips to the browser, which a user does not see).
    """
    before = page.evaluate(CURVE)
    box = page.get_by_label("f1 (Hz)")
    page.evaluate(
        "() => document.addEventListener('input', () => {"
        " window.__input = performance.now(); }, {capture: true, once: true})"
    )
    t0 = time.perf_counter()
    box.fill(value)
    # the frame with a new curve whose summary names the typed frequency in its spec: a
    # late draw of an earlier edit's design is not this edit's redraw
    seen = page.wait_for_function(
        "([b, f]) => { const d = " + CURVE + "; return d !== null && d !== b"
        " && !/^(0,)*0$/.test(d)"
        " && new RegExp('spec: [^\\n]*[:,+]' + f.replace('.', '[.]') + '(?![0-9])')"
        ".test(document.body.innerText) && performance.now(); }",
        arg=[before, repr(float(value))], polling="raf", timeout=60000,  # as specs write it
    ).json_value()  # fmt: skip
    wall = time.perf_counter() - t0
    return (seen - page.evaluate("() => window.__input")) / 1e3, wall


def test_bench_design_tab_redraws_in_chromium(tmp_path):
    from playwright.sync_api import sync_playwright

    chromium = shutil.which("chromium")
    if chromium is None:
        pytest.skip("chromium not installed (.ci/run installs it)")
    proc, urls = start_serve(tmp_path / "data")
    spinner = mp.get_context("spawn").Process(target=_spin, daemon=True)
    pw = sync_playwright().start()
    try:
        browser = pw.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1280, "height": 900})
        page.goto(urls["viser"])
        page.get_by_role("tab", name="Design").click()
        page.wait_for_function(_chart("c.data[1].some(v => v > 0)"), timeout=60000)
        spinner.start()
        rows, verdicts, harness_all = [], [], []
        for i, label in enumerate(GOALS_S):
            page.get_by_label("Shaper", exact=True).first.click()
            page.get_by_role("option", name=label, exact=True).click()
            _redraw_s(page, "0.3852")  # the type's first design (and a warm child)
            # values no design of this type has had (the server keeps its last designs:
            # a value typed again would be a cache hit, not a redraw): each type its own
            # run, none of them the warm-up's or the previous type's last value
            base = 0.3700 + 0.01 * i
            both = [_redraw_s(page, f"{base + 0.001 * k:.4f}") for k in range(EDITS)]
            times = [seen for seen, _ in both]
            med = statistics.median(times)
            goal = GOALS_S[label]
            verdict = (
                ""
                if goal is None
                else (f" (goal {1e3 * goal:.0f} ms: {'met' if med <= goal else 'MISSED'})")
            )
            harness = statistics.median(w for _, w in both)
            rows.append([label, f"{1e3 * med:.0f} ms", f"{1e3 * min(times):.0f} ms",
                         f"{1e3 * max(times):.0f} ms", f"{1e3 * harness:.0f} ms",
                         verdict.strip(" ()")])  # fmt: skip
            verdicts.append(f"{label} {1e3 * med:.0f} ms{verdict}")
            harness_all.append(f"{label} {1e3 * harness:.0f} ms")
        browser.close()
    finally:
        if spinner.is_alive():
            spinner.kill()
        pw.stop()
        stop_serve(proc)
    table("Design tab in chromium, the page's input event -> the frame with the new curve"
          " (one core kept busy)",
          ["design", "median", "best", "worst", "Playwright's fill -> wait", "goal"],
          rows)  # fmt: skip
    readme_row(
        "Design tab redraw in chromium, the page's input event -> the frame with the"
        " new curve, a core busy: median",
        ", ".join(verdicts) + f" (Playwright's fill -> wait: {', '.join(harness_all)})",
    )


def _cli_s(*args: str) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "app.cli", *args], cwd=ROOT, check=True,
                   capture_output=True)  # fmt: skip
    return time.perf_counter() - t0


def test_bench_shaper_export_cli(tmp_path):
    zv = "zv:0.3842,0.4538,0.7959"
    cases = [
        ("ZV, 3 modes, 10 ms, st", [zv, "--cycle-ms", "10", "--format", "st"]),
        ("ZV, 3 modes, 4 ms, c", [zv, "--cycle-ms", "4", "--format", "c",
                                  "--out", str(tmp_path / "bridge")]),
        ("SI, 3 ranges, 20 ms, json", ["si:0.3842,0.4538,0.7959", "--cycle-ms", "20"]),
    ]  # fmt: skip
    rows = []
    for label, args in cases:
        times = [_cli_s("shaper", "export", *args) for _ in range(3)]
        rows.append([label, f"{min(times):.2f} s", f"{max(times):.2f} s"])
    table("dualhoist shaper export, whole command", ["export", "best", "worst"], rows)
    readme_row("dualhoist shaper export, whole command: ZV st / ZV c / SI json (best of 3)",
               " / ".join(r[1] for r in rows))  # fmt: skip


def test_bench_an_applied_design_reaches_another_page(tmp_path):
    """Issue 32: page A applies a design; how soon page B's Drive tab shows it (goal
    200 ms), from the click on A to B's text, both pages in one chromium (each renders
    its 3D scene with software WebGL: B sees the text at its next frame)."""
    from playwright.sync_api import sync_playwright

    chromium = shutil.which("chromium")
    if chromium is None:
        pytest.skip("chromium not installed (.ci/run installs it)")
    proc, urls = start_serve(tmp_path / "data")
    pw = sync_playwright().start()
    times = []
    try:
        browser = pw.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
        a, b = (browser.new_page(viewport={"width": 1280, "height": 900}) for _ in range(2))
        for page in (a, b):
            page.goto(urls["viser"])
            page.get_by_role("button", name="Bridge +x").wait_for(timeout=60000)
        a.get_by_role("tab", name="Design").click()
        b.get_by_text("bridge: on").wait_for(timeout=60000)
        for label in ("ZVD", "ZV", "ZVD", "ZV", "ZVD", "ZV", "ZVD"):
            a.get_by_label("Shaper", exact=True).first.click()
            a.get_by_role("option", name=label, exact=True).click()
            a.wait_for_function(  # A's own summary: its design is done
                "(l) => new RegExp('(^|[^A-Za-z])' + l + ': [0-9]+ impulses')"
                ".test(document.body.innerText)",
                arg=label, timeout=60000,
            )  # fmt: skip
            # from the click as the page took it (A's clock) to B showing it (B's: one
            # machine, one clock), not from Playwright's call, which first waits frames
            # for the button to be stable
            a.evaluate(
                "() => document.addEventListener('click', () => {"
                " window.__clicked = Date.now(); }, {capture: true, once: true})"
            )
            a.get_by_role("button", name="Apply to live axis").click()
            seen = b.wait_for_function(
                "(l) => new RegExp('bridge: on: ' + l + '[^d]', 'i')"
                ".test(document.body.innerText) && Date.now()",
                arg=label.lower(), polling="raf", timeout=60000,
            ).json_value()  # fmt: skip
            times.append((seen - a.evaluate("() => window.__clicked")) / 1e3)
        browser.close()
    finally:
        pw.stop()
        stop_serve(proc)
    med = statistics.median(times)
    verdict = "met" if med <= 0.2 else "MISSED"
    table(
        "a design applied on page A, shown on page B's Drive tab",
        ["median", "best", "worst"],
        [[f"{1e3 * med:.0f} ms", f"{1e3 * min(times):.0f} ms", f"{1e3 * max(times):.0f} ms"]],
    )
    readme_row("design applied on page A -> shown on page B, chromium: median (best-worst)",
               f"{1e3 * med:.0f} ms ({1e3 * min(times):.0f}-{1e3 * max(times):.0f} ms)"
               f" (goal 200 ms: {verdict})")  # fmt: skip
