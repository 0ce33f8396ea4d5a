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
    # a document: each figure inside its section, under the section's heading, with a
    # numbered caption that states its case; numbered in order through the document
    placed = page.evaluate(
        "Array.from(document.images).map(i => { const f = i.closest('figure');"
        " const s = i.closest('section'); return [i.alt, s ? s.querySelector('h2').textContent"
        " : null, f ? f.querySelector('figcaption').textContent : null]; })"
    )
    page.close()
    assert all(section and caption for _, section, caption in placed), placed
    numbers = [int(caption.split(".")[0].removeprefix("Figure ")) for _, _, caption in placed]
    assert numbers == list(range(1, len(placed) + 1))
    where = {alt: section for alt, section, _ in placed}
    assert "Fig. 4.1" in dict((a, c) for a, _, c in placed)["time_responses"]
    assert where["l_shaped"].startswith("L-shaped moves")
    assert where["shaper_factors"].startswith("Total shaper factors")
    assert all(len(c) > 60 for _, _, c in placed)  # a caption that states the case
