"""The report as a document: sections in the thesis' order, each with its text and its
figures, numbered through the document with captions that state the case. The same
sections become summary.md, report.html (figures inline, in their sections) and
report.pdf (one page per section)."""

from __future__ import annotations

import base64
import html
import textwrap
from dataclasses import dataclass, field
from pathlib import Path

from app.figures import plt
from app.report.html import markdown_html

STYLE = ("body{font-family:sans-serif;max-width:1400px;margin:2em auto;padding:0 1em}"
         "table{border-collapse:collapse;font-size:13px}td,th{border:1px solid #ccc;"
         "padding:2px 6px}img{max-width:100%}figure{margin:1.5em 0}"
         "figcaption{font-size:14px;color:#333;max-width:1100px}"
         "section{border-top:1px solid #ddd;margin-top:2em}")  # fmt: skip
A4 = (8.27, 11.69)  # inches, portrait


@dataclass
class Section:
    title: str
    lines: list[str] = field(default_factory=list)  # markdown: text, lists, tables
    figures: list[tuple[str, str]] = field(default_factory=list)  # (file stem, caption)


def numbered(sections: list[Section]) -> list[tuple[Section, list[tuple[int, str, str]]]]:
    """Each section with its figures numbered through the document: (n, stem, caption)."""
    out, n = [], 0
    for s in sections:
        figs = []
        for stem, caption in s.figures:
            n += 1
            figs.append((n, stem, caption))
        out.append((s, figs))
    return out


def write_markdown(out: Path, title: str, intro: list[str], sections: list[Section]) -> Path:
    lines = [f"# {title}", "", *intro]
    for s, figs in numbered(sections):
        lines += ["", f"## {s.title}", "", *s.lines]
        for n, stem, caption in figs:
            lines += ["", f"![Figure {n}]({stem}.png)", "",
                      f"*Figure {n}: {caption}* ({stem}.png, {stem}.svg, {stem}.csv)"]  # fmt: skip
    path = out / "summary.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def write_html(out: Path, title: str, intro: list[str], sections: list[Section]) -> Path:
    """report.html: every section with its figures inline (data URIs), one file."""
    parts = [f"<h1>{html.escape(title)}</h1>", markdown_html("\n".join(intro))]
    for s, figs in numbered(sections):
        body = [f"<h2>{html.escape(s.title)}</h2>", markdown_html("\n".join(s.lines))]
        for n, stem, caption in figs:
            data = base64.b64encode((out / f"{stem}.png").read_bytes()).decode()
            body.append(f'<figure id="figure-{n}"><img alt="{stem}" '
                        f'src="data:image/png;base64,{data}"><figcaption><b>Figure {n}.</b> '
                        f"{html.escape(caption)} <small>({stem}.png, .svg, .csv)</small>"
                        "</figcaption></figure>")  # fmt: skip
        parts.append(f"<section>{''.join(body)}</section>")
    head = f"<meta charset='utf-8'><title>{html.escape(title)}</title><style>{STYLE}</style>"
    page = f"<!doctype html><html><head>{head}</head><body>{''.join(parts)}</body></html>"
    path = out / "report.html"
    path.write_text(page)
    return path


def write_pdf(out: Path, title: str, sections: list[Section]) -> Path:
    """report.pdf, one A4 page per section: its title, its text (tables in a fixed-width
    face) and its figures scaled into the rest of the page, each with its caption.
    matplotlib's own PDF backend: the figures are matplotlib's already, and no other
    dependency is needed."""
    from matplotlib.backends.backend_pdf import PdfPages

    path = out / "report.pdf"
    with PdfPages(path, metadata={"Title": title, "Creator": "dualhoist report"}) as pdf:
        for s, figs in numbered(sections):
            fig = plt.figure(figsize=A4)
            fig.text(0.06, 0.965, s.title, fontsize=12, weight="bold", va="top")
            y = 0.935
            for line in s.lines:
                table = line.startswith("|")
                if table and set(line.replace("|", "").strip()) <= {"-"}:
                    continue  # a markdown table's rule
                text = line if table else textwrap.fill(line, 120)
                size = 5.0 if table else 7.0
                fig.text(0.06, y, text, fontsize=size, va="top",
                         family="monospace" if table else "sans-serif")  # fmt: skip
                y -= (0.0085 if table else 0.013) * (text.count("\n") + 1)
            room = y - 0.03
            for n, stem, caption in figs:
                h = room / len(figs)
                img = plt.imread(out / f"{stem}.png")
                ax = fig.add_axes((0.06, y - h + 0.035, 0.88, h - 0.045))
                ax.imshow(img)
                ax.set_axis_off()
                fig.text(0.06, y - h + 0.03, textwrap.fill(f"Figure {n}: {caption}", 150),
                         fontsize=6, va="top")  # fmt: skip
                y -= h
            pdf.savefig(fig)
            plt.close(fig)
    return path
