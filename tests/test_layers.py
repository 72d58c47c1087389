"""The package's layers, as drawn in docs/architecture.md, checked against its imports.

:data:`LAYERS` is the one statement of the layer order, top to bottom; the picture under
"## Layers" in docs/architecture.md lists the same packages in the same order (checked below).
Each layer is a set of module prefixes: a module belongs to the layer of its longest matching
prefix, so a new file in a package (a split module) is placed by its package, never by name.

Every module of ``kicksim`` is parsed with :mod:`ast` (nothing is imported) and each of its
imports of a ``kicksim`` module becomes an edge:

- ``import a.b.c`` and ``from a.b import c`` name the module ``a.b.c`` when it is one, else the
  module ``a.b`` (``c`` is an attribute of it); relative imports are resolved against the module.
- Lazy imports (inside functions or methods, or under ``if``/``try``) count exactly like
  module-level ones, for the layer order and for cycles: deferring an import saves start-up time
  (pybullet, pandas) but is still a dependency.
- A ``"kicksim.module:attribute"`` string (the lazy references that the kind, strategy and kick
  model registries resolve: ``trial=``, ``worker_init=``, ``check=``, ``STRATEGY_REFS``,
  ``MODEL_REFS``) counts for the layer order, so that a kind cannot name a trial above itself;
  it is left out of the cycle check, since a registry naming the plugins that import it is the
  point of the reference.
- ``kicksim/__init__.py`` is the package's face. Every import of any kicksim module runs it, so it
  sits in the bottom layer and imports nothing of kicksim at module level (checked below); its
  lazy re-exports (``kicksim.open_run`` and friends, imported by ``__getattr__`` on first use)
  are the public entry points and are left out of the graph.

A module may import its own layer and the layers below it; no two modules may import each other,
directly or through others.
"""

from __future__ import annotations

import ast
import functools
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "kicksim"

LAYERS: tuple[tuple[str, ...], ...] = (
    ("kicksim.cli", "kicksim.__main__", "kicksim.commands"),
    ("kicksim.analysis",),
    ("kicksim.calibration",),
    ("kicksim.experiment",),
    ("kicksim.kinds",),
    ("kicksim.scenarios",),
    ("kicksim.strategies",),
    ("kicksim.outcome",),
    ("kicksim.sim",),
    ("kicksim.robot",),
    ("kicksim.core",),
    ("kicksim.toolkit", "kicksim.errors", "kicksim.paths", "kicksim"),
)
"""Top to bottom. A module may import modules of its own layer and of the layers below it."""

_REF = re.compile(r"^(kicksim(?:\.\w+)+):\w+(?:\.\w+)*$")


def _modules() -> dict[str, Path]:
    """Every module and package of kicksim by dotted name (namespace packages included)."""
    mods: dict[str, Path] = {}
    for p in sorted(PACKAGE.rglob("*.py")):
        parts = list(p.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        mods[".".join(parts)] = p
        for i in range(2, len(parts)):
            mods.setdefault(".".join(parts[:i]), p.parent)  # a package without __init__.py
    return mods


MODULES = _modules()


def layer_of(module: str) -> int:
    best, found = -1, None
    for i, prefixes in enumerate(LAYERS):
        for pre in prefixes:
            if (module == pre or module.startswith(pre + ".")) and len(pre) > best:
                best, found = len(pre), i
    assert found is not None, f"{module} is in no layer of LAYERS"
    return found


def _target(name: str) -> str | None:
    """The kicksim module that an imported dotted name refers to."""
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


@functools.cache
def _tree(module: str) -> ast.Module:
    path = MODULES[module]
    return ast.parse(path.read_text(encoding="utf-8"), filename=str(path))


def _in_function(tree: ast.AST) -> set[int]:
    """ids of the nodes inside a function body (the lazy imports)."""
    inner: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            inner.update(id(n) for n in ast.walk(node) if n is not node)
    return inner


def imports(module: str) -> list[tuple[str, int, str]]:
    """(imported kicksim module, line, how) for every import of ``module``; how is "module"
    (a module-level import statement), "lazy" (one inside a function) or "ref" (a
    ``"module:attr"`` string)."""
    path = MODULES[module]
    if path.is_dir():
        return []
    tree = _tree(module)
    lazy = _in_function(tree)
    is_pkg = path.name == "__init__.py"
    out = []
    for node in ast.walk(tree):
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split(".") if is_pkg else module.split(".")[:-1]
                base = base[: len(base) - (node.level - 1)]
                src = ".".join(base + ([node.module] if node.module else []))
            else:
                src = node.module or ""
            for a in node.names:
                full = f"{src}.{a.name}"
                names.append(full if full in MODULES else src)
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            m = _REF.match(node.value)
            if m and _target(m.group(1)):
                out.append((_target(m.group(1)), node.lineno, "ref"))
            continue
        else:
            continue
        how = "lazy" if id(node) in lazy else "module"
        for n in names:
            if n == "kicksim" or n.startswith("kicksim."):
                t = _target(n)
                if t and t != module:
                    out.append((t, node.lineno, how))
    return sorted(set(out))


@functools.cache
def graph() -> dict[str, list[tuple[str, int, str]]]:
    g = {m: imports(m) for m in MODULES}
    g["kicksim"] = [e for e in g["kicksim"] if e[2] == "module"]  # the face's lazy re-exports
    return g


def _cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    counter = 0
    for start in sorted(edges):
        if start in index:
            continue
        work = [(start, iter(sorted(edges[start])))]
        index[start] = low[start] = counter
        counter += 1
        stack.append(start)
        on.add(start)
        while work:
            v, it = work[-1]
            for w in it:
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(edges.get(w, ())))))
                    break
                if w in on:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on.discard(w)
                        comp.append(w)
                        if w == v:
                            break
                    if len(comp) > 1:
                        out.append(sorted(comp))
    return out


def test_every_module_has_a_layer():
    for m in MODULES:
        layer_of(m)


def test_no_import_against_the_layer_order():
    bad = []
    for m, edges in graph().items():
        for t, line, how in edges:
            if layer_of(t) < layer_of(m):
                bad.append(
                    f"{MODULES[m].relative_to(ROOT)}:{line}: {m} ({'/'.join(LAYERS[layer_of(m)])}) "
                    f"imports {t} ({'/'.join(LAYERS[layer_of(t)])}) [{how}]"
                )
    assert not bad, "imports upwards:\n" + "\n".join(bad)


def test_no_import_cycle():
    edges = {m: {t for t, _, how in e if how != "ref"} for m, e in graph().items()}
    cycles = _cycles(edges)
    assert not cycles, "import cycles:\n" + "\n".join(" <-> ".join(c) for c in cycles)


def test_the_package_face_imports_nothing_at_module_level():
    """Except the compiled-module guard, which has to run before any submodule is imported and
    itself imports only the standard library (kicksim/compiled.py)."""
    assert [e[0] for e in imports("kicksim") if e[2] == "module"] == ["kicksim.compiled"]
    assert imports("kicksim.compiled") == []


@functools.cache
def _defined(module: str) -> frozenset[str]:
    """The names a module defines at module level (also under ``if``/``try``/``with``)."""
    path = MODULES[module]
    if path.is_dir():
        return frozenset()
    names: set[str] = set()

    def targets(t):
        if isinstance(t, ast.Name):
            names.add(t.id)
        elif isinstance(t, (ast.Tuple, ast.List)):
            for e in t.elts:
                targets(e)

    def visit(body):
        for node in body:
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                names.add(node.name)
            elif isinstance(node, ast.Assign):
                for t in node.targets:
                    targets(t)
            elif isinstance(node, (ast.AnnAssign, ast.AugAssign)):
                targets(node.target)
            elif isinstance(node, (ast.Import, ast.ImportFrom)):
                names.update((a.asname or a.name).split(".")[0] for a in node.names)
            for field in ("body", "orelse", "finalbody", "handlers"):
                if isinstance(node, (ast.If, ast.Try, ast.With, ast.ExceptHandler)):
                    visit(getattr(node, field, []) or [])

    visit(_tree(module).body)
    return frozenset(names)


def test_every_imported_name_and_reference_exists():
    """``from kicksim.m import name`` names a submodule or something m defines, and a
    ``"kicksim.m:attr"`` reference names a module and its attribute: checked without importing,
    so a lazy import or a reference that no test runs cannot dangle after a file moves."""
    bad = []
    for m, path in MODULES.items():
        if path.is_dir():
            continue
        for node in ast.walk(_tree(m)):
            where = f"{path.relative_to(ROOT)}:{getattr(node, 'lineno', '?')}"
            if (
                isinstance(node, ast.ImportFrom)
                and not node.level
                and (node.module or "").startswith("kicksim")
            ):
                if node.module not in MODULES:
                    bad.append(f"{where}: no module {node.module}")
                    continue
                defined = _defined(node.module)
                for a in node.names:
                    if f"{node.module}.{a.name}" not in MODULES and a.name not in defined | {"*"}:
                        if "__getattr__" not in defined:
                            bad.append(f"{where}: {node.module} defines no {a.name}")
            elif isinstance(node, ast.Import):
                for a in node.names:
                    if a.name.startswith("kicksim") and a.name not in MODULES:
                        bad.append(f"{where}: no module {a.name}")
            elif (
                isinstance(node, ast.Constant)
                and isinstance(node.value, str)
                and _REF.match(node.value)
            ):
                mod, _, attr = node.value.partition(":")
                if mod not in MODULES:
                    bad.append(f"{where}: reference {node.value!r}: no module {mod}")
                elif attr.split(".")[0] not in _defined(mod):
                    bad.append(f"{where}: reference {node.value!r}: {mod} defines no {attr}")
    assert not bad, "\n".join(bad)


def test_a_cycle_and_an_upward_import_are_caught():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []
    assert layer_of("kicksim.core.stats") > layer_of("kicksim.experiment.runner")
    assert layer_of("kicksim.robot.any_new_module") == layer_of("kicksim.robot")
    assert layer_of("kicksim") == len(LAYERS) - 1


def _drawn_layers() -> list[tuple[str, ...]]:
    """The first column of the picture under "## Layers" in docs/architecture.md, as module
    prefixes: ``kicksim/cli.py, commands/`` -> ("kicksim.cli", "kicksim.commands")."""
    text = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    section = text.split("\n## Layers\n", 1)[1]
    block = section.split("```", 2)[1]
    rows = []
    for line in block.splitlines()[1:]:
        if not line or line.startswith(" "):
            continue  # a continuation line of the description column
        head = re.split(r"\s{2,}", line.strip())[0]
        row = []
        for item in head.split(","):
            item = item.strip().removeprefix("kicksim/").rstrip("/").removesuffix(".py")
            row.append("kicksim" if item == "__init__" else f"kicksim.{item}")
        rows.append(tuple(row))
    return rows


def test_the_drawn_layers_are_the_checked_ones():
    assert [set(r) for r in _drawn_layers()] == [set(r) for r in LAYERS]
