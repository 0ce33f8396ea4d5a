"""The report's thesis-vs-ours table and its one-file HTML form (figures embedded), to
hand to a colleague."""

from __future__ import annotations

import base64
import html
from pathlib import Path

from plant import axis_modes, nominal

# Numbers the thesis reports (SPEC: A. Miller, 2015, chapters 1 and 4)
THESIS = {
    "trolley mode (Hz)": 0.41,
    "bridge swing mode (Hz)": 0.38,
    "bridge twist mode (Hz)": 0.45,
    "bridge roll mode (Hz)": 0.79,
    "L-shaped unshaped RA_total, hook 1, mean (m)": 0.49,
    "L-shaped unshaped RA_total, hook 1, SD (m)": 0.13,
    "L-shaped unshaped RA_total, hook 2, mean (m)": 0.55,
    "L-shaped unshaped RA_total, hook 2, SD (m)": 0.15,
    "twist per impulse at R_W = 1 (deg)": 0.0,
    "modal coupling after a single-mode release (%)": 0.0,
}


def ours(res: dict) -> dict[str, float]:
    c = nominal()
    bridge = [m.frequency_hz for m in axis_modes(c, "bridge")]
    ls = res["l_shaped"]
    return {
        "trolley mode (Hz)": axis_modes(c, "trolley")[0].frequency_hz,
        "bridge swing mode (Hz)": bridge[0],
        "bridge twist mode (Hz)": bridge[1],
        "bridge roll mode (Hz)": bridge[2],
        "L-shaped unshaped RA_total, hook 1, mean (m)": ls["unshaped_hook1"][0],
        "L-shaped unshaped RA_total, hook 1, SD (m)": ls["unshaped_hook1"][1],
        "L-shaped unshaped RA_total, hook 2, mean (m)": ls["unshaped_hook2"][0],
        "L-shaped unshaped RA_total, hook 2, SD (m)": ls["unshaped_hook2"][1],
        "twist per impulse at R_W = 1 (deg)": res["modes"]["twist_at_rectangle_deg"],
        "modal coupling after a single-mode release (%)": 100 * res["coupling"]["max_coupling"],
    }


def thesis_table(res: dict) -> list[str]:
    """Markdown rows: each thesis number beside ours and the difference."""
    mine = ours(res)
    lines = ["| quantity | thesis | ours | difference |", "|---|---|---|---|"]
    for k, t in THESIS.items():
        v = mine[k]
        diff = f"{100 * (v - t) / t:+.1f} %" if t else f"{v - t:+.2g}"
        lines.append(f"| {k} | {t:g} | {v:.4g} | {diff} |")
    return lines


def _inline(text: str) -> str:
    out = html.escape(text)
    while out.count("`") >= 2:  # code spans
        out = out.replace("`", "<code>", 1).replace("`", "</code>", 1)
    return out


def markdown_html(md: str) -> str:
    """summary.md as HTML: the headings, lists, tables and paragraphs it is made of."""
    out, table, items = [], [], []

    def flush() -> None:
        if items:
            out.append("<ul>" + "".join(f"<li>{_inline(i)}</li>" for i in items) + "</ul>")
            items.clear()
        if table:
            rows = [r for r in table if not set(r.replace("|", "").strip()) <= {"-"}]
            cells = [[c.strip() for c in r.strip().strip("|").split("|")] for r in rows]
            head = "".join(f"<th>{_inline(c)}</th>" for c in cells[0])
            body = "".join("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in r) + "</tr>"
                           for r in cells[1:])  # fmt: skip
            out.append(f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>")
            table.clear()

    for line in md.splitlines():
        if line.startswith("|"):
            table.append(line)
            continue
        if line.startswith("- "):
            items.append(line[2:])
            continue
        flush()
        if line.startswith("#"):
            level = min(len(line) - len(line.lstrip("#")), 4)
            out.append(f"<h{level}>{_inline(line.lstrip('#').strip())}</h{level}>")
        elif line.strip():
            out.append(f"<p>{_inline(line)}</p>")
    flush()
    return "\n".join(out)


def write_html(out: Path) -> Path:
    """report.html: summary.md and every PNG of the report, embedded (data URIs)."""
    body = markdown_html((out / "summary.md").read_text())
    figures = []
    for png in sorted(out.glob("*.png")):
        data = base64.b64encode(png.read_bytes()).decode()
        figures.append(f'<figure><img alt="{png.stem}" src="data:image/png;base64,{data}">'
                       f"<figcaption>{png.name}</figcaption></figure>")  # fmt: skip
    style = ("body{font-family:sans-serif;max-width:1400px;margin:2em auto;padding:0 1em}"
             "table{border-collapse:collapse;font-size:13px}td,th{border:1px solid #ccc;"
             "padding:2px 6px}img{max-width:100%}figure{margin:2em 0}")  # fmt: skip
    page = (f"<!doctype html><html><head><meta charset='utf-8'><title>dualhoist report</title>"
            f"<style>{style}</style></head><body>{body}<h2>Figures</h2>{''.join(figures)}"
            "</body></html>")  # fmt: skip
    path = out / "report.html"
    path.write_text(page)
    return path
