"""The README's speed table comes from `make bench`: the writer replaces rows by name, and
every row in the README is one a benchmark writes (no figure typed by hand)."""

import ast
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parent / "bench"
README = BENCH.parents[1] / "README.md"


@pytest.fixture
def table_module(monkeypatch):
    monkeypatch.syspath_prepend(str(BENCH))
    import readme_table

    return readme_table


def test_writer_replaces_rows_by_name_and_keeps_the_rest(table_module):
    t = table_module
    text = (
        f"intro\n{t.START}\n| what | measured |\n|---|---|\n| a | 1 s |\n| b | 2 s |\n{t.END}\nend"
    )
    out = t.update(text, {"b": "3 s", "c": "4 s"})
    assert t.parse_rows(out) == {"a": "1 s", "b": "3 s", "c": "4 s"}
    assert out.startswith("intro\n") and out.endswith("\nend")
    assert t.update(out, {"b": "3 s"}) == out  # idempotent
    with pytest.raises(ValueError):
        t.update("no markers here", {"a": "1"})


def bench_rows() -> set[str]:
    """Every `what` a benchmark passes to readme_row (literal first arguments)."""
    out = set()
    for path in BENCH.glob("test_*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if (
                isinstance(node, ast.Call)
                and getattr(node.func, "id", "") == "readme_row"
                and node.args
            ):
                arg = node.args[0]
                if isinstance(arg, ast.Constant):
                    out.add(arg.value)
                elif isinstance(arg, ast.Name):  # a variable holding a literal
                    for a in ast.walk(ast.parse(path.read_text())):
                        if isinstance(a, ast.Assign) and getattr(a.targets[0], "id", "") == arg.id:
                            out.add(a.value.value)
    return out


def test_every_readme_row_is_written_by_a_benchmark(table_module):
    rows = table_module.parse_rows(README.read_text())
    assert rows, "the README speed table is empty: run make bench"
    assert set(rows) <= bench_rows()
