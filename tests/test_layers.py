"""The layers of docs/architecture.md and DESIGN.md hold in the code: every handoverkit import, at
module level or inside a function, goes from a layer to one above it, and no two modules import
each other in a circle. Read from the source with `ast`, so nothing is imported to check it.

    core -> sim, sensors, perception -> control -> learning, grasping -> pipelines -> bench -> envs -> cli

A module imports its own layer, one of an earlier tier, or a module outside the layers (the
package's root modules, below). Within a tier only the imports in PEER_IMPORTS are taken.

.ci/run also checks import-linter's contract in pyproject.toml (`lint-imports`), which names the same
layers (the last test here keeps the two alike); these tests add what that contract cannot say: which
peer imports must stay inside a function, the root modules, and the circles between modules.
"""
from __future__ import annotations

import ast
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import pytest

import handoverkit

PACKAGE = Path(handoverkit.__file__).parent
TIERS: tuple[tuple[str, ...], ...] = (
    ("core",),
    ("sim", "sensors", "perception"),
    ("control",),
    ("learning", "grasping"),
    ("pipelines",),
    ("bench",),
    ("envs",),
    ("cli",),
)
RANK = {layer: rank for rank, tier in enumerate(TIERS) for layer in tier}
# Imports between the layers of one tier, as the code has them: the simulated camera source wraps a
# sim world; a HANet prediction takes grasping's depth-quality gate (a type only); the AHG-Net
# planner loads its net from learning, inside the function, so importing grasping stays light.
PEER_IMPORTS = {("sensors", "sim"): "any", ("learning", "grasping"): "any", ("grasping", "learning"): "function"}
# Runtime services every layer uses (user plugins, the batch runner, the command-line error line):
# outside the layers, they import core and each other only, at module level.
ROOT_MODULES = {"handoverkit", "handoverkit.plugins", "handoverkit.batch", "handoverkit.messages"}
# plugins.py adds pipelines registered by a plugin to bench's POLICIES when bench is loaded, and
# registers the object of an object file (sim/object_files.py) given as a plugin or --object.
ROOT_FUNCTION_IMPORTS = {("handoverkit.plugins", "pipelines"), ("handoverkit.plugins", "sim")}
# Circles closed only through an import inside a function (none at module level): each to be
# removed, and then removed from here (test_known_function_level_circles_still_exist says when).
KNOWN_FUNCTION_LEVEL_CIRCLES: list[set[str]] = []


@dataclass(frozen=True)
class Import:
    source: str  # the importing module
    target: str  # the imported handoverkit module
    line: int
    in_function: bool  # inside a def or lambda: runs on call, not on import


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


MODULES = _modules()


def _existing(name: str) -> str:
    """The module an import loads: the longest existing prefix (`pkg.module.NAME` -> `pkg.module`)."""
    while name not in MODULES and "." in name:
        name = name.rpartition(".")[0]
    return name


def _imports(module: str, path: Path) -> list[Import]:
    is_package = path.name == "__init__.py"
    found: list[Import] = []

    def visit(node: ast.AST, in_function: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.Import):
                names = [a.name for a in child.names]
            elif isinstance(child, ast.ImportFrom):
                if child.level:
                    base = module.split(".")[: len(module.split(".")) - child.level + (1 if is_package else 0)]
                    origin = ".".join(base + ([child.module] if child.module else []))
                else:
                    origin = child.module or ""
                names = [f"{origin}.{a.name}" if f"{origin}.{a.name}" in MODULES else origin for a in child.names]
            else:
                visit(child, in_function or isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda))
                continue
            for name in names:
                if name.split(".")[0] == "handoverkit" and _existing(name) != module:
                    found.append(Import(module, _existing(name), child.lineno, in_function))

    visit(ast.parse(path.read_text(), filename=str(path)), False)
    return found


IMPORTS = [imp for module, path in MODULES.items() for imp in _imports(module, path)]


def _layer(module: str) -> str:
    return module.split(".")[1] if module not in ROOT_MODULES else ""


def _where(imp: Import) -> str:
    return f"{MODULES[imp.source].relative_to(PACKAGE.parent)}:{imp.line} imports {imp.target}"


def test_every_module_is_in_a_layer_or_a_root_module():
    stray = sorted(m for m in MODULES if m not in ROOT_MODULES and _layer(m) not in RANK)
    assert not stray, f"modules in no layer (add their folder to TIERS, or the module to ROOT_MODULES): {stray}"


def test_no_layer_imports_one_below_it():
    wrong = []
    for imp in IMPORTS:
        src, dst = _layer(imp.source), _layer(imp.target)
        if not src or not dst or src == dst or src not in RANK or dst not in RANK:
            continue  # root modules: checked below
        if RANK[dst] > RANK[src]:
            wrong.append(f"{_where(imp)}: {src} may not import {dst}, a layer below it")
        elif RANK[dst] == RANK[src]:
            allowed = PEER_IMPORTS.get((src, dst))
            if allowed is None or (allowed == "function" and not imp.in_function):
                how = "" if allowed is None else " at module level (only inside a function)"
                wrong.append(f"{_where(imp)}: {src} may not import {dst}{how}")
    assert not wrong, "\n".join(wrong)


def test_a_pipeline_never_imports_the_simulator():
    wrong = [_where(imp) for imp in IMPORTS if _layer(imp.source) == "pipelines" and _layer(imp.target) == "sim"]
    assert not wrong, "a pipeline talks to a Robot, never to handoverkit.sim:\n" + "\n".join(wrong)


def test_root_modules_import_only_core_and_each_other():
    wrong = []
    for imp in IMPORTS:
        if imp.source not in ROOT_MODULES or imp.target in ROOT_MODULES or _layer(imp.target) == "core":
            continue
        if not (imp.in_function and (imp.source, _layer(imp.target)) in ROOT_FUNCTION_IMPORTS):
            wrong.append(_where(imp))
    assert not wrong, "a root module is used by every layer and may import only core:\n" + "\n".join(wrong)


def _circles(edges: dict[str, set[str]]) -> list[set[str]]:
    """The strongly connected components of more than one module (Tarjan, without recursion)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[set[str]] = []
    for root in sorted(edges):
        if root in index:
            continue
        work = [(root, iter(sorted(edges[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = len(index)
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(edges[child]))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = set()
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.add(member)
                    if member == node:
                        break
                if len(component) > 1:
                    out.append(component)
    return out


def _graph(with_functions: bool) -> dict[str, set[str]]:
    edges: defaultdict[str, set[str]] = defaultdict(set)
    for module in MODULES:
        edges[module]
    for imp in IMPORTS:
        if with_functions or not imp.in_function:
            edges[imp.source].add(imp.target)
    return edges


def _show(circles: list[set[str]]) -> str:
    return "\n".join(", ".join(sorted(c)) for c in circles)


def test_no_import_circles_at_module_level():
    circles = _circles(_graph(with_functions=False))
    assert not circles, f"modules that import each other (move what they share into a module both import):\n{_show(circles)}"


def test_no_new_import_circles_through_functions():
    circles = [c for c in _circles(_graph(with_functions=True)) if c not in KNOWN_FUNCTION_LEVEL_CIRCLES]
    assert not circles, f"modules that import each other, some inside a function:\n{_show(circles)}"


def test_known_function_level_circles_still_exist():
    found = _circles(_graph(with_functions=True))
    gone = [c for c in KNOWN_FUNCTION_LEVEL_CIRCLES if c not in found]
    assert not gone, f"no longer circles: remove them from KNOWN_FUNCTION_LEVEL_CIRCLES:\n{_show(gone)}"


@pytest.mark.parametrize("source, target, expected", [
    ("handoverkit.learning.x", "handoverkit.bench.batch", "learning may not import bench"),
    ("handoverkit.bench.x", "handoverkit.cli.messages", "bench may not import cli"),
    ("handoverkit.core.x", "handoverkit.sim.world", "core may not import sim"),
    ("handoverkit.sim.x", "handoverkit.perception.box", "sim may not import perception"),
])
def test_the_layer_rule_catches_an_import_upward(monkeypatch, source, target, expected):
    monkeypatch.setattr(f"{__name__}.IMPORTS", [Import(source, target, 1, True)])
    monkeypatch.setitem(MODULES, source, PACKAGE / "x.py")
    with pytest.raises(AssertionError, match=expected):
        test_no_layer_imports_one_below_it()


def test_the_circle_finder_finds_a_circle_and_only_that():
    edges = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}, "e": set()}
    assert _circles(edges) == [{"a", "b", "c"}]


def test_the_parser_sees_function_level_and_type_checking_imports(tmp_path):
    source = tmp_path / "m.py"
    source.write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from handoverkit.core import geometry\n"
                      "def f():\n    from handoverkit.sim.world import SimWorld\n")
    found = {(i.target, i.in_function) for i in _imports("handoverkit.core.m", source)}
    assert found == {("handoverkit.core.geometry", False), ("handoverkit.sim.world", True)}


def test_the_import_linter_contract_has_the_same_layers_in_the_same_order():
    """.ci/run's `lint-imports` checks the contract in pyproject.toml; it is to say what TIERS says."""
    import re
    import tomllib

    config = tomllib.loads((Path(__file__).resolve().parents[1] / "pyproject.toml").read_text())["tool"]["importlinter"]
    (contract,) = [c for c in config["contracts"] if c["type"] == "layers"]
    bottom_up = [re.split(r"\s*[:|]\s*", layer) for layer in reversed(contract["layers"])]
    packages = [[name for name in layer if name in RANK] for layer in bottom_up]
    roots = {f"handoverkit.{name}" for layer in bottom_up for name in layer if name not in RANK}
    assert [name for layer in packages for name in layer] and roots == ROOT_MODULES - {"handoverkit"}
    assert sorted(name for layer in packages for name in layer) == sorted(RANK)
    ranks = [RANK[name] for layer in packages for name in layer]
    assert ranks == sorted(ranks), f"the contract's layers, bottom up, against TIERS: {packages}"
