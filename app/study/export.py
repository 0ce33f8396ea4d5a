"""CSV export of trials and events, safe to open in a spreadsheet."""

from __future__ import annotations

import csv
import json

# A cell starting with one of these is a formula to a spreadsheet (OWASP CSV injection)
FORMULA_START = ("=", "+", "-", "@", "\t", "\r")


def csv_cell(value: object) -> object:
    """Nested values as JSON; text that a spreadsheet would run as a formula gets a
    leading apostrophe. Numbers stay numbers (a negative number is not text)."""
    if isinstance(value, dict | list):
        value = json.dumps(value)
    if isinstance(value, str) and value.startswith(FORMULA_START):
        return "'" + value
    return value


def write_csv(path_or_file, rows: list[dict]) -> None:
    """Rows of dicts as CSV (nested values as JSON, formula cells escaped)."""
    if isinstance(path_or_file, str):
        with open(path_or_file, "w", newline="") as f:
            write_csv(f, rows)
        return
    cols = list(rows[0]) if rows else []
    w = csv.writer(path_or_file)
    w.writerow(cols)
    for r in rows:
        w.writerow([csv_cell(r[c]) for c in cols])
