"""The report's one-file HTML form (figures embedded), to hand to a colleague."""

from __future__ import annotations

import base64
import html
from pathlib import Path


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
