"""Notebooks and kernels for the tests of a kernel that dies at start (docs/design.md §4.55)."""

import json
import os
import sys
from pathlib import Path

import nbformat


def one_cell_notebook(path: Path, source: str, kernel: str) -> None:
    """Write a notebook of one code cell ``source`` that declares the kernel ``kernel``."""
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell(source)]
    nb.metadata["kernelspec"] = {"name": kernel, "display_name": kernel, "language": "python"}
    nbformat.write(nb, path)


def kernel_that_dies_at_start(root: Path, before: str = "") -> str:
    """Register under ``root`` a kernel ``dies-at-start`` that runs the Python ``before`` and
    exits before it replies; return a ``JUPYTER_PATH`` that finds it before the others."""
    spec = root / "share" / "kernels" / "dies-at-start"
    spec.mkdir(parents=True)
    code = f"{before}; raise SystemExit(1)" if before else "raise SystemExit(1)"
    argv = [sys.executable, "-c", code, "{connection_file}"]
    (spec / "kernel.json").write_text(
        json.dumps({"argv": argv, "display_name": "dies at start", "language": "python"})
    )
    paths = [str(root / "share"), os.environ.get("JUPYTER_PATH", "")]
    return os.pathsep.join(p for p in paths if p)
