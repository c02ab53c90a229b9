"""The package's import graph points one way: numerics below scenarios below figures.

Every module under ``src/tetherdyn`` is parsed with :mod:`ast` (no import is run); every
import statement, at the top of a module or inside a function, gives an edge to the
module of the package it names (``from .x import y`` names ``x``, or ``x.y`` when that
is a module; ``from . import x`` names ``x``; ``import tetherdyn`` names the package
itself). The parent packages that Python imports on the way (``tetherdyn`` before
``tetherdyn.x``) are not edges.
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = "tetherdyn"
SRC = Path(__file__).resolve().parents[1] / "src" / PACKAGE

NUMERICS = {"banded", "fem", "system", "deployment", "integrate", "stability", "initial",
            "rom", "wind", "exact", "envelope", "tables", "errors", "results", "planning",
            "model", "qep", "atmosphere", "lift", "aerodynamics", "tethermodel", "statics",
            "kernels", "nlkernels", "threads", "limits", "nonlinear", "nlintegrate",
            "nlstability", "profiles", "ensemble", "operating", "windcharts", "sweep"}
"""The numerical core: it computes, and knows nothing of scenario files or figures."""

UPPER = {"scenario", "plots", "windplots", "shapes3d", "casefigures", "progress", "cli",
         "commands", "reproduce", "report", "paper"}
"""Modules (and packages, with their submodules) that the numerics must not import."""


def _modules() -> dict[str, Path]:
    """Module name relative to the package (``scenario``, ``commands.rom``; the package
    itself is ``""``) -> file."""
    mods = {}
    for path in sorted(SRC.rglob("*.py")):
        parts = list(path.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        mods[".".join(parts)] = path
    return mods


def _is_package(name: str, mods: dict[str, Path]) -> bool:
    return mods[name].name == "__init__.py"


def import_graph() -> dict[str, set[str]]:
    """Module -> the modules of the package it imports (see the module docstring)."""
    mods = _modules()
    graph: dict[str, set[str]] = {name: set() for name in mods}
    for name, path in mods.items():
        here = name.split(".") if name else []
        package = here if _is_package(name, mods) else here[:-1]
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                for alias in node.names:
                    if alias.name == PACKAGE or alias.name.startswith(PACKAGE + "."):
                        targets.append(alias.name.removeprefix(PACKAGE).lstrip("."))
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package[:len(package) - (node.level - 1)]
                    if node.module:
                        base = base + node.module.split(".")
                elif node.module and (node.module == PACKAGE
                                      or node.module.startswith(PACKAGE + ".")):
                    base = node.module.split(".")[1:]
                else:
                    continue
                mod = ".".join(base)
                for alias in node.names:
                    sub = f"{mod}.{alias.name}" if mod else alias.name
                    targets.append(sub if sub in mods else mod)
            for target in targets:
                if target in mods and target != name:
                    graph[name].add(target)
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as ``[a, b, ..., a]``, or None."""
    state: dict[str, int] = {}        # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            if nxt not in state:
                found = visit(nxt)
                if found:
                    return found
        path.pop()
        state[node] = 2
        return None

    for start in sorted(graph):
        if start not in state:
            found = visit(start)
            if found:
                return found
    return None


def _label(name: str) -> str:
    return name or PACKAGE


def upward_imports(graph: dict[str, set[str]]) -> set[tuple[str, str]]:
    """Edges ``(numerics module, module)`` from the numerics to an upper layer (or to the
    package itself, which imports every layer)."""
    bad = set()
    for name, targets in graph.items():
        if name not in NUMERICS:
            continue
        for t in targets:
            if t == "" or t.split(".")[0] in UPPER:
                bad.add((name, _label(t)))
    return bad


def test_the_graph_sees_every_kind_of_import():
    g = import_graph()
    assert "statics" in g["scenario"]               # from .statics import ...
    assert "paper.figures" in g["reproduce"]        # from .paper import figures
    assert "plots" in g["commands.rom"]             # from ..plots import ..., in a function
    assert "commands._common" in g["commands.rom"]  # from ._common import ...


def test_no_import_cycle():
    cycle = find_cycle(import_graph())
    assert cycle is None, "import cycle: " + " -> ".join(map(_label, cycle))


def test_numerics_import_no_upper_layer():
    bad = upward_imports(import_graph())
    assert not bad, "numerics import upper layers: " + ", ".join(
        f"{a} -> {b}" for a, b in sorted(bad))
