"""The shape of the ``studio`` package (issue 21, "Structure"), checked from the source.

The import graph is built by parsing every module's AST, so it sees every import: top
level, inside functions and under ``if TYPE_CHECKING:`` (a cycle through a type-only
import is still two modules that each need the other). Relative imports are resolved, and
``from package import name`` points at module ``package.name`` when that is a module, else
at ``package`` itself. Loading a module by a string (``importlib.import_module`` of the
export plug-ins and panels) is not an import edge: those registries name their plug-ins
on purpose, from below.

The rules:

* no import cycles between modules;
* dependencies point one way, down :data:`LAYERS` (a module may import its own layer or
  a lower one, never a higher one);
* only ``studio/app`` imports viser;
* no file in ``studio/`` is longer than :data:`MAX_LINES` lines.
"""

from __future__ import annotations

import ast
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
"""The checkout: ``studio/`` is below it."""
PACKAGE = "studio"
MAX_LINES = 500
"""Longest allowed file in ``studio/`` (lines)."""

LAYERS: tuple[tuple[str, ...], ...] = (
    # core: the design object and what everything else is derived from (the design's
    # [propulsion] section is checked against the parts catalogue and its chain equations)
    ("studio", "design", "conventions", "geometry", "allocation", "reverse", "arrays", "files",
     "atomic", "numba_cache", "propulsion.catalogue", "propulsion.chain"),
    # analysis and physics: pure functions of the design
    ("analysis", "dynamics", "control", "trajectory", "manipulator", "propulsion", "simulate",
     "scenarios", "sweep"),
    # products built from them: exports, SITL, FMU, figures, the optimiser, lessons, imports
    ("exports", "sitl", "fmu", "figures", "optimize", "lessons", "imports", "flighttest"),
    # the front ends
    ("app", "cli", "__main__"),
)
"""Parts of ``studio`` from the bottom layer up (``"studio"`` is the package's own
``__init__``): top-level modules and packages, or a dotted module of a package that sits lower
than the rest of it (the most specific entry wins). A module may import from its own layer
and those below it."""

VISER_ONLY_IN = "studio.app"
"""The one package allowed to import viser."""


@dataclass(frozen=True)
class Edge:
    """One import statement of one module of the package."""

    source: str
    """Importing module (dotted name)."""
    target: str
    """Imported module of the package (dotted name)."""
    line: int
    """Line of the import statement in the source file."""

    def where(self, modules: Mapping[str, Path], root: Path) -> str:
        """``path/to/source.py:line``."""
        return f"{modules[self.source].relative_to(root).as_posix()}:{self.line}"


def find_modules(root: Path, package: str) -> dict[str, Path]:
    """Every module of ``package`` below ``root``: dotted name → file (packages as their
    ``__init__.py``)."""
    out: dict[str, Path] = {}
    for path in sorted((root / package).rglob("*.py")):
        parts = list(path.relative_to(root).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def _known(name: str, modules: Mapping[str, Path]) -> str | None:
    """The longest prefix of dotted ``name`` that is a module of the package."""
    while name and name not in modules:
        name = name.rpartition(".")[0]
    return name or None


def _absolute(node: ast.ImportFrom, module: str, is_package: bool) -> str:
    """The absolute module name of a (possibly relative) ``from ... import``."""
    if not node.level:
        return node.module or ""
    base = module.split(".") if is_package else module.split(".")[:-1]
    if node.level > 1:
        base = base[:-(node.level - 1)]
    return ".".join([*base, *([node.module] if node.module else [])])


def module_imports(module: str, path: Path, modules: Mapping[str, Path]) -> list[Edge]:
    """Every import of ``module`` that names a module of the package (all of them: top level,
    in functions, under ``TYPE_CHECKING``)."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    is_package = path.name == "__init__.py"
    edges: list[Edge] = []
    for node in ast.walk(tree):
        targets: list[str | None] = []
        if isinstance(node, ast.Import):
            targets = [_known(alias.name, modules) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = _absolute(node, module, is_package)
            targets = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules
                       else _known(base, modules) for alias in node.names]
        for target in targets:
            edge = Edge(module, target, node.lineno) if target not in (None, module) else None
            if edge is not None and edge not in edges:
                edges.append(edge)
    return edges


def import_graph(modules: Mapping[str, Path]) -> dict[str, list[Edge]]:
    """Module → its imports of other modules of the package."""
    return {name: module_imports(name, path, modules) for name, path in modules.items()}


def external_imports(path: Path) -> set[str]:
    """Top-level names of every module ``path`` imports (absolute imports only)."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name.partition(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            names.add(node.module.partition(".")[0])
    return names


def strongly_connected(graph: Mapping[str, Iterable[Edge]]) -> list[list[str]]:
    """The groups of two or more modules that import each other (Tarjan), sorted."""
    succ = {v: sorted({e.target for e in edges}) for v, edges in graph.items()}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    groups: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in succ.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                groups.append(sorted(group))

    for v in sorted(succ):
        if v not in index:
            visit(v)
    return sorted(groups)


def one_cycle(group: list[str], graph: Mapping[str, Iterable[Edge]]) -> list[Edge]:
    """A shortest cycle through the first module of ``group`` (breadth first, inside it)."""
    members = set(group)
    start = group[0]
    came: dict[str, Edge] = {}
    frontier = [start]
    while frontier:
        nxt: list[str] = []
        for v in frontier:
            for edge in sorted(graph[v], key=lambda e: (e.target, e.line)):
                if edge.target not in members or edge.target in came:
                    continue
                came[edge.target] = edge
                if edge.target == start:
                    path = [edge]
                    while path[0].source != start:
                        path.insert(0, came[path[0].source])
                    return path
                nxt.append(edge.target)
        frontier = nxt
    raise AssertionError(f"no cycle through {start} in {group}")  # a group always has one


def describe_cycle(cycle: list[Edge], modules: Mapping[str, Path], root: Path) -> str:
    """``a → b (a.py:3) → a (b.py:7)``."""
    steps = [cycle[0].source, *(f"{e.target} ({e.where(modules, root)})" for e in cycle)]
    return " → ".join(steps)


def cycle_report(root: Path, package: str) -> list[str]:
    """One readable line per import cycle of ``package`` (empty: none)."""
    modules = find_modules(root, package)
    graph = import_graph(modules)
    return [f"{len(group)} modules import each other ({', '.join(group)}); one cycle: "
            + describe_cycle(one_cycle(group, graph), modules, root)
            for group in strongly_connected(graph)]


def layer_of(module: str) -> int:
    """Index in :data:`LAYERS` of the most specific entry that ``module`` belongs to."""
    name = module.partition(".")[2] or module
    found = [(len(entry), k) for k, layer in enumerate(LAYERS) for entry in layer
             if name == entry or name.startswith(entry + ".")]
    if not found:
        raise KeyError(name)
    return max(found)[1]


# -- the rules --------------------------------------------------------------------------


def test_the_graph_sees_every_kind_of_import(tmp_path: Path) -> None:
    """The parser finds top-level, function-level, ``TYPE_CHECKING``, relative and
    ``from package import module`` imports, and a cycle through them is reported."""
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    files = {
        "__init__.py": "",
        "a.py": "from pkg.sub import b\n",
        "sub/__init__.py": "from . import c  # noqa\n",
        "sub/b.py": "def f():\n    from ..sub.c import X\n    return X\n",
        "sub/c.py": ("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
                     "    import pkg.a\nX = 1\n"),
    }
    for name, text in files.items():
        (pkg / name).write_text(text)
    modules = find_modules(tmp_path, "pkg")
    graph = import_graph(modules)
    assert {(e.source, e.target) for edges in graph.values() for e in edges} == {
        ("pkg.a", "pkg.sub.b"), ("pkg.sub", "pkg.sub.c"), ("pkg.sub.b", "pkg.sub.c"),
        ("pkg.sub.c", "pkg.a")}
    [line] = cycle_report(tmp_path, "pkg")
    assert line == ("3 modules import each other (pkg.a, pkg.sub.b, pkg.sub.c); one cycle: "
                    "pkg.a → pkg.sub.b (pkg/a.py:1) → pkg.sub.c (pkg/sub/b.py:2) → "
                    "pkg.a (pkg/sub/c.py:3)")
    (pkg / "sub/c.py").write_text("X = 1\n")
    assert cycle_report(tmp_path, "pkg") == []


def test_no_import_cycles() -> None:
    problems = cycle_report(ROOT, PACKAGE)
    assert not problems, "import cycles in studio:\n" + "\n".join(problems)


def test_every_part_of_the_package_has_a_layer() -> None:
    modules = find_modules(ROOT, PACKAGE)
    parts = {name.split(".")[1] if "." in name else name for name in modules}
    placed = {p.partition(".")[0] for layer in LAYERS for p in layer}
    assert not parts - placed, f"put {sorted(parts - placed)} into LAYERS of {__file__}"
    assert not placed - parts, f"LAYERS names parts that do not exist: {sorted(placed - parts)}"
    dotted = [p for layer in LAYERS for p in layer if "." in p and f"{PACKAGE}.{p}" not in modules]
    assert not dotted, f"LAYERS names modules that do not exist: {dotted}"


def test_the_most_specific_layer_entry_wins() -> None:
    assert layer_of("studio") == layer_of("studio.design.model") == 0
    assert layer_of("studio.propulsion.chain") == 0 < layer_of("studio.propulsion.evaluate")
    assert layer_of("studio.__main__") == layer_of("studio.app.panels.share") == len(LAYERS) - 1


def test_dependencies_point_down_the_layers() -> None:
    modules = find_modules(ROOT, PACKAGE)
    names = [", ".join(layer) for layer in LAYERS]
    bad = [f"{e.where(modules, ROOT)}: {e.source} (layer {layer_of(e.source)}: "
           f"{names[layer_of(e.source)]}) imports {e.target} (layer {layer_of(e.target)}: "
           f"{names[layer_of(e.target)]})"
           for edges in import_graph(modules).values() for e in edges
           if layer_of(e.target) > layer_of(e.source)]
    assert not bad, "imports that point up the layers:\n" + "\n".join(bad)


def test_only_the_app_imports_viser() -> None:
    bad = [path.relative_to(ROOT).as_posix()
           for name, path in find_modules(ROOT, PACKAGE).items()
           if not (name == VISER_ONLY_IN or name.startswith(VISER_ONLY_IN + "."))
           and "viser" in external_imports(path)]
    assert not bad, f"viser imported outside {VISER_ONLY_IN}: {', '.join(bad)}"


def test_viser_check_sees_an_import(tmp_path: Path) -> None:
    path = tmp_path / "m.py"
    path.write_text("def f():\n    from viser import _messages\n    return _messages\n")
    assert "viser" in external_imports(path)


def test_files_stay_short() -> None:
    long = [f"{path.relative_to(ROOT).as_posix()}: {lines} lines"
            for path in sorted((ROOT / PACKAGE).rglob("*.py"))
            if (lines := len(path.read_text(encoding="utf-8").splitlines())) > MAX_LINES]
    assert not long, (f"files over {MAX_LINES} lines (split each along a seam into cohesive "
                      "modules):\n" + "\n".join(long))
