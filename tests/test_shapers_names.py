"""shapers' public names are listed three times, for three readers: the lazy map that
`import shapers` loads them by, `__all__` (star imports, linters) and the TYPE_CHECKING
imports (static tools). This holds the three to one list, so a name added to one and
not the others fails here, not in a user's IDE or at a user's first call."""

from __future__ import annotations

import ast
import importlib
import inspect
from pathlib import Path

import shapers

INIT = Path(shapers.__file__)
MODULE_HELPERS = {"annotations", "import_module", "TYPE_CHECKING"}  # __init__'s own imports


def _static_imports() -> dict[str, str]:
    """name -> submodule, from the `if TYPE_CHECKING:` block's `from .x import ...`."""
    tree = ast.parse(INIT.read_text())
    block = next(
        n
        for n in tree.body
        if isinstance(n, ast.If) and getattr(n.test, "id", "") == "TYPE_CHECKING"
    )
    return {
        alias.name: node.module
        for node in block.body
        if isinstance(node, ast.ImportFrom) and node.level == 1
        for alias in node.names
    }


def test_the_lazy_names_all_and_the_static_imports_are_one_list():
    static = _static_imports()
    assert len(set(shapers.__all__)) == len(shapers.__all__)  # none twice
    assert sorted(shapers.__all__) == sorted(static)
    # what dir() offers (the lazy map's names among them) is __all__ and no more
    offered = {
        n
        for n in dir(shapers)
        if not n.startswith("_") and n not in MODULE_HELPERS
        and not inspect.ismodule(getattr(shapers, n))
    }  # fmt: skip
    assert offered == set(shapers.__all__)
    for name, module in static.items():  # each loads from the submodule static tools read
        assert getattr(shapers, name) is getattr(importlib.import_module(f"shapers.{module}"), name)
