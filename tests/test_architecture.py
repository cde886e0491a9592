"""The package's layers: every import (module-level or inside a function) goes strictly downward.

A unit is a top-level module or subpackage of ``pipesim``. The table below is the architecture
the README's layout describes; a new unit needs a line here, placed above everything it imports.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pipesim

#: Layer of each unit, lowest first; a unit may import only units of a lower layer.
LAYERS: dict[str, int] = {
    "errors": 0,
    "checks": 1, "extras": 1, "inputfiles": 1,
    "registry": 2,
    "tyres": 2,
    "params": 3, "pipe": 3,
    "dynamics": 4, "loads": 4, "references": 4,
    "controllers": 5, "multibody": 5,
    "plants": 6,
    "results": 7,
    "simulate": 8,
    "runs": 9, "stability": 9, "planning": 9, "sweeps": 10,
    "study": 11,
    "cli": 12,
    "__main__": 13, "__init__": 13,
}

ROOT = Path(pipesim.__file__).resolve().parent


def _unit_of_file(path: Path) -> str:
    rel = path.relative_to(ROOT)
    return rel.parts[0].removesuffix(".py") if len(rel.parts) > 1 or rel.name != "__init__.py" else "__init__"


def _imported_units(path: Path) -> set[tuple[str, int]]:
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        names: list[str] = []
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module and node.module.startswith("pipesim"):
            names = ["pipesim." + a.name for a in node.names] if node.module == "pipesim" else [node.module]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names if a.name.startswith("pipesim.")]
        for n in names:
            parts = n.split(".")
            if len(parts) > 1:
                out.add((parts[1], node.lineno))
    return out


def test_every_unit_has_a_layer():
    units = {_unit_of_file(p) for p in ROOT.rglob("*.py")}
    missing = sorted(units - set(LAYERS))
    assert not missing, f"units without a layer in tests/test_architecture.py LAYERS: {missing}"


def test_imports_go_strictly_downward():
    bad = []
    for path in sorted(ROOT.rglob("*.py")):
        src = _unit_of_file(path)
        for dst, line in sorted(_imported_units(path)):
            if dst != src and dst in LAYERS and LAYERS.get(src, 99) <= LAYERS[dst]:
                bad.append(f"{path.relative_to(ROOT)}:{line} ({src}, layer {LAYERS.get(src)}) imports {dst} "
                           f"(layer {LAYERS[dst]})")
    assert not bad, "imports that do not go downward:\n" + "\n".join(bad)


def test_no_relative_imports():
    rel = [f"{p.relative_to(ROOT)}:{n.lineno}" for p in ROOT.rglob("*.py")
           for n in ast.walk(ast.parse(p.read_text(encoding="utf-8"))) if isinstance(n, ast.ImportFrom) and n.level]
    assert not rel, f"relative imports (the package uses absolute ones): {rel}"


REPO = Path(__file__).resolve().parents[1]


def _layout_rows() -> dict[str, str]:
    """The README's Layout block as ``{path: its row's text, continuation lines included}``."""
    text = (REPO / "README.md").read_text(encoding="utf-8")
    block = text.split("\n## Layout\n", 1)[1].split("```", 2)[1]
    rows: dict[str, str] = {}
    key = None
    for line in block.splitlines()[1:]:
        if line and not line[0].isspace():
            key, _, rest = line.partition(" ")
            rows[key] = rest
        elif key is not None:
            rows[key] += " " + line.strip()
    return rows


def test_readme_layout_names_every_module_and_nothing_missing():
    """Every module file of src/pipesim is in the README's layout: a top-level module as its own row,
    a subpackage's module by name in its package's row; every row names a path that exists."""
    import re

    rows = _layout_rows()
    src = REPO / "src" / "pipesim"
    absent = []
    for path in sorted(src.rglob("*.py")):
        rel = path.relative_to(src)
        if rel.name in ("__init__.py", "__main__.py") and len(rel.parts) <= 2:
            continue
        if len(rel.parts) == 1:
            if f"src/pipesim/{rel.name}" not in rows:
                absent.append(f"src/pipesim/{rel} (no row)")
            continue
        row = rows.get(f"src/pipesim/{rel.parts[0]}/")
        if row is None or not re.search(rf"\b{re.escape(path.stem)}\b", row):
            absent.append(f"src/pipesim/{rel} (not named in the row of src/pipesim/{rel.parts[0]}/)")
    assert not absent, "modules missing from the README's Layout section:\n" + "\n".join(absent)
    gone = [k for k in rows if not (REPO / k).exists()]
    assert not gone, f"README's Layout lists paths that do not exist: {gone}"
