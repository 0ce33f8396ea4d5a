"""The README's speed table, written by `make bench` (no figure typed by hand).

Benchmarks call conftest.readme_row(what, measured); at the end of the session the rows
replace the lines of the same `what` between the two markers in README.md. Rows of
benchmarks that did not run this time keep their last measured value.
"""

from __future__ import annotations

from pathlib import Path

README = Path(__file__).resolve().parents[2] / "README.md"
START = "<!-- bench table: written by `make bench` (tests/bench/readme_table.py) -->"
END = "<!-- end of bench table -->"
HEADER = ["| what | measured |", "|---|---|"]


def parse_rows(text: str) -> dict[str, str]:
    """{what: measured} of the table between the markers."""
    body = text.split(START, 1)[1].split(END, 1)[0]
    rows = {}
    for line in body.strip().splitlines()[2:]:
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 2:
            rows[cells[0]] = cells[1]
    return rows


def update(text: str, measured: dict[str, str]) -> str:
    """text with the table's rows replaced (same what) or appended (new what)."""
    if START not in text or END not in text:
        raise ValueError("README.md lacks the bench table markers")
    rows = parse_rows(text)
    rows.update(measured)
    for what, value in rows.items():
        if "|" in what or "|" in value:
            raise ValueError(f"a table cell may not contain '|': {what!r}")
    table = "\n".join([*HEADER, *(f"| {w} | {v} |" for w, v in rows.items())])
    head, rest = text.split(START, 1)
    tail = rest.split(END, 1)[1]
    return f"{head}{START}\n{table}\n{END}{tail}"


def write(measured: dict[str, str], path: Path = README) -> None:
    path.write_text(update(path.read_text(), measured))
