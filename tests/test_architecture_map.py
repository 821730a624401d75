"""ARCHITECTURE.md is the map: every package and module of the four floors is named in it.

A module counts as named when the map holds its path from the repository root
(``calib/ik/_lm.py``), its path inside its floor (``ik/_lm.py``), its dotted name
(``calib.ik._lm``), or its file name (``_lm.py``) in a paragraph, list item or table row that
names its package (``calib/ik/``, or ``ik/`` under a heading that names the floor), or under a
heading that names the package (``### Inside calib/ik``); a package when it
holds its folder (``calib/ik/``) or dotted name. A module added, moved or renamed without the
map changing fails here, naming what is missing.
"""

from __future__ import annotations

import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
FLOORS = ("calib", "models", "sim", "scenarios")


def _map_text() -> str:
    # backticks and markdown emphasis are not part of a name
    return re.sub(r"[`*]", " ", (REPO / "ARCHITECTURE.md").read_text())


def _spellings(path: Path) -> list[str]:
    """The ways the map may name a module or package file."""
    rel = path.relative_to(REPO)
    if path.name == "__init__.py":
        folder = rel.parent
        inner = Path(*folder.parts[1:]) if len(folder.parts) > 1 else None
        names = [f"{folder.as_posix()}/", ".".join(folder.parts)]
        return [*names, f"{inner.as_posix()}/"] if inner else names
    dotted = ".".join(rel.with_suffix("").parts)
    return [rel.as_posix(), Path(*rel.parts[1:]).as_posix(), dotted]


def _named(text: str, spellings: list[str]) -> bool:
    for name in spellings:
        # whole names only: 'ik.py' must not be found inside 'fk.py' or 'calib/ik.py.bak'
        # a folder ('calib/ik/') may go on into a path ('calib/ik/_lm.py')
        tail = "" if name.endswith("/") else r"(?![\w/])"
        if re.search(rf"(?<![\w/.]){re.escape(name)}{tail}", text):
            return True
    return False


def _chunks(text: str) -> list[tuple[str, str]]:
    """``(heading, chunk)`` for every paragraph, list item and table row of the map."""
    out: list[tuple[str, str]] = []
    heading = ""
    for block in re.split(r"\n\s*\n|\n(?=\s*(?:- |\|))", text):
        lines = block.strip().splitlines()
        if lines and lines[0].lstrip().startswith("#"):
            heading = lines[0]
            lines = lines[1:]
        out.append((heading, "\n".join(lines)))
    return out


def _named_in_its_package(chunks: list[tuple[str, str]], path: Path) -> bool:
    rel = path.relative_to(REPO)
    package = rel.parent.as_posix()
    package_names = [f"{package}/", ".".join(rel.parent.parts)]
    heading_names = [*package_names, package]
    floor, inner = rel.parts[0], Path(*rel.parent.parts[1:]).as_posix()
    for heading, chunk in chunks:
        if not _named(chunk, [path.name]):
            continue
        if _named(chunk, package_names) or _named(heading, heading_names):
            return True
        # under a heading that names the floor, the package by its path inside it ('ik/')
        if inner != "." and _named(heading, [floor]) and _named(chunk, [f"{inner}/"]):
            return True
    return False


def unnamed_modules(text: str) -> list[str]:
    """The modules and packages of the four floors that the map does not name."""
    chunks = _chunks(text)
    missing = []
    for floor in FLOORS:
        for path in sorted((REPO / floor).rglob("*.py")):
            if "__pycache__" in path.parts or path.name == "__main__.py":
                continue
            if path.name != "__init__.py" and _named_in_its_package(chunks, path):
                continue
            if not _named(text, _spellings(path)):
                missing.append(path.relative_to(REPO).as_posix())
    return missing


def test_every_module_is_on_the_map() -> None:
    missing = unnamed_modules(_map_text())
    assert not missing, (
        f"ARCHITECTURE.md does not name {len(missing)} modules (add each with its one job):\n"
        + "\n".join(missing)
    )


def test_the_map_check_can_fail() -> None:
    text = _map_text()
    some = next((REPO / "calib").rglob("*.py"))
    rel = some.relative_to(REPO)
    without = text
    for name in [*_spellings(some), some.name]:
        without = re.sub(rf"(?<![\w/.]){re.escape(name)}(?![\w/])", "", without)
    assert rel.as_posix() in unnamed_modules(without)
