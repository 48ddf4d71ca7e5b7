"""Only a kernel that dies before it replies is run again (pyproject's pytest settings).

jupyter_client picks a kernel's ports free, closes them, and the kernel binds them a moment
later; a process that takes one in between (any socket of the parallel test session) kills
the kernel at start-up, "Kernel died before replying to kernel_info" (seen once in a
fresh-clone `make test`). pytest-rerunfailures runs that failure again, and nothing else:
docs/design.md §4.55.
"""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from _kernels import kernel_that_dies_at_start, one_cell_notebook

from nao_fusion import config

pytestmark = pytest.mark.slow


def test_a_kernel_that_dies_at_start_is_run_again_and_a_failing_cell_is_not(tmp_path):
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTEST_")}
    env["JUPYTER_PATH"] = kernel_that_dies_at_start(tmp_path)
    one_cell_notebook(tmp_path / "dies.ipynb", "1 + 1", "dies-at-start")
    one_cell_notebook(tmp_path / "raises.ipynb", "raise ValueError('a real error')", "nao-fusion")
    settings = str(config.REPO_ROOT / "pyproject.toml")
    notebooks = [str(tmp_path / "dies.ipynb"), str(tmp_path / "raises.ipynb")]
    plain = ["-p", "no:cacheprovider", "-p", "no:xdist", "-q", "-rR"]
    done = subprocess.run(
        [sys.executable, "-m", "pytest", "-c", settings, "--nbmake", *plain, *notebooks],
        capture_output=True,
        text=True,
        env=env,
        cwd=tmp_path,
        timeout=300,
    )
    summary = done.stdout.strip().splitlines()[-1]
    assert done.returncode == 1, done.stdout[-2000:]
    assert "2 failed" in summary and "2 rerun" in summary, summary  # dies: 1 + 2 runs
    assert done.stdout.count("RERUN") == 2 and "dies.ipynb" in done.stdout, done.stdout[-2000:]
