"""Issue 18 in a real browser: the Design tab's sensitivity plot as the page draws it.

The page's own uPlot (viser registers each chart under window.__viserTestpoints) is read
for its size and data; the numbers it must show are computed here from the design's
impulses (the residual-vibration sum) or from the request.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import page_plots as plots
import pytest
from conftest import ARTIFACTS, api, open_viser

pytestmark = pytest.mark.e2e

TITLE = "residual vibration (%) vs frequency"


@pytest.fixture
def design_page(server, module_browser):
    """A fresh viser page on its Design tab, the panel back at a ZV over the plant's
    modes (one chromium for the module; a page per test, so no test sees another's)."""
    page = open_viser(module_browser, server["viser"], 1280, 900)
    page.get_by_role("tab", name="Design").click()
    pick(page, "Shaper", "ZV")
    yield page
    page.close()


def pick(page, label: str, option: str) -> None:
    """A Mantine select: open it, pick the option (the option list is a portal)."""
    page.get_by_label(label, exact=True).first.click()
    page.get_by_role("option", name=option, exact=True).click()


def chart(page, expr: str, js_arg=None):
    return plots.evaluate(page, TITLE, expr, js_arg)


def wait_chart(page, cond: str, timeout_ms: float = 30000) -> None:
    plots.wait(page, TITLE, cond, timeout_ms)


def series(page, label: str) -> np.ndarray:
    return plots.series(page, TITLE, label)


def until(server, pred, timeout: float = 30.0) -> dict:
    """The design panel's state once `pred` holds of it (polled over REST)."""
    deadline = time.time() + timeout
    state = api(server, "/api/design/panel")
    while not pred(state) and time.time() < deadline:
        time.sleep(0.1)
        state = api(server, "/api/design/panel")
    return state


def residual_pct(times, amps, f) -> np.ndarray:
    """Undamped residual vibration of an impulse sequence, in percent (the closed sum)."""
    w = 2 * np.pi * np.asarray(f)[:, None]
    z = np.asarray(amps) * np.exp(1j * w * np.asarray(times))
    return 100 * np.abs(z.sum(axis=1)) / abs(np.sum(amps))


def test_the_sensitivity_canvas_has_width_after_load_and_after_a_tab_switch(design_page):
    page = design_page
    width = "c.width > 100 && c.root.querySelector('canvas').getBoundingClientRect().width > 100"
    wait_chart(page, width)
    page.get_by_role("tab", name="Drive").click()
    page.get_by_role("tab", name="Design").click()
    wait_chart(page, width, timeout_ms=5000)
    size = chart(page, "[c.width, c.height, c.root.getBoundingClientRect().width]")
    assert size[0] > 100 and size[1] > 50
    assert size[0] <= size[2]  # inside its panel, not overflowing it
    page.screenshot(path=str(ARTIFACTS / "design_tab.png"))


def test_an_si_design_shows_its_vtol_line_and_shaded_bands(server, design_page):
    page = design_page
    pick(page, "Shaper", "SI")
    band_drawn = "c.data[c.series.findIndex(s => s.label === 'SI bands')].some(v => v > 0)"
    wait_chart(page, band_drawn)
    state = api(server, "/api/design/panel")
    assert state["request"]["type"] == "si"
    vtol_pct = 100 * state["request"]["vtol"]
    f = series(page, "f (Hz)")
    assert np.allclose(series(page, "V_tol %"), vtol_pct)
    band = series(page, "SI bands")
    inside = band > 0
    design = series(page, "design %")
    assert np.allclose(band[inside], max(100.0, design.max()))  # the whole height
    # the shading sits where the design's impulses keep V under V_tol (the closed sum)
    r = state["result"]
    v = residual_pct(r["times"], r["amplitudes"], f[inside])
    assert np.all(v <= vtol_pct + 0.01)
    for lo, hi, _ in r["ranges"]:  # and covers each SI range the design reports
        assert np.all(inside[(f >= lo) & (f <= hi)])
    five = series(page, "5 % band") > 0
    assert five.any() and np.all(residual_pct(r["times"], r["amplitudes"], f[five]) <= 5.01)
    # each of the bridge's modes is a spike named by its shape, reaching the curves' top
    # (no line along zero: fill only); the legend shows no "value" for a spike or a band
    modes = api(server, "/api/modes")["modes"]
    labels = chart(page, "c.series.map(s => s.label)")
    named = [lab for lab in labels if lab.split()[0] in ("swing", "twist", "roll")]
    assert len(named) == 3
    for lab in named:
        spike = series(page, lab)
        hz = float(lab.split()[1])
        assert spike.max() >= design.max() and abs(f[np.argmax(spike)] - hz) < 0.006
        assert min(abs(m["frequency_hz"] - hz) for m in modes) < 5e-4
    hidden = chart(page, "Array.from(c.root.querySelectorAll('.u-legend tr')).filter(r =>"
                         " getComputedStyle(r.querySelector('.u-value') || r).display === 'none'"
                         " || getComputedStyle(r).display === 'none').map(r =>"
                         " r.querySelector('.u-label').textContent)")  # fmt: skip
    assert set(named) | {"SI bands", "5 % band"} <= set(hidden)
    assert "design %" not in hidden and "V_tol %" not in hidden
    page.screenshot(path=str(ARTIFACTS / "design_si_bands.png"))


def test_an_infeasible_design_blanks_the_curve(server, design_page):
    page = design_page
    pick(page, "Shaper", "SI")
    wait_chart(page, "c.data[1].some(v => v > 0)")
    labels = ("vtol (%)", "insensitivity (%)")
    before = {label: page.get_by_label(label).input_value() for label in labels}
    try:
        for label, value in zip(labels, ("0.1", "30")):
            box = page.get_by_label(label)
            box.fill(value)
            box.press("Enter")
        page.get_by_text("Cannot design this").wait_for(timeout=60000)
        wait_chart(page, "c.data.slice(1).every(s => Array.from(s).every(v => v === 0))")
        assert api(server, "/api/design/panel")["result"] is None
    finally:  # the panel is shared by every page: leave it designable for the next test
        for label, value in before.items():
            box = page.get_by_label(label)
            box.fill(value)
            box.press("Enter")
        wait_chart(page, "c.data[1].some(v => v > 0)")


def test_a_frequency_typed_with_four_decimals_is_designed_as_typed(server, design_page):
    page = design_page
    f1 = page.get_by_label("f1 (Hz)")
    # away from the prefill first: the bridge's own first mode rounds to 0.3842 Hz
    f1.fill("0.5")
    f1.press("Enter")
    until(server, lambda st: st["request"]["modes"][0]["frequency_hz"] == 0.5)
    f1.fill("0.3842")
    f1.press("Enter")
    state = until(
        server,
        lambda st: (
            st["request"]["modes"][0]["frequency_hz"] == 0.3842
            and st["drawn_generation"] >= st["generation"]
        ),
    )
    m = state["request"]["modes"][0]
    assert m["frequency_hz"] == 0.3842
    # a ZV's half-period delay at 0.3842 Hz (with the row's damping) is among the
    # convolved design's impulse times; 0.384 Hz would put it 0.0014 s later
    half = 1 / (2 * 0.3842 * np.sqrt(1 - m["damping_ratio"] ** 2))
    times = np.array(state["result"]["times"])
    assert np.min(np.abs(times - half)) < 1e-6
    assert page.get_by_label("f1 (Hz)").input_value() == "0.3842"


def test_the_log_frequency_option_redraws_on_a_log_axis(design_page):
    page = design_page
    wait_chart(page, "c.data[1].some(v => v > 0)")
    page.get_by_label("log frequency axis").check()
    # ... and drawn on it (the scale's range comes with the next draw)
    wait_chart(page, "c.scales.x.distr === 3 && c.data[0][0] > 0"
                     " && Number.isFinite(c.valToPos(1, 'x'))")  # fmt: skip
    f = series(page, "f (Hz)")
    # decades equally spaced on screen: the pixel position of 0.1, 1 and 10 Hz would be
    # linear in log10(f); here 0.1 -> 1 Hz and 1 -> f_max span pixels in log ratio
    x = [chart(page, "c.valToPos(arg, 'x')", v) for v in (0.1, 1.0, f[-1])]
    assert (x[2] - x[1]) / (x[1] - x[0]) == pytest.approx(np.log10(f[-1]), rel=0.02)
    page.get_by_label("log frequency axis").uncheck()
    wait_chart(page, "c.scales.x.distr === 1")


def test_the_cursor_reads_out_f_and_v_under_the_mouse(server, design_page):
    """Hovering the curve shows (f, V) in the legend: the f under the mouse, and the
    design's V there (the closed residual sum of its impulses)."""
    page = design_page
    wait_chart(page, "c.data[1].some(v => v > 0)")
    state = until(server, lambda st: st["drawn_generation"] >= st["generation"])
    over = chart(page, "(() => { const b = c.over.getBoundingClientRect();"
                       " return [b.left, b.top, b.width, b.height]; })()")  # fmt: skip
    page.mouse.move(over[0] + 0.37 * over[2], over[1] + 0.5 * over[3])
    wait_chart(page, "c.cursor.idx != null")
    idx, values = chart(page, "[c.cursor.idx, Array.from(c.root.querySelectorAll("
                              "'.u-legend .u-value')).map(e => e.textContent)]")  # fmt: skip
    f = series(page, "f (Hz)")[idx]
    assert float(values[0]) == pytest.approx(f, abs=1e-3)
    assert f == pytest.approx(0.37 * chart(page, "c.scales.x.max"), abs=0.02)
    r = state["result"]
    v = residual_pct(r["times"], r["amplitudes"], [f])[0]
    assert float(values[1].rstrip("%")) == pytest.approx(v, abs=0.01)


def test_recommend_draws_every_candidate_with_its_legend_and_the_best_bold(server, design_page):
    """Issue 29: the comparison plot. Every candidate is a line whose legend reads its
    impulses, duration, worst V and BCB residual (read here from its impulses, the
    residual sum and REST's own run), and the recommended one, the shortest holding V_tol
    over every band (found here), is the bold one."""
    page = design_page
    page.get_by_text("Recommend", exact=True).first.click()  # open the folder
    page.get_by_role("button", name="Recommend", exact=True).click()
    title = "every candidate: V (%) over the bands"
    plots.wait(page, title, "c.series.some(s => s.label.includes('worst V'))", 120000)
    labels = plots.evaluate(page, title, "Array.from(c.root.querySelectorAll("
                            "'.u-legend .u-label')).map(e => [e.textContent,"
                            " getComputedStyle(e).fontWeight])")  # fmt: skip
    out = api(server, "/api/design/recommend", {"axis": "bridge", "uncertainty": 0.1,
                                                "vtol": 0.05})  # fmt: skip
    shown = {text.split(",")[0]: (text, weight) for text, weight in labels}

    def worst(c) -> float:
        return max(float(np.max(residual_pct(c["times"], c["amplitudes"],
                                             np.linspace(lo, hi, 1001)))) / 100
                   for lo, hi in out["bands_hz"])  # fmt: skip

    ok = [c for c in out["candidates"] if "error" not in c]
    assert len(ok) >= 4
    holding = [c for c in ok if worst(c) <= 0.0501]
    best = min(holding, key=lambda c: c["times"][-1])
    for c in ok:
        label = {"zv": "ZV", "zvd": "ZVD", "ei": "EI", "ei2": "2-hump EI", "ei3": "3-hump EI",
                 "si": "SI"}[c["type"]]  # fmt: skip
        text, weight = shown[label]
        assert f"{len(c['times'])} imp, {c['times'][-1]:.2f} s, " in text
        assert f"worst V {100 * worst(c):.1f} %" in text
        assert f"BCB residual {1e3 * c['residual_pp_m']:.2g} mm" in text
        assert (int(weight) >= 700) == (c is best), (text, weight)
    # drawn over the bands' own frequencies (not the page's 0-100 default)
    span = plots.evaluate(page, title, "[c.scales.x.min, c.scales.x.max, c.data[0][0],"
                          " c.data[0][c.data[0].length - 1]]")  # fmt: skip
    assert span[0] == pytest.approx(span[2], rel=1e-6) and span[1] == pytest.approx(span[3])
    assert (
        span[2]
        < min(lo for lo, _ in out["bands_hz"])
        < max(hi for _, hi in out["bands_hz"])
        < span[3]
    )
    page.get_by_text("every candidate: V (%) over the bands").scroll_into_view_if_needed()
    page.screenshot(path=str(ARTIFACTS / "design_recommend.png"))


def test_the_overlay_is_an_unshaped_runs_spectrum_peaking_at_a_plant_mode(server, design_page):
    """An unshaped bridge move on the server's crane, recorded as a lab's camera would
    (25 Hz, degrees), uploaded in the Identify tab: the Design tab overlays its spectrum
    on its own right-hand axis, and the peak sits at one of the crane's bridge modes."""
    from plant import CraneConfig, axis_modes, simulate_move

    c = CraneConfig.from_dict(api(server, "/api/config"))
    r = simulate_move(c, bridge=1.0, duration=60.0)
    tr = r.trajectory
    t = np.arange(r.command_end_s, tr.t[-1], 1 / 25)
    seen = tr.angles(c.suspension_height)
    ang = {k: np.degrees(np.interp(t, tr.t, seen[k])) for k in ("phi_1", "phi_2")}
    csv = "t,phi_1,phi_2\n" + "".join(f"{x - t[0]:.4f},{a:.5f},{b:.5f}\n"
                                     for x, a, b in zip(t, ang["phi_1"], ang["phi_2"]))  # fmt: skip
    page = design_page
    page.get_by_role("tab", name="Identify").click()
    folder = page.get_by_text("Records from a real crane")
    folder.wait_for(timeout=30000)  # the tab drawn, its folders with it
    button = page.get_by_role("button", name="Add a record (CSV)")
    if not button.is_visible():  # the folder opens on a click (a second one would close it)
        folder.click()
    button.wait_for(timeout=30000)
    # the button's own hidden file input (viser names it after the button): no wait on a
    # file-chooser event, which a loaded page has been seen to miss
    page.locator(f"#file_upload_{button.get_attribute('id')}").set_input_files(
        files=[{"name": "unshaped.csv", "mimeType": "text/csv", "buffer": csv.encode()}]
    )
    try:
        page.get_by_text("(unshaped.csv)").wait_for(timeout=60000)
        page.get_by_role("tab", name="Design").click()
        label = "unshaped run % of peak"
        wait_chart(page, f"c.series.some(s => s.label === {label!r} && s.show)"
                         " && c.axes.length === 3")  # fmt: skip
        spec, f = series(page, label), series(page, "f (Hz)")
    finally:  # the server is shared: the next test's records start from none
        page.get_by_role("tab", name="Identify").click()
        page.get_by_role("button", name="Clear records").click()
        page.get_by_text("No records yet.").wait_for(timeout=10000)
    peak = f[np.argmax(spec)]
    bridge = [m.frequency_hz for m in axis_modes(c, "bridge")]
    assert min(abs(peak - hz) for hz in bridge) <= 0.01, (peak, bridge)


def test_export_for_a_controller_downloads_the_digitized_design(server, design_page):
    """The Export button: the panel's design on a 10 ms cycle as a JSON table. Its weights
    keep unit gain and leave no vibration at any design mode (the residual sum of the
    downloaded table itself)."""
    import json

    page = design_page
    wait_chart(page, "c.data[1].some(v => v > 0)")
    state = until(server, lambda st: st["drawn_generation"] >= st["generation"])
    pick(page, "controller format", "JSON table")
    box = page.get_by_label("cycle (ms)")
    box.fill("10")
    box.press("Enter")
    with page.expect_download(timeout=60000) as dl:
        page.get_by_role("button", name="Export for a controller").click()
    table = json.loads(Path(dl.value.path()).read_text())
    assert table["design"] == state["result"]["spec"] and table["cycle_s"] == 0.01
    d, w = np.asarray(table["delays"]), np.asarray(table["weights"])
    assert w.sum() == pytest.approx(1.0, abs=1e-12)
    for m in state["request"]["modes"]:
        wd = 2 * np.pi * m["frequency_hz"] * np.sqrt(1 - m["damping_ratio"] ** 2)
        decay = np.exp(2 * np.pi * m["frequency_hz"] * m["damping_ratio"] * 0.01 * d)
        left = abs(np.sum(w * decay * np.exp(1j * wd * 0.01 * d))) / np.sum(w * decay)
        assert left < 1e-9, (m, left)
