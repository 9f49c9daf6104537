"""The package's layers: no module imports (at run time) a module of a layer above its own, and
no modules import each other in a cycle when they load.

Layer order, bottom up: exceptions and _utils → config → model → policy → solver → verify →
sim → evaluate, identify and plots → report → cli. Imports under ``if TYPE_CHECKING:`` never
run and are ignored; imports inside functions do run (lazily) and count for the layer order.
The package's ``__init__`` and ``__main__`` are its facade and entry point, and may import
anything.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import uavtrack

ROOT = Path(uavtrack.__file__).parent

LAYERS: dict[str, int] = {
    "uavtrack.exceptions": 0,
    "uavtrack._utils": 0,
    "uavtrack._core": 0,
    "uavtrack.config": 1,
    "uavtrack.model": 2,
    "uavtrack.policy": 3,
    "uavtrack.solver": 4,
    "uavtrack.verify": 5,
    "uavtrack.sim": 6,
    "uavtrack.evaluate": 7,
    "uavtrack.identify": 7,
    "uavtrack.identify_roll": 7,
    "uavtrack.plots": 7,
    "uavtrack.report": 8,
    "uavtrack.cli": 9,
}
FACADE = {"uavtrack", "uavtrack.__main__"}


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted(ROOT.rglob("*.py")):
        parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


MODULES = _modules()


def _layer(module: str) -> int:
    for prefix in sorted(LAYERS, key=len, reverse=True):
        if module == prefix or module.startswith(prefix + "."):
            return LAYERS[prefix]
    raise AssertionError(f"{module}: not in any layer; add it to LAYERS in {__file__}")


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _resolve(module: str, base: str, name: str | None) -> str:
    """The uavtrack module an import names: ``from base import name`` is the submodule
    ``base.name`` when there is one, else ``base``."""
    if name is not None and f"{base}.{name}" in MODULES:
        return f"{base}.{name}"
    return base


def _imports(module: str) -> list[tuple[str, int, bool]]:
    """(imported uavtrack module, line, at module level) of every import that runs."""
    tree = ast.parse(MODULES[module].read_text(encoding="utf-8"))
    package = module if MODULES[module].name == "__init__.py" else module.rpartition(".")[0]
    found: list[tuple[str, int, bool]] = []

    def visit(node: ast.AST, top: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and _is_type_checking(child.test):
                for sub in child.orelse:
                    visit(sub, top)
                continue
            if isinstance(child, ast.Import):
                found.extend((a.name, child.lineno, top) for a in child.names
                             if a.name.split(".")[0] == "uavtrack")
            elif isinstance(child, ast.ImportFrom):
                base = child.module or ""
                if child.level:
                    anchor = package.rsplit(".", child.level - 1)[0] if child.level > 1 \
                        else package
                    base = f"{anchor}.{base}" if base else anchor
                if base.split(".")[0] == "uavtrack":
                    found.extend((_resolve(module, base, a.name), child.lineno, top)
                                 for a in child.names)
            inner = top and not isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef |
                                           ast.Lambda)
            visit(child, inner)

    visit(tree, True)
    return found


@pytest.mark.parametrize("module", sorted(set(MODULES) - FACADE))
def test_no_import_runs_against_the_layer_order(module: str) -> None:
    mine = _layer(module)
    upward = [f"line {line}: {target} (layer {_layer(target)})"
              for target, line, _ in _imports(module)
              if target not in FACADE and _layer(target) > mine]
    assert not upward, f"{module} (layer {mine}) imports upward: " + "; ".join(upward)


def test_no_import_cycle_at_load_time() -> None:
    graph = {m: sorted({t for t, _, top in _imports(m) if top and t in MODULES and t != m})
             for m in MODULES if m not in FACADE}
    state: dict[str, int] = {}
    stack: list[str] = []

    def dfs(m: str) -> None:
        state[m] = 1
        stack.append(m)
        for t in graph.get(m, []):
            if state.get(t) == 1:
                cycle = [*stack[stack.index(t):], t]
                raise AssertionError("import cycle: " + " → ".join(cycle))
            if t not in state:
                dfs(t)
        stack.pop()
        state[m] = 2

    for m in graph:
        if m not in state:
            dfs(m)


def test_the_checker_sees_upward_and_lazy_imports(tmp_path: Path) -> None:
    """The parser finds a lazy import inside a function and skips TYPE_CHECKING blocks."""
    src = ("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from uavtrack.cli import x\n"
           "def f():\n    from uavtrack.sim import y\n")
    path = tmp_path / "probe.py"
    path.write_text(src, encoding="utf-8")
    MODULES["uavtrack.model.probe"] = path
    try:
        got = _imports("uavtrack.model.probe")
    finally:
        del MODULES["uavtrack.model.probe"]
    assert got == [("uavtrack.sim", 5, False)]
    assert _layer("uavtrack.sim.targets.road") == 6 > _layer("uavtrack.model")
