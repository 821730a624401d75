"""The house's rules, read from the code: which floor may import what, and what stays private.

Imports run one way, bottom floor first (ARCHITECTURE.md): ``calib`` imports nothing of this
project nor mujoco, rerun or yourdfpy; ``models`` imports ``calib`` at most (and mujoco and
yourdfpy to write its files); ``sim`` never imports ``scenarios``; only ``scenarios`` imports
rerun. A package's ``__init__`` is the one public path to it: an underscore-named module or
name is imported only from inside its own package. Every import counts, also one inside a
function, so a lazy import cannot hide a wrong arrow. ``tests/test_import_hygiene.py`` checks
the same for ``calib`` at run time.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("calib", "models", "sim", "scenarios")

#: Top-level imports each floor must never make.
FORBIDDEN = {
    "calib": {"sim", "models", "scenarios", "mujoco", "rerun", "yourdfpy"},
    "models": {"sim", "scenarios", "rerun"},
    "sim": {"scenarios", "rerun"},
    "scenarios": set(),
}


@dataclass(frozen=True)
class Import:
    """One imported name: ``from module import name`` (``name`` None for ``import module``)."""

    importer: str  # dotted module that imports
    module: str  # dotted module imported from
    name: str | None
    line: int


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(REPO).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _is_package(dotted: str) -> bool:
    return (REPO / Path(*dotted.split(".")) / "__init__.py").is_file()


def _package_of(dotted: str) -> str:
    """The package a module belongs to (a package belongs to itself)."""
    return dotted if _is_package(dotted) else dotted.rpartition(".")[0]


def _imports(path: Path) -> list[Import]:
    importer = _module_name(path)
    here = importer if path.name == "__init__.py" else importer.rpartition(".")[0]
    found: list[Import] = []
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            found += [Import(importer, a.name, None, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here.split(".")[: len(here.split(".")) - node.level + 1]
                module = ".".join([*base, *([node.module] if node.module else [])])
            else:
                module = node.module or ""
            found += [Import(importer, module, a.name, node.lineno) for a in node.names]
    return found


def _all_imports() -> list[Import]:
    return [
        imp for pkg in PACKAGES for p in sorted((REPO / pkg).rglob("*.py")) for imp in _imports(p)
    ]


def _private(part: str) -> bool:
    return part.startswith("_") and not (part.startswith("__") and part.endswith("__"))


def private_crossings(imports: list[Import]) -> list[str]:
    """Imports of an underscore-named module or name from outside the package that owns it."""
    bad = []
    for imp in imports:
        if imp.module.split(".")[0] not in PACKAGES:
            continue
        targets = [imp.module] if imp.name is None else [imp.module, f"{imp.module}.{imp.name}"]
        for target in targets:
            parts = target.split(".")
            hidden = [i for i, part in enumerate(parts) if _private(part)]
            if not hidden:
                continue
            # the package the private part lives in: a private name of a module is its
            # package's (siblings may share it), a private module is its parent package's
            owner = _package_of(".".join(parts[: hidden[0]]))
            own = _package_of(imp.importer)
            if own != owner and not own.startswith(owner + "."):
                bad.append(f"{imp.importer}:{imp.line} imports {target} (private to {owner})")
                break
    return bad


@pytest.mark.parametrize("floor", PACKAGES)
def test_each_floor_imports_only_what_it_may(floor: str) -> None:
    bad = [
        f"{imp.importer}:{imp.line} imports {imp.module}"
        for imp in _all_imports()
        if imp.importer.split(".")[0] == floor and imp.module.split(".")[0] in FORBIDDEN[floor]
    ]
    assert not bad, f"{floor} may not import {sorted(FORBIDDEN[floor])}:\n" + "\n".join(bad)


def test_only_scenarios_imports_rerun() -> None:
    users = {imp.importer.split(".")[0] for imp in _all_imports() if imp.module == "rerun"}
    assert users <= {"scenarios"}, users


def test_no_private_name_crosses_a_package_boundary() -> None:
    bad = private_crossings(_all_imports())
    assert not bad, "\n".join(bad)


def test_the_private_check_can_fail() -> None:
    outside = Import("scenarios.cube.run", "calib.registration", "_checks", 1)
    deep = Import("sim.cell", "calib.registration._checks", "points", 2)
    inside = Import("calib.registration.batch", "calib.registration._checks", "points", 3)
    public = Import("scenarios.cube.run", "calib.registration", "register", 4)
    assert len(private_crossings([outside, deep, inside, public])) == 2
