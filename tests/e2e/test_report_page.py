"""Issue 19: report.html, the report in one file, opens in chromium with every figure."""


def test_report_html_opens_with_every_figure_loaded(report_quick, browser):
    tmp_path, _ = report_quick  # the run's one `report --quick` (tests/conftest.py)
    pngs = sorted(x.stem for x in tmp_path.glob("*.png"))
    assert len(pngs) >= 10
    page = browser.new_page()
    page.goto((tmp_path / "report.html").as_uri())
    page.wait_for_function("Array.from(document.images).every(i => i.complete)")
    loaded = page.evaluate(
        "Array.from(document.images).map(i => [i.alt, i.naturalWidth, i.naturalHeight])"
    )
    assert sorted(a for a, _, _ in loaded) == pngs  # every figure, each once
    assert all(w > 100 and h > 100 for _, w, h in loaded), loaded  # none broken
    # self-contained: every figure travels inside the file
    assert page.evaluate("Array.from(document.images).every(i => i.src.startsWith('data:'))")
    assert "The thesis beside ours" in page.inner_text("body")
    assert page.locator("table").count() >= 3
    page.close()
