"""The shape of src/rlci: no import cycles, layers import only downwards, small modules.

The import graph is read statically with :mod:`ast`, so no test imports what it judges.
Every import counts, wherever it stands: at module level, under ``if TYPE_CHECKING:``
and inside a function. A deferred import only postpones when a dependency is paid for
(matplotlib, distributed, a package's slow ``__init__``) and a type-only one only hides
it from the interpreter; two modules that name each other at any depth still cannot be
read, tested, moved or split one without the other. An import of a submodule is an edge
to that submodule alone: that Python runs the enclosing package's ``__init__`` first is
how packages load, not a dependency the code chose.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"

MAX_LINES = 400
"""Most lines of a module in src/ (a longer one is split along a real seam)."""

BASE = ("rlci._validation", "rlci._rng", "rlci._typing", "rlci._jit", "rlci._json", "rlci._files")
CLI = ("rlci.cli", "rlci._cli_interval", "rlci._cli_parsing", "rlci._cli_results", "rlci.__main__")

LAYERS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("base", BASE),
    ("stats", ("rlci.stats",)),
    (
        "envs, features and plotting",
        ("rlci.envs", "rlci.features", "rlci.plotting", "rlci", "rlci._registration"),
    ),
    ("agents", ("rlci.agents",)),
    ("experiments", ("rlci.experiments",)),
    ("cli", CLI),
)
"""The layers from the bottom up, each with the modules and packages it holds; a module
may import from its own layer and those below. ``rlci`` itself registers the
environments when imported (with :mod:`rlci._registration`), so both stand with them;
:mod:`rlci.plotting` draws the statistics' results and stands beside them."""

FORBIDDEN_EXTERNAL: dict[str, tuple[str, ...]] = {
    "base": ("gymnasium",),
    "stats": ("gymnasium",),
}
"""Third-party packages a layer must not import: the statistics stand apart from any RL
library."""


def _module_name(path: Path) -> str:
    """The dotted name of the module at ``path`` (a package is its ``__init__``)."""
    parts = path.relative_to(SRC).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES: dict[str, Path] = {
    _module_name(path): path for path in sorted((SRC / "rlci").rglob("*.py"))
}


def _statements(source: str, package: str) -> Iterator[tuple[str, tuple[str, ...]]]:
    """Every import statement of ``source``, at any depth, as (module, names).

    ``import a.b`` is ``("a.b", ())``, ``from a import b, c`` is ``("a", ("b", "c"))``;
    a relative import is resolved against ``package``, the package of the source.
    """
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            yield from ((alias.name, ()) for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.rsplit(".", node.level - 1)[0]
                base = f"{anchor}.{base}" if base else anchor
            yield base, tuple(alias.name for alias in node.names)


def imported_modules(source: str, package: str, modules: set[str]) -> set[str]:
    """The modules among ``modules`` that ``source`` imports.

    ``from p import name`` imports the module ``p.name`` where there is one, else ``p``.
    """
    found = set()
    for base, names in _statements(source, package):
        targets = [f"{base}.{name}" for name in names] or [base]
        found.update(t if t in modules else base for t in targets)
    return found & modules


def external(source: str) -> set[str]:
    """The top-level packages other than rlci (the standard library too) ``source`` imports."""
    bases = {base.partition(".")[0] for base, _ in _statements(source, "")}
    return bases - {"", "rlci", "__future__"}


def _package(module: str) -> str:
    """The package a module's relative imports start from."""
    return module if MODULES[module].name == "__init__.py" else module.rpartition(".")[0]


GRAPH: dict[str, set[str]] = {
    module: imported_modules(path.read_text(), _package(module), set(MODULES)) - {module}
    for module, path in MODULES.items()
}
"""The import graph of rlci: module -> the rlci modules it imports."""


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Every strongly connected component of more than one module (Tarjan), sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    components: list[list[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        for successor in sorted(graph.get(node, ())):
            if successor not in index:
                visit(successor)
                low[node] = min(low[node], low[successor])
            elif successor in stack:
                low[node] = min(low[node], index[successor])
        if low[node] == index[node]:
            component = stack[stack.index(node) :]
            del stack[stack.index(node) :]
            if len(component) > 1:
                components.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return sorted(components)


def layer(module: str) -> str | None:
    """The layer of ``module``, or None: that of the entry of :data:`LAYERS` naming it or
    the longest naming a package it is in (``rlci`` itself holds none of its modules)."""
    matches = [
        (len(entry), name)
        for name, entries in LAYERS
        for entry in entries
        if module == entry or (entry != "rlci" and module.startswith(f"{entry}."))
    ]
    return max(matches)[1] if matches else None


def _rank(name: str | None) -> int:
    """The height of a layer, 0 at the bottom."""
    return [layer_name for layer_name, _ in LAYERS].index(name)


def test_the_import_reader_sees_every_kind_of_import():
    source = """
from __future__ import annotations
import typing
import pkg.a
from pkg import b, CONSTANT
from . import c
from .d import thing
if typing.TYPE_CHECKING:
    from pkg.e import Type
def deferred():
    import gymnasium
    from pkg.sub import f
"""
    modules = {"pkg", "pkg.a", "pkg.b", "pkg.c", "pkg.d", "pkg.e", "pkg.sub", "pkg.sub.f"}
    found = imported_modules(source, "pkg", modules)
    assert found == {"pkg", "pkg.a", "pkg.b", "pkg.c", "pkg.d", "pkg.e", "pkg.sub.f"}
    assert external(source) == {"typing", "pkg", "gymnasium"}


def test_the_cycle_finder_finds_every_cycle_and_only_cycles():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a", "d"}, "d": set(), "e": {"e", "f"}, "f": {"e"}}
    assert cycles(graph) == [["a", "b", "c"], ["e", "f"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_cycle_among_rlci_modules():
    found = cycles(GRAPH)
    shown = "\n".join(", ".join(c) for c in found)
    assert not found, f"modules that import one another (at any depth):\n{shown}"


def test_every_module_stands_in_a_layer():
    assert [m for m in MODULES if layer(m) is None] == []


def test_layers_import_only_downwards():
    upwards = [
        f"{module} ({layer(module)}) imports {target} ({layer(target)})"
        for module, targets in sorted(GRAPH.items())
        for target in sorted(targets)
        if _rank(layer(target)) > _rank(layer(module))
    ]
    assert not upwards, "imports from a higher layer:\n" + "\n".join(upwards)


def test_the_statistics_import_no_rl_library():
    offenders = [
        f"{module} imports {package}"
        for module, path in sorted(MODULES.items())
        for package in sorted(external(path.read_text()))
        if package in FORBIDDEN_EXTERNAL.get(str(layer(module)), ())
    ]
    assert not offenders, "\n".join(offenders)


def test_no_module_in_src_is_longer_than_400_lines():
    lengths = {path: len(path.read_text().splitlines()) for path in sorted(SRC.rglob("*.py"))}
    long = [f"{p.relative_to(SRC)}: {n} lines" for p, n in lengths.items() if n > MAX_LINES]
    assert not long, f"modules over {MAX_LINES} lines:\n" + "\n".join(long)
