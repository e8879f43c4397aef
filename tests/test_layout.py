"""Layout rules: test files have unique basenames (pytest imports them by basename, there are
no packages under tests/); package folders hold at most 12 modules, each with a docstring in its
`__init__.py`; docs/design.md's Layout is the tree (docs/layout.py), the README's Layout names
every system, and the README and docs name only paths and modules that exist."""

from __future__ import annotations

import importlib.util
import re
from collections import Counter
from pathlib import Path

from test_imports import module_files


def test_test_file_basenames_are_unique():
    names = Counter(p.name for p in Path(__file__).parent.rglob("test_*.py"))
    assert not [n for n, k in names.items() if k > 1]


# ---- the package layout: folders of at most 12 modules, and docs that name the tree

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("vlgrasp", "sim_grasp", "demo")
MAX_MODULES = 12


def _layout_tool():
    spec = importlib.util.spec_from_file_location("docs_layout", ROOT / "docs" / "layout.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_no_folder_holds_more_than_twelve_modules():
    crowded = {}
    for pkg in PACKAGES:
        for folder in [ROOT / pkg, *(p for p in (ROOT / pkg).rglob("*") if p.is_dir())]:
            n = len(list(folder.glob("*.py")))
            if n > MAX_MODULES:
                crowded[str(folder.relative_to(ROOT))] = n
    assert not crowded, f"folders with more than {MAX_MODULES} modules: {crowded}"


def test_every_package_folder_has_an_init_with_a_docstring():
    bad = []
    for pkg in PACKAGES:
        for folder in [ROOT / pkg, *(p for p in (ROOT / pkg).rglob("*") if p.is_dir())]:
            if folder.name == "__pycache__" or not any(folder.glob("*.py")):
                continue
            init = folder / "__init__.py"
            if not init.is_file() or not _layout_tool().summary(init):
                bad.append(str(folder.relative_to(ROOT)))
    assert not bad, f"package folders without an __init__.py docstring: {bad}"


def test_design_layout_is_the_tree():
    tool = _layout_tool()
    text = (ROOT / "docs" / "design.md").read_text(encoding="utf-8")
    assert tool.START in text and tool.END in text, "docs/design.md lacks the layout markers"
    current = text.split(tool.START, 1)[1].split(tool.END, 1)[0].strip("\n")
    assert current == tool.layout_block().strip("\n"), (
        "docs/design.md's Layout differs from the tree: run `make layout`")


def test_layout_block_lists_every_module(tmp_path):
    (tmp_path / "vlgrasp" / "core").mkdir(parents=True)
    (tmp_path / "vlgrasp" / "__init__.py").write_text('"""The library."""\n')
    (tmp_path / "vlgrasp" / "core" / "__init__.py").write_text('"""Shared. More."""\n')
    (tmp_path / "vlgrasp" / "core" / "world.py").write_text("")
    for pkg in ("sim_grasp", "demo"):
        (tmp_path / pkg).mkdir()
        (tmp_path / pkg / "__init__.py").write_text(f'"""{pkg}."""\n')
    block = _layout_tool().layout_block(tmp_path)
    assert re.search(r"^  core/ +Shared$", block, re.M)
    assert re.search(r"^ +· world$", block, re.M)


def _readme_layout() -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("## Layout", 1)[1].split("\n## ", 1)[0]
    return section.split("```", 2)[1]


def test_readme_layout_names_every_system_and_only_real_paths():
    block = _readme_layout()
    named = set()
    for line in block.splitlines():
        for token in line.split()[:1]:
            if token.endswith("/") or token.endswith(".py"):
                named.add(token)
    systems = {f"{p.name}/" for pkg in ("vlgrasp", "sim_grasp")
               for p in (ROOT / pkg).iterdir() if (p / "__init__.py").is_file()}
    assert systems <= named, f"README Layout misses {sorted(systems - named)}"
    indent_paths, missing = {}, []
    for line in block.splitlines():
        if not line.strip():
            continue
        depth = (len(line) - len(line.lstrip())) // 2
        token = line.split()[0]
        if not (token.endswith("/") or token.endswith(".py")):
            continue
        indent_paths[depth] = token
        path = ROOT.joinpath(*[indent_paths[d] for d in range(depth)], token)
        if not path.exists():
            missing.append(str(path.relative_to(ROOT)))
    assert not missing, f"README Layout names paths that do not exist: {missing}"


DOCS = ("README.md", "docs/*.md", "data/README.md", "data/corpora/README.md")
PATH_RE = re.compile(r"(?<![\w./-])((?:vlgrasp|sim_grasp|demo|benchmarks|tests|configs|docs)"
                     r"/[\w./-]*[\w/])(?!\.?[{*<])(?!\w)")
MODULE_RE = re.compile(r"(?<![\w./-])((?:vlgrasp|sim_grasp)\.[a-z_][\w.]*\w)(?!\w|/\d)")


def stale_references(root: Path, docs: list[Path], modules: set[str]) -> list[str]:
    """Paths (`vlgrasp/dcg/build.py`) and dotted names (`vlgrasp.dcg.build.cache_dir`) that
    `docs` name outside ```python examples and that do not exist: `file:line name`. A dotted
    name is fine when some prefix of it is a module (the rest an attribute); a schema tag
    such as ``vlgrasp.world/1`` is not a module name."""
    bad = []
    for doc in docs:
        in_example = False
        for i, line in enumerate(doc.read_text(encoding="utf-8").splitlines(), 1):
            if line.strip().startswith("```"):
                in_example = line.strip() == "```python"
                continue
            if in_example:
                continue
            where = f"{doc.relative_to(root)}:{i}"
            bad += [f"{where} {m.group(1)}" for m in PATH_RE.finditer(line)
                    if not (root / m.group(1).rstrip(".")).exists()]
            for m in MODULE_RE.finditer(line):
                parts = m.group(1).split(".")
                if not any(".".join(parts[:k]) in modules for k in range(len(parts), 0, -1)):
                    bad.append(f"{where} {m.group(1)}")
    return bad


def test_docs_name_only_paths_and_modules_that_exist():
    docs = sorted({p for pattern in DOCS for p in ROOT.glob(pattern)})
    bad = stale_references(ROOT, docs, set(module_files(ROOT)))
    assert not bad, "docs name paths or modules that do not exist: " + "; ".join(bad)


def test_stale_reference_check_finds_a_moved_path(tmp_path):
    (tmp_path / "vlgrasp" / "dcg").mkdir(parents=True)
    (tmp_path / "vlgrasp" / "dcg" / "build.py").write_text("")
    doc = tmp_path / "d.md"
    doc.write_text("see `vlgrasp/dcg/build.py` and `vlgrasp/grounding/dcg/build.py`,\n"
                   "`vlgrasp.dcg.build.cache_dir`, `vlgrasp.grounding.dcg`, `vlgrasp.world/1`\n"
                   "```python\nfrom vlgrasp.example import x\n```\n")
    assert stale_references(tmp_path, [doc], {"vlgrasp.dcg.build"}) == [
        "d.md:1 vlgrasp/grounding/dcg/build.py", "d.md:2 vlgrasp.grounding.dcg"]
