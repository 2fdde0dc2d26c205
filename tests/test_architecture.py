"""The shape of the package, checked from its source: imports flow one way (no circles, no import
up the layers), and no file, class or Rust `impl` block grows past the size limits.

Every ``import`` statement counts, including the ones inside functions; only those under
``if TYPE_CHECKING:`` are left out (they never run). Importing ``a.b.c`` also imports the packages
``a.b`` and ``a`` (their ``__init__`` runs first), so those count as well, except the importer's own
ancestor packages, which are already being imported when it runs.
"""

from __future__ import annotations

import ast
import re
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "python" / "sdaas_fast"
RUST = ROOT / "rust"
MAX_FILE_LINES = 1000
MAX_BLOCK_LINES = 400

# Lowest first. A module may import its own layer or a lower one, never a higher one.
LAYERS: list[tuple[str, ...]] = [
    ("sdaas_fast._core", "sdaas_fast._types", "sdaas_fast._version", "sdaas_fast.errors",
     "sdaas_fast._input", "sdaas_fast._geo", "sdaas_fast._moved", "sdaas_fast._atomic",
     "sdaas_fast._executor"),
    ("sdaas_fast.wind", "sdaas_fast.energy"),
    ("sdaas_fast.skyway",),
    ("sdaas_fast.selection", "sdaas_fast.routing", "sdaas_fast.io"),
    ("sdaas_fast.datasets",),
    ("sdaas_fast.reference", "sdaas_fast.experiments", "sdaas_fast.plot", "sdaas_fast.scenarios"),
    ("sdaas_fast.cli",),
    ("sdaas_fast", "sdaas_fast.__main__"),
]

if not PKG.is_dir():  # pragma: no cover - tests run against an installed wheel
    pytest.skip("no source tree", allow_module_level=True)


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PKG.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(PKG.rglob("*.py"))}


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _import_nodes(tree: ast.AST) -> Iterator[ast.Import | ast.ImportFrom]:
    """Every import statement that can run (the bodies of `if TYPE_CHECKING:` are skipped)."""
    stack: list[ast.AST] = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            stack.extend(node.orelse)
            continue
        stack.extend(ast.iter_child_nodes(node))


def _ancestors(name: str) -> list[str]:
    parts = name.split(".")
    return [".".join(parts[:k]) for k in range(1, len(parts))]


def import_graph() -> dict[str, set[str]]:
    """Module -> the package modules it imports (explicitly, or as the parents of what it imports)."""
    mods = _modules()
    known = set(mods) | {"sdaas_fast._core"}
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for mod, path in mods.items():
        is_pkg = path.name == "__init__.py"
        package = mod if is_pkg else mod.rpartition(".")[0]
        explicit: set[str] = set()
        for node in _import_nodes(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                explicit.update(a.name for a in node.names if a.name.split(".")[0] == "sdaas_fast")
                continue
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                full = ".".join(base + ([node.module] if node.module else []))
            elif node.module and node.module.split(".")[0] == "sdaas_fast":
                full = node.module
            else:
                continue
            for alias in node.names:
                sub = f"{full}.{alias.name}"
                explicit.add(sub if sub in known else full)
        mine = set(_ancestors(mod)) | {mod}
        for target in explicit:
            graph[mod].add(target)
            graph[mod].update(a for a in _ancestors(target) if a not in mine)
        graph[mod] = {t for t in graph[mod] if t in known and t != mod}
    return graph


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    path: list[str] = []

    def visit(m: str) -> list[str] | None:
        state[m] = 1
        path.append(m)
        for t in sorted(graph.get(m, ())):
            if state.get(t) == 1:
                return path[path.index(t):] + [t]
            if t not in state:
                found = visit(t)
                if found:
                    return found
        path.pop()
        state[m] = 2
        return None

    for m in sorted(graph):
        if m not in state:
            found = visit(m)
            if found:
                return found
    return None


def _layer(mod: str) -> int:
    best, depth = -1, -1
    for k, names in enumerate(LAYERS):
        for n in names:
            inside = mod == n or (n != "sdaas_fast" and mod.startswith(n + "."))
            if inside and n.count(".") > depth:
                best, depth = k, n.count(".")
    return best


def test_the_checker_finds_circles_and_type_checking_imports() -> None:
    """The cycle finder and the TYPE_CHECKING rule, on a graph and a source with known answers."""
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None
    src = "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from .x import A\nelse:\n    from .y import B\ndef f():\n    from .z import C\n"
    found = [n.module for n in _import_nodes(ast.parse(src))]
    assert sorted(m for m in found if m) == ["typing", "y", "z"]


def test_no_import_circles() -> None:
    graph = import_graph()
    assert len(graph) > 20, sorted(graph)
    cycle = _cycle(graph)
    assert cycle is None, "import circle: " + " -> ".join(cycle or [])


def test_imports_go_down_the_layers() -> None:
    graph = import_graph()
    unplaced = sorted(m for m in graph if _layer(m) < 0)
    assert not unplaced, f"modules outside every layer of this test: {unplaced}"
    up = sorted(f"{m} (layer {_layer(m)}) imports {t} (layer {_layer(t)})"
                for m, targets in graph.items() for t in targets if _layer(t) > _layer(m))
    assert not up, "\n".join(up)


def test_nothing_inside_imports_the_package_root() -> None:
    graph = import_graph()
    offenders = sorted(m for m, t in graph.items() if "sdaas_fast" in t and m != "sdaas_fast.__main__")
    assert not offenders, offenders


def test_no_function_shadows_a_module() -> None:
    """`import sdaas_fast.x.y as m` must give the module: no package exports a name equal to one
    of its submodules unless that name is the submodule itself."""
    import importlib
    import types

    mods = _modules()
    bad = []
    for name in mods:
        parent, _, child = name.rpartition(".")
        if parent and parent in mods and mods[parent].name == "__init__.py":
            pkg = importlib.import_module(parent)
            value = getattr(pkg, child, None)
            if value is not None and not isinstance(value, types.ModuleType):
                bad.append(f"{parent}.{child} is {type(value).__name__}, not the module")
    assert not bad, bad


def _source_files() -> list[Path]:
    py = sorted(PKG.rglob("*.py"))
    rs = [p for p in sorted((RUST / "src").rglob("*.rs")) if p.name != "tests.rs" and "tests" not in p.parent.parts]
    return py + rs


def test_no_source_file_is_too_long() -> None:
    files = _source_files()
    assert any(p.suffix == ".rs" for p in files) and any(p.suffix == ".py" for p in files)
    long = [f"{p.relative_to(ROOT)}: {n} lines" for p in files if (n := len(p.read_text().splitlines())) > MAX_FILE_LINES]
    assert not long, long


def test_no_python_class_is_too_long() -> None:
    long = []
    for p in sorted(PKG.rglob("*.py")):
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.ClassDef) and node.end_lineno is not None:
                n = node.end_lineno - node.lineno + 1
                if n > MAX_BLOCK_LINES:
                    long.append(f"{p.relative_to(ROOT)}: class {node.name}: {n} lines")
    assert not long, long


_RUST_NOISE = re.compile(r'//[^\n]*|/\*.*?\*/|"(?:\\.|[^"\\])*"|\'(?:\\.|[^\'\\])\'', re.S)


def rust_blocks(text: str, keyword: str = "impl") -> list[tuple[str, int]]:
    """(header, lines) of every top-level-or-nested `impl` block, braces matched after comments,
    strings and char literals are blanked (newlines kept)."""
    clean = _RUST_NOISE.sub(lambda m: re.sub(r"[^\n]", " ", m.group(0)), text)
    out = []
    for m in re.finditer(rf"^[ \t]*(?:pub(?:\([^)]*\))?\s+)?(?:unsafe\s+)?{keyword}\b[^{{;]*\{{", clean, re.M):
        depth, i = 0, m.end() - 1
        while i < len(clean):
            c = clean[i]
            if c == "{":
                depth += 1
            elif c == "}":
                depth -= 1
                if depth == 0:
                    break
            i += 1
        first = clean.count("\n", 0, m.start()) + 1
        last = clean.count("\n", 0, i) + 1
        out.append((m.group(0).strip().rstrip("{").strip(), last - first + 1))
    return out


def test_rust_block_finder() -> None:
    src = 'impl A {\n    fn f() { let s = "}"; let c = \'{\'; }\n    // }\n}\nimpl<T> B for C<T> {\n}\n'
    assert rust_blocks(src) == [("impl A", 4), ("impl<T> B for C<T>", 2)]


def test_no_rust_impl_block_is_too_long() -> None:
    long = []
    for p in sorted((RUST / "src").rglob("*.rs")):
        for header, n in rust_blocks(p.read_text()):
            if n > MAX_BLOCK_LINES:
                long.append(f"{p.relative_to(ROOT)}: {header}: {n} lines")
    assert not long, long
