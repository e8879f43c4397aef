"""The package's import rules, read from the source (`ast`), not from a running interpreter:

* nothing under `vlgrasp/` imports `sim_grasp` or the `demo` application, and `sim_grasp`
  does not import the demo (dependencies point one way: demo → sim_grasp → vlgrasp);
* no two modules import each other, directly or through others (no cycle), counting
  imports inside functions too;
* the systems (the first-level folders of `vlgrasp/` and `sim_grasp/`) import each other
  one way: the folder graph has no cycle either.

A failure names the offending edge (`a -> b`, file and line) so it can be fixed where it is.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("vlgrasp", "sim_grasp", "demo")
# package → the packages it may not import
FORBIDDEN = {"vlgrasp": ("sim_grasp", "demo"), "sim_grasp": ("demo",)}


def module_files(root: Path, packages=PACKAGES) -> dict[str, Path]:
    """Dotted module name → source file, for every module of `packages` under `root`."""
    mods = {}
    for pkg in packages:
        for path in sorted((root / pkg).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            mods[".".join(parts)] = path
    return mods


def _targets(node: ast.AST, module: str, is_package: bool, known: set[str]) -> list[str]:
    """The known modules an import statement reaches (`from a import b` reaches `a.b` when
    `b` is a module, else `a`)."""
    if isinstance(node, ast.Import):
        names = [a.name for a in node.names]
    else:
        base = node.module or ""
        if node.level:  # relative: resolve against the importing module's package
            pkg = module.split(".") if is_package else module.split(".")[:-1]
            pkg = pkg[:len(pkg) - (node.level - 1)]
            base = ".".join(pkg + ([node.module] if node.module else []))
        names = [f"{base}.{a.name}" if f"{base}.{a.name}" in known else base
                 for a in node.names]
    out = []
    for name in names:
        while name and name not in known:  # `import a.b.c` of a non-module attribute
            name = name.rpartition(".")[0]
        if name:
            out.append(name)
    return out


def import_graph(root: Path, packages=PACKAGES) -> dict[str, dict[str, int]]:
    """module → {imported module: line of the first such import} over `packages`."""
    files = module_files(root, packages)
    known = set(files)
    graph: dict[str, dict[str, int]] = {}
    for mod, path in files.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        edges: dict[str, int] = {}
        for node in ast.walk(tree):
            if isinstance(node, ast.Import | ast.ImportFrom):
                for target in _targets(node, mod, path.name == "__init__.py", known):
                    if target != mod:
                        edges.setdefault(target, node.lineno)
        graph[mod] = edges
    return graph


def reverse_imports(graph: dict[str, dict[str, int]]) -> list[str]:
    """Every edge from a package into one it may not import, as `a -> b (line n)`."""
    bad = []
    for mod, edges in sorted(graph.items()):
        banned = FORBIDDEN.get(mod.split(".")[0], ())
        for target, line in sorted(edges.items()):
            if target.split(".")[0] in banned:
                bad.append(f"{mod} -> {target} (line {line})")
    return bad


def cycles(graph: dict[str, dict[str, int]]) -> list[list[str]]:
    """The strongly connected components of more than one node (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found = []

    def visit(v: str) -> None:  # recursion depth ≤ the module count (a few hundred)
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, {}):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def describe_cycle(graph: dict[str, dict[str, int]], comp: list[str]) -> str:
    """The edges inside one cycle, `a -> b (line n)`, for the failure message."""
    members = set(comp)
    return "; ".join(f"{a} -> {b} (line {line})" for a in comp
                     for b, line in sorted(graph[a].items()) if b in members)


def system_of(module: str) -> str:
    """The folder a module belongs to: `vlgrasp.dcg.core.model` → `vlgrasp.dcg`."""
    parts = module.split(".")
    return ".".join(parts[:2]) if len(parts) > 1 and parts[0] != "demo" else parts[0]


def system_graph(graph: dict[str, dict[str, int]]) -> dict[str, dict[str, int]]:
    """The graph between systems; an edge keeps the first module import behind it."""
    out: dict[str, dict[str, int]] = {}
    for mod, edges in graph.items():
        a = system_of(mod)
        out.setdefault(a, {})
        for target, line in edges.items():
            b = system_of(target)
            if a != b:
                out[a].setdefault(b, line)
    return out


def _system_edges(graph, comp: list[str]) -> str:
    members = set(comp)
    return "; ".join(f"{m} -> {t}" for m, edges in sorted(graph.items())
                     if system_of(m) in members for t in sorted(edges)
                     if system_of(t) in members and system_of(t) != system_of(m))


def top_level_names(path: Path) -> set[str]:
    """The names a module defines at its top level (functions, classes, assignments, imports,
    also inside a top-level `if` / `try`)."""
    names: set[str] = set()
    for node in ast.parse(path.read_text(encoding="utf-8")).body:
        for sub in ast.walk(node) if isinstance(node, ast.If | ast.Try) else [node]:
            if isinstance(sub, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
                names.add(sub.name)
            elif isinstance(sub, ast.Import | ast.ImportFrom):
                names.update((a.asname or a.name).split(".")[0] for a in sub.names)
            elif isinstance(sub, ast.Assign | ast.AnnAssign):
                targets = sub.targets if isinstance(sub, ast.Assign) else [sub.target]
                names.update(n.id for t in targets for n in ast.walk(t)
                             if isinstance(n, ast.Name))
    return names


def unresolved_imports(root: Path, sources: list[Path]) -> list[str]:
    """Imports in `sources` of the project's modules that name no module and no top-level
    name of the module they import from (`file:line name`): a stale path after a move shows
    here, even inside a function that no test calls."""
    files = module_files(root)
    defined: dict[str, set[str]] = {}
    bad = []
    for path in sources:
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            where = f"{path.relative_to(root)}:{getattr(node, 'lineno', 0)}"
            if isinstance(node, ast.Import):
                bad += [f"{where} {a.name}" for a in node.names
                        if a.name.split(".")[0] in PACKAGES and a.name not in files]
            elif (isinstance(node, ast.ImportFrom) and not node.level and node.module
                  and node.module.split(".")[0] in PACKAGES):
                if node.module not in files:
                    bad.append(f"{where} {node.module}")
                    continue
                names = defined.setdefault(node.module, top_level_names(files[node.module]))
                bad += [f"{where} {node.module}.{a.name}" for a in node.names
                        if f"{node.module}.{a.name}" not in files and a.name not in names]
    return sorted(bad, key=lambda b: (b.split(":")[0], int(b.split(":")[1].split()[0])))


# ---- the rules on the package itself


def test_every_import_resolves():
    sources = [p for d in (*PACKAGES, "tests", "benchmarks", "docs") for p in
               sorted((ROOT / d).rglob("*.py"))] + [ROOT / "train.py", ROOT / "evaluate.py"]
    bad = unresolved_imports(ROOT, sources)
    assert not bad, "imports of names that do not exist: " + "; ".join(bad)


def test_no_reverse_imports():
    bad = reverse_imports(import_graph(ROOT))
    assert not bad, "imports against the one-way rule: " + "; ".join(bad)


def test_no_module_cycles():
    graph = import_graph(ROOT)
    found = cycles(graph)
    assert not found, "import cycles: " + " | ".join(describe_cycle(graph, c) for c in found)


def test_systems_import_one_way():
    graph = import_graph(ROOT)
    found = cycles(system_graph(graph))
    assert not found, "systems importing each other: " + " | ".join(
        f"{c}: {_system_edges(graph, c)}" for c in found)


# ---- the checker itself fails on planted edges


def _write(root: Path, files: dict[str, str]) -> None:
    for rel, text in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)


@pytest.fixture
def planted(tmp_path):
    _write(tmp_path, {
        "vlgrasp/__init__.py": "",
        "vlgrasp/core/__init__.py": "",
        "vlgrasp/core/a.py": "import vlgrasp.core.b\n",
        "vlgrasp/core/b.py": "def f():\n    from vlgrasp.core import a\n",
        "vlgrasp/dcg/__init__.py": "",
        "vlgrasp/dcg/c.py": "from vlgrasp.core.a import X\n",
        "vlgrasp/lgtap/__init__.py": "",
        "vlgrasp/lgtap/d.py": "\n\nfrom sim_grasp.robot import engine\n",
        "sim_grasp/__init__.py": "",
        "sim_grasp/robot/__init__.py": "",
        "sim_grasp/robot/engine.py": "import vlgrasp.dcg.c\n",
        "demo/__init__.py": "",
    })
    return tmp_path


def test_planted_reverse_import_is_named(planted):
    assert reverse_imports(import_graph(planted)) == [
        "vlgrasp.lgtap.d -> sim_grasp.robot.engine (line 3)"]


def test_planted_cycle_is_found_through_a_function_import(planted):
    graph = import_graph(planted)
    found = cycles(graph)
    assert found == [["vlgrasp.core.a", "vlgrasp.core.b"]]
    assert describe_cycle(graph, found[0]) == ("vlgrasp.core.a -> vlgrasp.core.b (line 1); "
                                               "vlgrasp.core.b -> vlgrasp.core.a (line 2)")


def test_planted_system_cycle_is_found(planted):
    _write(planted, {"vlgrasp/core/e.py": "from vlgrasp.dcg import c\n"})
    graph = import_graph(planted)
    assert ["vlgrasp.core", "vlgrasp.dcg"] in cycles(system_graph(graph))
    assert "vlgrasp.core.e -> vlgrasp.dcg.c" in _system_edges(graph,
                                                               ["vlgrasp.core", "vlgrasp.dcg"])


def test_planted_stale_import_is_named(planted):
    _write(planted, {"vlgrasp/dcg/f.py": "def g():\n    from vlgrasp.core import gone\n"
                                         "from vlgrasp.core.a import X, Y\nX = 1\n"})
    (planted / "vlgrasp" / "core" / "a.py").write_text("import vlgrasp.core.b\nX = 2\n")
    bad = unresolved_imports(planted, [planted / "vlgrasp" / "dcg" / "f.py"])
    assert bad == ["vlgrasp/dcg/f.py:2 vlgrasp.core.gone", "vlgrasp/dcg/f.py:3 vlgrasp.core.a.Y"]


def test_relative_imports_are_resolved(tmp_path):
    _write(tmp_path, {"vlgrasp/__init__.py": "", "vlgrasp/core/__init__.py": "from . import a\n",
                      "vlgrasp/core/a.py": "from .b import g\n", "vlgrasp/core/b.py": "",
                      "sim_grasp/__init__.py": "", "demo/__init__.py": ""})
    graph = import_graph(tmp_path)
    assert graph["vlgrasp.core"] == {"vlgrasp.core.a": 1}
    assert graph["vlgrasp.core.a"] == {"vlgrasp.core.b": 1}
