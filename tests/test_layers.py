"""The import rules of docs/architecture.md hold in the source tree.

:data:`ALLOWED` is that page's table of allowed imports; a test reads the
table from the page and checks that the two are the same.
"""

import ast
import re
from pathlib import Path

import pytest

import ergoloc

SRC = Path(ergoloc.__file__).parent
#: Every package may import these floors (and the package's version).
SHARED = {"names", "validation", "noise", "__version__"}
BELOW_EXPERIMENTS = {"grids", "ergodic", "dynamics", "world", "models", "localization",
                     "baselines", "viz"}
#: Package -> the ergoloc modules it may import (a dotted entry allows that module only).
ALLOWED = {
    "names": set(),
    "validation": set(),
    "noise": set(),
    "grids": set(),
    "ergodic": {"grids"},
    "dynamics": set(),
    "world": {"grids", "dynamics"},
    "models": {"grids"},
    "localization": {"grids", "world.transform", "world.transform3", "models"},
    "baselines": {"grids", "dynamics"},
    "viz": {"grids", "world", "models", "localization"},
    "experiments": BELOW_EXPERIMENTS,
    "cli": {"experiments", "viz"},
    "envs": BELOW_EXPERIMENTS | {"experiments"},
}


def _package(path: Path) -> str:
    rel = path.relative_to(SRC)
    return rel.parts[0].removesuffix(".py")


def _absolute(path: Path, node: ast.ImportFrom) -> str:
    """The module an ``import from`` names, a relative one resolved against ``path``."""
    if node.level == 0:
        return node.module or ""
    parts = ("ergoloc", *path.relative_to(SRC).with_suffix("").parts)
    base = parts[:len(parts) - node.level]
    return ".".join((*base, node.module) if node.module else base)


def _imports(path: Path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            module = _absolute(path, node)
            for alias in node.names:  # what is imported: a module or a name of one
                yield node.lineno, f"{module}.{alias.name}"
        elif isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name


def _allowed(package: str, target: str) -> bool:
    top = target.split(".")[0]
    if top == package or (top in SHARED and package != "names"):
        return True
    return any(target == rule or target.startswith(rule + ".") for rule in ALLOWED[package])


def test_relative_imports_are_resolved_and_checked():
    node = ast.parse("from ..experiments import scenario").body[0]
    assert _absolute(SRC / "models" / "grid.py", node) == "ergoloc.experiments"
    assert not _allowed("models", "experiments.scenario")
    assert not _allowed("names", "validation.check_positive")  # names imports nothing


FILES = sorted(p for p in SRC.rglob("*.py")
               if _package(p) not in ("__init__", "__main__"))


ARCHITECTURE = Path(__file__).resolve().parents[1] / "docs" / "architecture.md"


def _page_table() -> dict[str, set[str]]:
    """The allowed-imports table of docs/architecture.md, as package -> modules (without
    the :data:`SHARED` floors, which every package may import)."""
    lines = ARCHITECTURE.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("| package"))
    table: dict[str, set[str]] = {}
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        name, rule = (cell.strip() for cell in line.strip("|").split("|"))
        allowed = set(re.findall(r"`([^`]+)`", rule))
        if "everything above" in rule:
            allowed |= set(table) - SHARED
        if "everything below it" in rule:
            allowed |= {m for base in allowed for m in table.get(base, set())}
        table[name.strip("`").removeprefix("ergoloc.")] = allowed - SHARED
    return table


def test_the_rules_are_the_table_of_the_architecture_page():
    assert _page_table() == ALLOWED


def test_every_package_of_the_tree_has_a_rule():
    assert {_package(p) for p in FILES} == set(ALLOWED)


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(SRC)))
def test_a_module_imports_only_what_its_layer_allows(path):
    package = _package(path)
    wrong = [f"line {line}: {module}" for line, module in _imports(path)
             if module.startswith("ergoloc.")
             and not _allowed(package, module.removeprefix("ergoloc."))]
    assert not wrong, f"{package} may import {sorted(ALLOWED[package] | SHARED)}; got {wrong}"
