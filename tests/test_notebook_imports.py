"""Static check of every notebook (pyprobml style): valid JSON, a `parameters` cell with QUICK,
and no import of a module that is not installed. Execution itself is `make notebooks` (nbmake)."""

import ast
import importlib.util
from pathlib import Path

import nbformat
import pytest

NOTEBOOKS = sorted((Path(__file__).resolve().parent.parent / "notebooks").glob("*.ipynb"))


def _code_cells(nb):
    return [c for c in nb.cells if c.cell_type == "code"]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_is_named_and_parameterised(path):
    assert path.name[:2].isdigit() and path.name[2] == "_", "name notebooks NN_topic.ipynb"
    nb = nbformat.read(path, as_version=4)
    tagged = [c for c in _code_cells(nb) if "parameters" in c.metadata.get("tags", [])]
    assert len(tagged) == 1, "exactly one code cell must carry the papermill tag 'parameters'"
    assert "QUICK" in tagged[0].source


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_imports_are_installed(path):
    nb = nbformat.read(path, as_version=4)
    missing = set()
    for cell in _code_cells(nb):
        source = "\n".join(
            line for line in cell.source.splitlines() if not line.lstrip().startswith(("%", "!"))
        )
        for node in ast.walk(ast.parse(source)):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                names = [node.module]
            for name in names:
                if importlib.util.find_spec(name.split(".")[0]) is None:
                    missing.add(name)
    assert not missing, f"{path.name} imports modules that are not installed: {sorted(missing)}"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_no_injected_parameters_cell(path):
    # a committed papermill "injected-parameters" cell (e.g. QUICK = False) would silently
    # override the quick mode that `make test` asks for through NAO_FUSION_QUICK
    nb = nbformat.read(path, as_version=4)
    injected = [c for c in nb.cells if "injected-parameters" in c.metadata.get("tags", [])]
    assert not injected, f"{path.name} carries a papermill injected-parameters cell"
