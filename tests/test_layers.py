"""The package's layers: no module imports (at run time, at load or lazily) a module of a layer
not below its own, and no modules import each other in a cycle, lazily or not.

**What counts as an import.** Every ``import`` and ``from … import`` statement that can run,
at module level or inside a function; ``importlib.import_module(…)`` and ``__import__(…)``
calls whose module name the checker can read (a literal; an f-string with a literal package
prefix, which counts as importing every module under that prefix; or a subscript of a
module-level dict of literal names, which counts as importing all of them). A dynamic import
whose name it cannot read is itself a violation. Imports under ``if TYPE_CHECKING:`` never run
and are ignored.

**Facades.** A name imported from a package (``from uavtrack import solve``,
``from uavtrack.sim import simulate``) is an import of the module the package's ``__init__``
takes it from, followed through the ``__init__`` files' own ``from .m import X`` statements,
recursively: ``from uavtrack import solve`` imports :mod:`uavtrack.solver`. Importing the
package itself (``import uavtrack.sim``, or a name its ``__init__`` defines) imports its
``__init__``, which sits above every module of the package: a module never imports its own
package's ``__init__``.

**The order.** :data:`LAYERS` gives, for the package and for every subpackage, its modules and
subpackages in layers, bottom up; a module may import only from layers strictly below its own,
compared in the innermost package holding both (``uavtrack.sim.run`` may import
``uavtrack.config``, as ``sim`` is above ``config`` in ``uavtrack``; and ``uavtrack.sim.gimbal``,
as ``gimbal`` is below ``run`` in ``uavtrack.sim``). Modules of one layer do not import each
other. Every module must be placed.

The checker is a set of functions of a package folder (:func:`check_layers`,
:func:`find_cycles`): the tests below run them on the installed package and, to show that they
can fail, on copies with planted violations.
"""

from __future__ import annotations

import ast
import re
import shutil
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import pytest

import uavtrack

ROOT = Path(uavtrack.__file__).parent

Layers = Mapping[str, tuple[tuple[str, ...], ...]]

LAYERS: Layers = {
    "uavtrack": (
        ("exceptions", "_core"),
        ("_utils",),
        ("config",),
        ("model",),
        ("policy",),
        ("solver",),
        ("verify",),
        ("sim",),
        ("evaluate", "identify", "plots"),
        ("identify_roll", "job", "report"),
        ("design_search",),
        ("cli",),
        ("__main__",),
    ),
    "uavtrack.config": (
        ("toml", "tables"),
        ("presets", "validate"),
        ("load",),
        ("schema",),
    ),
    "uavtrack.identify": (
        ("configs", "roll", "smooth", "window"),
        ("holds",),
        ("estimate", "heldout", "output"),
        ("debias",),
        ("fit",),
    ),
    "uavtrack._utils": (
        ("angles", "checks", "choices", "format", "io", "memory", "progress", "sampling"),
        ("fields",),
    ),
    "uavtrack.policy": (
        ("_npz", "binary"),
        ("tables",),
        ("file",),
        ("library",),
    ),
    "uavtrack.verify": (
        ("grid", "report"),
        ("values",),
        ("binary", "game", "stochastic", "tables"),
    ),
    "uavtrack.sim": (
        ("_checks", "streams", "aircraft", "metrics", "gimbal", "jsbsim", "tracker"),
        ("truth", "trajectory", "controllers", "sensor", "_stonesoup"),
        ("targets", "vision"),
        ("_parallel",),
        ("run",),
        ("baselines",),
    ),
    "uavtrack.sim.targets": (
        ("base",),
        ("evasive", "replay", "road", "stochastic", "sumo"),
    ),
    "uavtrack.design_search": (
        ("space",),
        ("store", "unit"),
        ("search",),
        ("output",),
    ),
    "uavtrack.cli": (
        ("_args",),
        ("_sim",),
        (
            "design",
            "evaluate",
            "export",
            "fit_target",
            "identify_roll",
            "info",
            "plot",
            "run",
            "simulate",
            "solve",
            "target_track",
            "verify",
        ),
    ),
}
"""Bottom up, per package: the layers of its modules and subpackages (names relative to the
package). A package's ``__init__`` is above them all."""

ALLOWED: Mapping[tuple[str, str], str] = {}
"""Known violations, (importing module, imported module) → why it is allowed for now. Each
must still occur: a fixed one is a stale entry, and
:func:`test_allowed_exceptions_still_occur` fails."""


# ------------------------------------------------------------------------------------------------
# The checker


@dataclass(frozen=True)
class Edge:
    """One import: ``source`` imports ``target`` at ``line`` (``lazy``: inside a function), by
    the statement or call ``how``."""

    source: str
    target: str
    line: int
    lazy: bool
    how: str

    def where(self) -> str:
        """``module line N (in a function): statement``, for messages."""
        lazy = " (in a function)" if self.lazy else ""
        return f"{self.source} line {self.line}{lazy}: {self.how}"


def discover(root: Path) -> dict[str, Path]:
    """Module name → file of every module of the package in folder ``root`` (named as the
    package); a compiled extension counts as a module (its ``.pyi`` stub or library)."""
    pkg = root.name
    out: dict[str, Path] = {}
    for path in sorted(root.rglob("*.py")):
        parts = [pkg, *path.relative_to(root).with_suffix("").parts]
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    for path in sorted(root.rglob("*")):
        if path.suffix in (".pyi", ".so", ".pyd"):
            rel = path.relative_to(root)
            name = ".".join([pkg, *rel.parent.parts, path.name.split(".")[0]])
            out.setdefault(name, path)
    return out


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


class Package:
    """The modules of the package in folder ``root`` and the imports each runs."""

    def __init__(self, root: Path) -> None:
        self.root = root
        self.name = root.name
        self.files = discover(root)
        self.packages = {m for m, p in self.files.items() if p.name == "__init__.py"}
        self._edges: dict[str, list[Edge]] = {}
        self._problems: dict[str, list[str]] = {}
        self._bindings: dict[str, dict[str, tuple[str, str | None]]] = {}

    def ours(self, module: str) -> bool:
        """Whether ``module`` names this package or a module in it."""
        return module == self.name or module.startswith(self.name + ".")

    def _nodes(self, module: str) -> _Walk:
        path = self.files[module]
        if path.suffix != ".py":
            return _Walk((), {})
        return _walk(path.read_text(encoding="utf-8"))

    def _anchor(self, module: str, level: int) -> str:
        """The package a relative import of ``level`` dots in ``module`` starts from."""
        package = module if module in self.packages else module.rpartition(".")[0]
        for _ in range(level - 1):
            package = package.rpartition(".")[0]
        return package

    def _absolute(self, module: str, base: str | None, level: int) -> str:
        if not level:
            return base or ""
        anchor = self._anchor(module, level)
        return f"{anchor}.{base}" if base else anchor

    def bindings(self, facade: str) -> dict[str, tuple[str, str | None]]:
        """The names a package's ``__init__`` binds by importing at module level (outside
        ``if TYPE_CHECKING:``): name → (module imported from, its name there; None for
        ``import a.b as name``)."""
        if facade not in self._bindings:
            out: dict[str, tuple[str, str | None]] = {}
            for node, lazy in self._nodes(facade).nodes:
                if lazy:
                    continue
                if isinstance(node, ast.ImportFrom):
                    base = self._absolute(facade, node.module, node.level)
                    for a in node.names:
                        if a.name != "*":
                            out[a.asname or a.name] = (base, a.name)
                elif isinstance(node, ast.Import):
                    for a in node.names:
                        if a.asname:
                            out[a.asname] = (a.name, None)
            self._bindings[facade] = out
        return self._bindings[facade]

    def origin(self, module: str, name: str, seen: frozenset[tuple[str, str]] = frozenset()) -> str:
        """The module that ``from module import name`` really imports: the submodule
        ``module.name`` if there is one; for a package, the module its ``__init__`` takes
        ``name`` from (recursively); else ``module`` itself."""
        if f"{module}.{name}" in self.files:
            return f"{module}.{name}"
        if module in self.packages and (module, name) not in seen:
            bound = self.bindings(module).get(name)
            if bound is not None:
                base, original = bound
                if original is None:
                    return base
                return self.origin(base, original, seen | {(module, name)})
        return module

    def edges(self, module: str) -> list[Edge]:
        """Every import of a module of this package that ``module`` runs (not those under
        ``if TYPE_CHECKING:``), names through facades resolved to their modules."""
        if module not in self._edges:
            self._scan(module)
        return self._edges[module]

    def problems(self, module: str) -> list[str]:
        """Dynamic imports in ``module`` whose module name the checker cannot read."""
        if module not in self._problems:
            self._scan(module)
        return self._problems[module]

    def _scan(self, module: str) -> None:
        edges: list[Edge] = []
        problems: list[str] = []
        self._edges[module], self._problems[module] = edges, problems
        walk = self._nodes(module)
        tables = walk.tables

        def add(target: str, node: ast.AST, lazy: bool) -> None:
            if self.ours(target):
                edges.append(
                    Edge(
                        module,
                        target,
                        node.lineno,
                        lazy,  # type: ignore[attr-defined]
                        ast.unparse(node),
                    )
                )

        def dynamic(call: ast.Call, lazy: bool) -> None:
            func = call.func
            fname = (
                func.attr
                if isinstance(func, ast.Attribute)
                else func.id
                if isinstance(func, ast.Name)
                else None
            )
            args = {i: a for i, a in enumerate(call.args)}
            kw = {k.arg: k.value for k in call.keywords}
            name = args.get(0, kw.get("name"))
            level = 0
            fromlist: list[str] = []
            if fname == "import_module":
                package = args.get(1, kw.get("package"))
                pkg = package.value if isinstance(package, ast.Constant) else None
            else:
                pkg = module if module in self.packages else module.rpartition(".")[0]
                lvl = args.get(4, kw.get("level"))
                if isinstance(lvl, ast.Constant) and isinstance(lvl.value, int):
                    level = lvl.value
                fl = args.get(3, kw.get("fromlist"))
                if isinstance(fl, ast.List | ast.Tuple):
                    fromlist = [
                        e.value
                        for e in fl.elts
                        if isinstance(e, ast.Constant) and isinstance(e.value, str)
                    ]
            names = _literal_names(name, tables)
            if names is None:
                problems.append(
                    f"{module} line {call.lineno}: {ast.unparse(call)}: a dynamic "
                    "import whose module name the checker cannot read (use a "
                    "literal name)"
                )
                return
            for n in names:
                if n.endswith("."):  # an f-string's literal prefix: any module under it
                    for m in self.files:
                        if m.startswith(n):
                            add(m, call, lazy)
                    continue
                if fname == "import_module" and n.startswith("."):
                    dots = len(n) - len(n.lstrip("."))
                    if not isinstance(pkg, str):
                        problems.append(
                            f"{module} line {call.lineno}: {ast.unparse(call)}: a "
                            "relative import_module without a literal package"
                        )
                        continue
                    anchor = pkg
                    for _ in range(dots - 1):
                        anchor = anchor.rpartition(".")[0]
                    rest = n[dots:]
                    n = f"{anchor}.{rest}" if rest else anchor
                elif level:
                    anchor = self._anchor(module, level)
                    n = f"{anchor}.{n}" if n else anchor
                add(n, call, lazy)
                for item in fromlist:
                    add(self.origin(n, item), call, lazy)

        for node, lazy in walk.nodes:
            if isinstance(node, ast.Import):
                for a in node.names:
                    add(a.name, node, lazy)
            elif isinstance(node, ast.ImportFrom):
                base = self._absolute(module, node.module, node.level)
                for a in node.names:
                    add(base if a.name == "*" else self.origin(base, a.name), node, lazy)
            elif isinstance(node, ast.Call):
                dynamic(node, lazy)


@dataclass(frozen=True)
class _Walk:
    """The import statements and dynamic-import calls of a module that can run (with whether
    each is inside a function), and its module-level dicts of literal names."""

    nodes: tuple[tuple[ast.Import | ast.ImportFrom | ast.Call, bool], ...]
    tables: dict[str, list[str]]


@cache
def _walk(text: str) -> _Walk:
    """:class:`_Walk` of the module source ``text`` (cached: the planted copies share most)."""
    tree = ast.parse(text)
    found: list[tuple[ast.Import | ast.ImportFrom | ast.Call, bool]] = []

    def visit(node: ast.AST, lazy: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and _is_type_checking(child.test):
                for sub in child.orelse:
                    visit(sub, lazy)
                continue
            if isinstance(child, ast.Import | ast.ImportFrom):
                found.append((child, lazy))
            elif isinstance(child, ast.Call):
                func = child.func
                name = (
                    func.attr
                    if isinstance(func, ast.Attribute)
                    else func.id
                    if isinstance(func, ast.Name)
                    else None
                )
                if name in ("import_module", "__import__"):
                    found.append((child, lazy))
            inner = lazy or isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda)
            visit(child, inner)

    visit(tree, False)
    return _Walk(tuple(found), _literal_tables(tree))


def _literal_tables(tree: ast.Module) -> dict[str, list[str]]:
    """Module-level ``NAME = {key: "literal", …}`` dicts whose values are all strings."""
    out: dict[str, list[str]] = {}
    for node in tree.body:
        target, value = None, None
        if isinstance(node, ast.Assign) and len(node.targets) == 1:
            target, value = node.targets[0], node.value
        elif isinstance(node, ast.AnnAssign):
            target, value = node.target, node.value
        if isinstance(target, ast.Name) and isinstance(value, ast.Dict):
            vals = [
                v.value
                for v in value.values
                if isinstance(v, ast.Constant) and isinstance(v.value, str)
            ]
            if len(vals) == len(value.values):
                out[target.id] = vals
    return out


def _literal_names(node: ast.expr | None, tables: Mapping[str, list[str]]) -> list[str] | None:
    """The module names a dynamic import's name argument can hold, or None if unreadable; a
    name ending in a dot is a prefix (the literal start of an f-string)."""
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return [node.value]
    if isinstance(node, ast.JoinedStr) and node.values:
        head = node.values[0]
        if (
            isinstance(head, ast.Constant)
            and isinstance(head.value, str)
            and head.value.endswith(".")
        ):
            return [head.value]
        return None
    if (
        isinstance(node, ast.Subscript)
        and isinstance(node.value, ast.Name)
        and node.value.id in tables
    ):
        return list(tables[node.value.id])
    return None


def _chain(module: str, pkg: Package) -> list[tuple[str, str]]:
    """(package, unit) pairs from the top: ``uavtrack.sim.run`` is in unit ``sim`` of
    ``uavtrack`` and unit ``run`` of ``uavtrack.sim``; a package's own ``__init__`` is the unit
    ``__init__`` of the package."""
    parts = module.split(".")
    out = [(".".join(parts[:i]), parts[i]) for i in range(1, len(parts))]
    if module in pkg.packages:
        out.append((module, "__init__"))
    return out


def rank(package: str, unit: str, layers: Layers) -> int:
    """The layer number of ``unit`` in ``package`` (its ``__init__``: above every layer)."""
    spec = layers.get(package)
    if spec is None:
        raise LookupError(f"package {package} has no layer order: add it to LAYERS")
    if unit == "__init__":
        return len(spec)
    for k, layer in enumerate(spec):
        if unit in layer:
            return k
    raise LookupError(f"{package}.{unit} is in no layer of {package}: add it to LAYERS")


def judge(edge: Edge, pkg: Package, layers: Layers) -> str | None:
    """Why ``edge`` runs against the layer order, or None if it does not."""
    if edge.target == edge.source:
        return None
    if edge.target not in pkg.files:
        return f"{edge.where()}: imports {edge.target}, which does not exist"
    a, b = _chain(edge.source, pkg), _chain(edge.target, pkg)
    for (pa, ua), (pb, ub) in zip(a, b, strict=False):
        if (pa, ua) != (pb, ub):
            ra, rb = rank(pa, ua, layers), rank(pb, ub, layers)
            if rb < ra:
                return None
            what = f"{pa}'s __init__" if ub == "__init__" else f"{ub} (layer {rb} of {pa})"
            return f"{edge.where()}: imports {edge.target}: {what} is not below {ua} (layer {ra})"
    return None


def check_layers(
    root: Path, layers: Layers = LAYERS, allowed: Iterable[tuple[str, str]] = ()
) -> list[str]:
    """Every import of the package in ``root`` that runs against ``layers`` (except the
    ``allowed`` (source, target) pairs), every module not placed, every unreadable dynamic
    import; one message each."""
    pkg = Package(root)
    allowed = set(allowed)
    out: list[str] = []
    for module in pkg.files:
        for name, unit in _chain(module, pkg):
            try:
                rank(name, unit, layers)
            except LookupError as e:
                out.append(f"{module}: {e}")
                break
    for module in pkg.files:
        out += pkg.problems(module)
        for edge in pkg.edges(module):
            if (edge.source, edge.target) in allowed:
                continue
            try:
                why = judge(edge, pkg, layers)
            except LookupError as e:
                why = f"{edge.where()}: {e}"
            if why:
                out.append(why)
    return list(dict.fromkeys(out))


def import_graph(root: Path, allowed: Iterable[tuple[str, str]] = ()) -> dict[str, list[Edge]]:
    """Module → the imports it runs of other modules of the package (first statement per
    target), the ``allowed`` pairs left out."""
    pkg = Package(root)
    allowed = set(allowed)
    graph: dict[str, list[Edge]] = {}
    for module in pkg.files:
        first: dict[str, Edge] = {}
        for e in pkg.edges(module):
            if e.target != module and e.target in pkg.files and (e.source, e.target) not in allowed:
                first.setdefault(e.target, e)
        graph[module] = list(first.values())
    return graph


def find_cycles(root: Path, allowed: Iterable[tuple[str, str]] = ()) -> list[list[Edge]]:
    """The import cycles (each as its edges, in order) of the package in ``root``: per strongly
    connected group of modules, the shortest cycle through each of its modules (without
    repeats). Imports inside functions count, TYPE_CHECKING ones do not."""
    graph = import_graph(root, allowed)
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    groups: list[set[str]] = []

    def strong(v: str) -> None:  # Tarjan
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for e in graph[v]:
            w = e.target
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = set()
            while True:
                w = stack.pop()
                on.discard(w)
                group.add(w)
                if w == v:
                    break
            if len(group) > 1:
                groups.append(group)

    for v in graph:
        if v not in index:
            strong(v)
    cycles: list[list[Edge]] = []
    seen: set[frozenset[tuple[str, str]]] = set()
    for group in groups:
        for start in sorted(group):
            cycle = _shortest_cycle(graph, group, start)
            key = frozenset((e.source, e.target) for e in cycle)
            if key not in seen:
                seen.add(key)
                cycles.append(cycle)
    return cycles


def _shortest_cycle(graph: Mapping[str, list[Edge]], group: set[str], start: str) -> list[Edge]:
    """The shortest cycle through ``start`` within ``group`` (breadth first), rotated to begin
    at its smallest module name."""
    prev: dict[str, Edge] = {}
    frontier = [start]
    found: Edge | None = None
    while frontier and found is None:
        nxt = []
        for v in frontier:
            for e in graph[v]:
                if e.target == start:
                    found = e
                    break
                if e.target in group and e.target not in prev:
                    prev[e.target] = e
                    nxt.append(e.target)
            if found:
                break
        frontier = nxt
    assert found is not None
    path = [found]
    while path[0].source != start:
        path.insert(0, prev[path[0].source])
    k = min(range(len(path)), key=lambda i: path[i].source)
    return path[k:] + path[:k]


def describe_cycle(cycle: list[Edge]) -> str:
    """``a → b → a`` with each import's line and statement."""
    names = " → ".join([cycle[0].source, *(e.target for e in cycle)])
    return names + " (" + "; ".join(e.where() for e in cycle) + ")"


def stale_allowances(root: Path, allowed: Iterable[tuple[str, str]]) -> list[tuple[str, str]]:
    """The ``allowed`` (source, target) pairs that no import of the package in ``root`` makes."""
    pkg = Package(root)
    made = {(e.source, e.target) for m in pkg.files for e in pkg.edges(m)}
    return [pair for pair in allowed if pair not in made]


def layer_names(layers: Layers) -> dict[str, set[str]]:
    """Package → the names its layers place."""
    return {p: {u for layer in spec for u in layer} for p, spec in layers.items()}


# ------------------------------------------------------------------------------------------------
# The package as it is


def test_no_import_runs_against_the_layer_order() -> None:
    problems = check_layers(ROOT, LAYERS, ALLOWED)
    assert not problems, "imports against the layer order:\n" + "\n".join(problems)


def test_no_import_cycle() -> None:
    cycles = find_cycles(ROOT, ALLOWED)
    assert not cycles, "import cycles:\n" + "\n".join(map(describe_cycle, cycles))


def test_allowed_exceptions_still_occur() -> None:
    stale = stale_allowances(ROOT, ALLOWED)
    assert not stale, f"fixed: remove these entries from ALLOWED in {__file__}: {stale}"


def test_the_layers_name_every_module_and_only_those() -> None:
    pkg = Package(ROOT)
    for package, names in layer_names(LAYERS).items():
        assert package in pkg.packages, f"LAYERS names {package}, which is not a package"
        units = {m.rpartition(".")[2] for m in pkg.files if m.rpartition(".")[0] == package}
        assert names == units, (
            f"{package}: LAYERS places {sorted(names - units)} (no such "
            f"module) and misses {sorted(units - names)}"
        )
    assert set(LAYERS) == pkg.packages


def test_every_package_of_more_than_six_modules_has_sub_layers() -> None:
    pkg = Package(ROOT)
    for package in pkg.packages:
        inside = [m for m in pkg.files if m.startswith(package + ".")]
        if len(inside) + 1 > 6:
            assert len(LAYERS[package]) > 1, f"{package}: {len(inside) + 1} modules, one layer"


@pytest.mark.parametrize("package", ["uavtrack.sim", "uavtrack.config"])
def test_the_package_docstring_lists_its_modules_bottom_up(package: str) -> None:
    """The ``__init__`` docstrings of ``uavtrack.sim`` and ``uavtrack.config`` name each of
    their modules once, one per item, in an order the layers allow (each imports only modules
    listed before it)."""
    init = ROOT.joinpath(*package.split(".")[1:], "__init__.py")
    doc = ast.get_docstring(ast.parse(init.read_text(encoding="utf-8"))) or ""
    listed = re.findall(r"^- :mod:`\.(\w+)`", doc, flags=re.MULTILINE)
    assert sorted(listed) == sorted(layer_names(LAYERS)[package])
    ranks = [rank(package, u, LAYERS) for u in listed]
    assert ranks == sorted(ranks), list(zip(listed, ranks, strict=True))


def test_the_package_needs_no_allowance() -> None:
    """The sim/run ↔ sim/_parallel lazy cycle, once the one allowed exception, is gone: with no
    allowance at all the checker finds no violation and no cycle."""
    assert check_layers(ROOT, LAYERS) == []
    assert find_cycles(ROOT) == []


# ------------------------------------------------------------------------------------------------
# Planted violations: a copy of the package, one bad import added, and what the checker says


@pytest.fixture
def copy(tmp_path: Path) -> Path:
    """A copy of the package's sources (and its extension's stub) under ``tmp_path``."""
    dest = tmp_path / ROOT.name
    shutil.copytree(ROOT, dest, ignore=shutil.ignore_patterns("__pycache__", "*.so", "*.pyd"))
    assert check_layers(dest, LAYERS, ALLOWED) == []
    return dest


def plant(root: Path, file: str, code: str) -> int:
    """Appends ``code`` to ``root/file``; returns the line number of its first line."""
    path = root / file
    text = path.read_text(encoding="utf-8")
    if not text.endswith("\n"):
        text += "\n"
    path.write_text(text + code, encoding="utf-8")
    return text.count("\n") + 1


def one(problems: list[str], *fragments: str) -> str:
    """The one problem that holds every fragment."""
    hits = [p for p in problems if all(f in p for f in fragments)]
    assert len(hits) == 1, f"{fragments} in {problems}"
    return hits[0]


def test_planted_upward_import_at_module_level(copy: Path) -> None:
    line = plant(copy, "model.py", "from uavtrack.sim.run import simulate\n")
    got = one(check_layers(copy, LAYERS, ALLOWED), f"uavtrack.model line {line}:")
    assert got == (
        f"uavtrack.model line {line}: from uavtrack.sim.run import simulate: imports "
        "uavtrack.sim.run: sim (layer 7 of uavtrack) is not below model (layer 3)"
    )


@pytest.mark.parametrize(
    ("statement", "origin"),
    [
        ("from uavtrack import solve", "uavtrack.solver"),
        ("from uavtrack import load_policy", "uavtrack.policy.file"),
        ("from uavtrack.sim import simulate", "uavtrack.sim.run"),
        ("from uavtrack.sim import EvasiveTarget", "uavtrack.sim.targets.evasive"),
        ("from uavtrack.policy import Policy as P", "uavtrack.policy.tables"),
        ("from .policy import load_policy", "uavtrack.policy.file"),
        ("from . import solver", "uavtrack.solver"),
    ],
)
def test_planted_upward_import_through_a_facade(copy: Path, statement: str, origin: str) -> None:
    """Names imported from a package are followed to the module its ``__init__`` (or the
    ``__init__`` it takes them from) imports them from; lazily too."""
    line = plant(copy, "model.py", f"def _planted():\n    {statement}\n") + 1
    got = one(check_layers(copy, LAYERS, ALLOWED), f"uavtrack.model line {line}")
    assert f"(in a function): {statement}: imports {origin}: " in got


@pytest.mark.parametrize(
    ("call", "target"),
    [
        ("importlib.import_module('uavtrack.cli')", "uavtrack.cli"),
        ("import_module('.run', package='uavtrack.sim')", "uavtrack.sim.run"),
        ("importlib.import_module('uavtrack.sim.run')", "uavtrack.sim.run"),
        ("__import__('uavtrack.report')", "uavtrack.report"),
        ("__import__('uavtrack', fromlist=['solve'])", "uavtrack.solver"),
        ("importlib.import_module(f'uavtrack.verify.{name}')", "uavtrack.verify.game"),
        ("importlib.import_module(_PLANTED[name])", "uavtrack.evaluate"),
    ],
)
def test_planted_dynamic_upward_import(copy: Path, call: str, target: str) -> None:
    code = (
        '_PLANTED = {"e": "uavtrack.evaluate"}\n\n\ndef _planted(name):\n'
        f"    import importlib\n    from importlib import import_module\n    return {call}\n"
    )
    line = plant(copy, "exceptions.py", code) + 6
    got = one(
        check_layers(copy, LAYERS, ALLOWED),
        f"uavtrack.exceptions line {line} ",
        f"imports {target}:",
    )
    assert f": {call}: imports {target}: " in got


def test_planted_unreadable_dynamic_import(copy: Path) -> None:
    line = (
        plant(
            copy,
            "model.py",
            "def _planted(name):\n    import importlib\n    importlib.import_module(name)\n",
        )
        + 2
    )
    one(
        check_layers(copy, LAYERS, ALLOWED),
        f"uavtrack.model line {line}:",
        "importlib.import_module(name): a dynamic import whose module name the checker cannot read",
    )


def test_planted_sub_layer_violation_inside_sim(copy: Path) -> None:
    line = plant(copy, "sim/streams.py", "from uavtrack.sim.controllers import LGVF\n")
    got = one(check_layers(copy, LAYERS, ALLOWED), f"uavtrack.sim.streams line {line}:")
    assert got.endswith(
        "imports uavtrack.sim.controllers: controllers (layer 1 of uavtrack.sim) "
        "is not below streams (layer 0)"
    )


def test_planted_import_between_peers(copy: Path) -> None:
    """Modules of one layer do not import each other (here two sim targets)."""
    plant(copy, "sim/targets/road.py", "from uavtrack.sim.targets.replay import ReplayTarget\n")
    one(
        check_layers(copy, LAYERS, ALLOWED),
        "uavtrack.sim.targets.road line",
        "replay (layer 1 of uavtrack.sim.targets) is not below road (layer 1)",
    )


def test_planted_import_of_the_own_facade(copy: Path) -> None:
    plant(copy, "sim/metrics.py", "import uavtrack.sim\n")
    one(
        check_layers(copy, LAYERS, ALLOWED),
        "uavtrack.sim.metrics line",
        "imports uavtrack.sim: uavtrack.sim's __init__ is not below metrics",
    )


def test_planted_lazy_cycle(copy: Path) -> None:
    """A lazy import back (truth imports streams at load; streams imports truth in a
    function): a cycle, with its path, and an upward import."""
    line = plant(
        copy, "sim/streams.py", "def _planted():\n    from uavtrack.sim.truth import fly\n"
    )
    cycles = [describe_cycle(c) for c in find_cycles(copy, ALLOWED)]
    assert len(cycles) == 1, cycles
    assert cycles[0].startswith("uavtrack.sim.streams → uavtrack.sim.truth → uavtrack.sim.streams")
    assert (
        f"uavtrack.sim.streams line {line + 1} (in a function): from uavtrack.sim.truth import fly"
    ) in cycles[0]
    truth = (copy / "sim" / "truth.py").read_text().splitlines()
    at = truth.index("from uavtrack.sim.streams import run_streams") + 1
    assert (
        f"uavtrack.sim.truth line {at}: from uavtrack.sim.streams import run_streams" in cycles[0]
    )
    one(check_layers(copy, LAYERS, ALLOWED), f"uavtrack.sim.streams line {line + 1}")


def test_planted_cycle_is_reported_without_layers(copy: Path) -> None:
    """The cycle check stands alone: a cycle through the facade of a package, with no layer
    order given."""
    plant(copy, "verify/grid.py", "def _planted():\n    from uavtrack.verify import verify\n")
    cycles = [describe_cycle(c) for c in find_cycles(copy)]
    assert any(
        c.startswith(
            "uavtrack.verify → uavtrack.verify.game → uavtrack.verify.grid → uavtrack.verify"
        )
        for c in cycles
    ), cycles


def test_type_checking_imports_are_ignored(copy: Path) -> None:
    plant(
        copy, "model.py", "if TYPE_CHECKING:\n    from uavtrack.cli import main\nelse:\n    pass\n"
    )
    plant(
        copy, "exceptions.py", "import typing\nif typing.TYPE_CHECKING:\n    import uavtrack.sim\n"
    )
    assert check_layers(copy, LAYERS, ALLOWED) == []
    assert find_cycles(copy, ALLOWED) == []


def test_planted_module_outside_the_layers(copy: Path) -> None:
    (copy / "newmod.py").write_text("x = 1\n", encoding="utf-8")
    (copy / "sim" / "newsub").mkdir()
    (copy / "sim" / "newsub" / "__init__.py").write_text("", encoding="utf-8")
    problems = check_layers(copy, LAYERS, ALLOWED)
    one(problems, "uavtrack.newmod: uavtrack.newmod is in no layer of uavtrack")
    one(problems, "uavtrack.sim.newsub: uavtrack.sim.newsub is in no layer of uavtrack.sim")


def test_planted_import_of_a_missing_module(copy: Path) -> None:
    plant(copy, "model.py", "from uavtrack.nowhere import x\n")
    one(check_layers(copy, LAYERS, ALLOWED), "imports uavtrack.nowhere, which does not exist")


def test_a_fixed_exception_is_a_stale_allowance(copy: Path) -> None:
    (copy / "sim" / "_parallel.py").write_text("x = 1\n", encoding="utf-8")
    assert stale_allowances(copy, ALLOWED) == list(ALLOWED)
    assert stale_allowances(ROOT, ALLOWED) == []
