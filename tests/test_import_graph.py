"""The package's import graph keeps the layers of docs/architecture.md.

Every module under src/uwbnav is parsed with ``ast``; every import counts, at module level or
inside a function (a lazy import is still a dependency), with relative imports resolved. The
graph is taken between *parts*: a subpackage (``uwbnav.daemon``) or a top-level module
(``uwbnav.records``).
"""

from __future__ import annotations

import ast
import itertools
from collections import defaultdict
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
PKG = SRC / "uwbnav"

#: Pure computation and the vocabulary it shares: nothing here knows about devices, the
#: daemon, the commands, the simulator or the page.
INNER = (
    "uwbnav.records",
    "uwbnav.errors",
    "uwbnav.frames",
    "uwbnav.tunables",
    "uwbnav.positioning",
    "uwbnav.planning",
    "uwbnav.guidance",
)
OUTER = ("uwbnav.drivers", "uwbnav.daemon", "uwbnav.cli", "uwbnav.sim", "uwbnav.web", "uwbnav.bench")


def _module_name(path: Path) -> tuple[str, bool]:
    parts = list(path.relative_to(SRC).with_suffix("").parts)
    is_pkg = parts[-1] == "__init__"
    if is_pkg:
        parts = parts[:-1]
    return ".".join(parts), is_pkg


def _modules() -> dict[str, Path]:
    return {_module_name(p)[0]: p for p in sorted(PKG.rglob("*.py"))}


def imports_of(path: Path, known: set[str], name: str | None = None) -> list[tuple[str, int]]:
    """``(module, line)`` for every import in the file, nested ones included, relative ones resolved.

    ``from X import Y`` names ``X`` and, when ``X.Y`` is a module of the package, ``X.Y`` too.
    ``name`` is the file's module name (default: from its place under src/).
    """
    is_pkg = path.name == "__init__.py"
    if name is None:
        name, is_pkg = _module_name(path)
    package = name if is_pkg else name.rpartition(".")[0]
    out: list[tuple[str, int]] = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            out += [(a.name, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                target = ".".join([*base, *([node.module] if node.module else [])])
            else:
                target = node.module or ""
            out.append((target, node.lineno))
            out += [(f"{target}.{a.name}", node.lineno) for a in node.names if f"{target}.{a.name}" in known]
    return out


def part_of(module: str) -> str | None:
    """The part a module belongs to (``uwbnav.sim.trial`` → ``uwbnav.sim``); None outside uwbnav."""
    bits = module.split(".")
    if bits[0] != "uwbnav":
        return None
    if len(bits) == 1:
        return "uwbnav"
    sub = PKG / bits[1]
    return ".".join(bits[:2]) if sub.is_dir() or (PKG / f"{bits[1]}.py").is_file() else "uwbnav"


def graph() -> dict[tuple[str, str], list[str]]:
    """``(from part, to part) -> ["module:line imports target", ...]`` between distinct parts."""
    mods = _modules()
    edges: dict[tuple[str, str], list[str]] = defaultdict(list)
    for name, path in mods.items():
        src = part_of(name)
        for target, line in imports_of(path, set(mods)):
            dst = part_of(target)
            if dst is not None and src is not None and dst != src:
                edges[(src, dst)].append(f"{name}:{line} imports {target}")
    return edges


@pytest.fixture(scope="module")
def edges() -> dict[tuple[str, str], list[str]]:
    return graph()


def test_the_parser_sees_lazy_and_relative_imports(tmp_path, edges):
    # The wiring imports each driver inside the function that needs it: still an edge.
    assert any(w.startswith("uwbnav.daemon.wiring:") for w in edges[("uwbnav.daemon", "uwbnav.drivers")])
    f = tmp_path / "x.py"
    f.write_text(
        "def f():\n    from . import y\n    from ..records import Say\n    import uwbnav.sim.trial\n"
    )
    got = [m for m, _ in imports_of(f, {"uwbnav.planning.y"}, "uwbnav.planning.x")]
    assert got == ["uwbnav.planning", "uwbnav.planning.y", "uwbnav.records", "uwbnav.sim.trial"]
    assert [part_of(m) for m in got] == ["uwbnav.planning", "uwbnav.planning", "uwbnav.records", "uwbnav.sim"]


def test_the_daemon_does_not_import_the_simulator(edges):
    assert edges.get(("uwbnav.daemon", "uwbnav.sim"), []) == []


def test_the_status_page_does_not_import_the_daemon(edges):
    assert edges.get(("uwbnav.web", "uwbnav.daemon"), []) == []


@pytest.mark.parametrize("inner", INNER)
def test_inner_layers_import_no_outer_one(edges, inner):
    bad = {o: edges[(inner, o)] for o in OUTER if edges.get((inner, o))}
    assert bad == {}


def test_drivers_are_leaves(edges):
    above = ("uwbnav.daemon", "uwbnav.cli", "uwbnav.sim", "uwbnav.web", "uwbnav.bench")
    bad = {o: edges[("uwbnav.drivers", o)] for o in above if edges.get(("uwbnav.drivers", o))}
    assert bad == {}


def test_no_import_cycles_between_parts(edges):
    succ: dict[str, set[str]] = defaultdict(set)
    for a, b in edges:
        succ[a].add(b)
    cycles = []
    for a, b in itertools.permutations(sorted(succ), 2):
        if b in succ[a] and _reaches(succ, b, a):
            cycles.append((a, b, edges[(a, b)][0]))
    assert cycles == []


def _reaches(succ: dict[str, set[str]], start: str, goal: str) -> bool:
    seen, todo = set(), [start]
    while todo:
        n = todo.pop()
        if n == goal:
            return True
        if n not in seen:
            seen.add(n)
            todo += succ[n]
    return False
