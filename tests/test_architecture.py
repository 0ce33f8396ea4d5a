"""The layout DESIGN.md promises, walked in the code itself (AST): the live crane has one
face, the CLI is a leaf, plant and shapers import neither each other nor app."""

from __future__ import annotations

import ast
from pathlib import Path

from app.live.runtime import Runtime

ROOT = Path(__file__).resolve().parents[1]
APP = ROOT / "app"
# the owner's parts: reachable from inside app/live only
PARTS = ("pendant", "physics", "follow_live", "channels", "chain", "mode_follow")


def owner_private_names() -> set[str]:
    """Every instance attribute of a live Runtime, and each one's name without the
    underscore unless the class offers that name as a public property or method."""
    fields = set(vars(Runtime()))
    bare = {n.lstrip("_") for n in fields}
    return fields | {n for n in bare if not hasattr(Runtime, n)}


def is_owner(node: ast.expr) -> bool:
    """An expression that names the live crane's owner: rt, runtime, self.rt, x.runtime."""
    text = ast.unparse(node)
    return text.split(".")[-1] in ("rt", "runtime", "_rt", "_runtime", "rt2")


def violations(tree: ast.AST, private: set[str], where: str) -> list[str]:
    bad = []
    for node in ast.walk(tree):
        owned = isinstance(node, ast.Attribute) and is_owner(node.value)
        if owned and (node.attr in private or node.attr.startswith("_")):
            bad.append(f"{where}:{node.lineno} {ast.unparse(node)}")
        mods = []
        if isinstance(node, ast.ImportFrom) and node.module:
            mods = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
        elif isinstance(node, ast.Import):
            mods = [a.name for a in node.names]
        for m in mods:
            if m == "app.cli" or m.startswith("app.cli."):
                bad.append(f"{where}:{node.lineno} imports {m}")
            if any(m == f"app.live.{p}" for p in PARTS):
                bad.append(f"{where}:{node.lineno} imports {m}")
    return bad


def app_files_outside(*folders: str) -> list[Path]:
    skip = [APP / f for f in folders]
    return [p for p in APP.rglob("*.py") if not any(p.is_relative_to(s) for s in skip)]


def test_the_owner_hands_out_no_mutable_field():
    """Every field of the live crane is private; its state is read through properties,
    methods and typed values."""
    public = [n for n in vars(Runtime()) if not n.startswith("_")]
    assert public == []


def test_nothing_outside_app_live_touches_the_owners_parts_or_imports_the_cli():
    private = owner_private_names()
    assert {"_pendant", "pendant", "follower", "sim", "channels", "_lock"} <= private
    assert "config" not in private and "history" not in private  # public reads
    bad = []
    for path in app_files_outside("live", "cli"):
        bad += violations(ast.parse(path.read_text()), private, str(path.relative_to(ROOT)))
    assert bad == []


def test_the_walk_catches_a_press_that_bypasses_the_owner():
    """Break it on purpose: one `rt.pendant.press` in a router, one CLI import, one
    private part imported: each is found."""
    private = owner_private_names()
    src = (ROOT / "app/api/pendant.py").read_text()
    broken = src.replace("rt.press(", "rt.pendant.press(", 1)
    assert broken != src
    found = violations(ast.parse(broken), private, "api/pendant.py")
    assert any("rt.pendant" in b for b in found)
    assert violations(ast.parse("from app.cli.shaper import read_spec"), private, "x")
    assert violations(ast.parse("from app.live import pendant"), private, "x")
    assert violations(ast.parse("self.rt._lock.acquire()"), private, "x")
    assert violations(ast.parse("x = request.app.state.runtime.follower"), private, "x")


def test_no_module_outside_app_live_reads_another_objects_private_fields():
    """`x._y` only on self or cls (argparse._SubParsersAction is the library's own name)."""
    bad = []
    for path in app_files_outside("live"):
        for node in ast.walk(ast.parse(path.read_text())):
            if not isinstance(node, ast.Attribute) or not node.attr.startswith("_"):
                continue
            if node.attr.startswith("__"):
                continue
            owner = node.value.id if isinstance(node.value, ast.Name) else None
            if owner not in ("self", "cls", "argparse"):
                bad.append(f"{path.relative_to(ROOT)}:{node.lineno} {ast.unparse(node)}")
    assert bad == []


def test_plant_and_shapers_import_neither_each_other_nor_app():
    for pkg, banned in (("plant", ("shapers", "app")), ("shapers", ("plant", "app"))):
        for path in (ROOT / pkg).rglob("*.py"):
            for node in ast.walk(ast.parse(path.read_text())):
                names = []
                if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                    names = [node.module]
                elif isinstance(node, ast.Import):
                    names = [a.name for a in node.names]
                for n in names:
                    assert n.split(".")[0] not in banned, f"{path}: imports {n}"
