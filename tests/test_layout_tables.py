"""The README's table of layers names every module of the package, in the row of its layer.

A module added without a line there would be invisible to a reader who starts from the README;
this test fails instead.
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "nao_fusion"


def _layer_rows() -> dict[str, str]:
    """README layer table: the first cell's paths (``nao_fusion/…``) → the row's text."""
    text = (ROOT / "README.md").read_text()
    table = text[text.index("| layer | modules |") :].split("\n\n", 1)[0]
    rows = {}
    for line in table.splitlines()[2:]:
        first, rest = line.split("|")[1], "|".join(line.split("|")[2:])
        for path in re.findall(r"`(nao_fusion/[^`]*)`", first):
            rows[path] = rest
    return rows


def _public_modules() -> dict[str, list[str]]:
    """Layer path as the README writes it → the names of its public modules."""
    layers: dict[str, list[str]] = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE)
        if path.name.startswith("_") and path.name != "__init__.py":
            continue  # private helpers
        if len(rel.parts) == 1:  # nao_fusion/cli.py and the like are layers of their own
            if path.name != "__init__.py":
                layers[f"nao_fusion/{path.name}"] = []
            continue
        folder = f"nao_fusion/{rel.parts[0]}/"
        if path.name == "__init__.py":
            # a sub-package (rulebases/) is named as a folder
            if len(rel.parts) > 2:
                layers.setdefault(folder, []).append(f"{rel.parts[1]}/")
            continue
        layers.setdefault(folder, []).append(path.stem)
    return layers


def test_every_module_is_named_in_the_readme_row_of_its_layer():
    rows = _layer_rows()
    missing = {}
    for layer, modules in _public_modules().items():
        assert layer in rows, f"README layer table has no row for {layer}"
        absent = [m for m in modules if f"`{m}`" not in rows[layer]]
        if absent:
            missing[layer] = absent
    assert not missing, f"modules not named in README's layer table: {missing}"
