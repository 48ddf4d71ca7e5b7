"""Notebook 01's colour-spread outputs do not depend on the run.

``figures/01_colour_spread_by_camera.csv`` and ``figures/01_colour_spread_red.png`` come from
:func:`nao_fusion.plotting.rig.colour_spread_table` and :func:`~nao_fusion.plotting.rig.
colour_spread_figure` on a built ``balls`` table. Here the two outputs are written twice from
the quick set, in separate processes that differ in thread counts (OpenCV, OpenMP/BLAS) and
hash seed, both while a build of the same dataset with a cold simulator cache loads the cores
and writes meshes and textures into that cache. Every file must come out byte-identical, and
the concurrent build must reproduce the manifest.
"""

import os
import subprocess
import sys
import time

from _built_data import copy_of_built_dataset

from nao_fusion.data import registry

NAME = "balls_quick"

# What notebook 01 runs to write the two outputs (its cell after "Detection and colour
# spread"), with the threads of this process set from the command line.
_PRODUCE = """
import sys

import cv2

cv2.setNumThreads(int(sys.argv[1]))
import matplotlib

matplotlib.use("Agg")
from nao_fusion.data import registry
from nao_fusion.plotting import rig
from nao_fusion.plotting.style import save_figure, save_table, use_style

use_style()
table = registry.load_table(sys.argv[2], build_missing=False)
save_figure(rig.colour_spread_figure(table, "red"), "01_colour_spread_red")
save_table(rig.colour_spread_table(table), "01_colour_spread_by_camera")
"""

_BUILD = "import sys; from nao_fusion.data import registry; registry.build(sys.argv[1], jobs=2)"


def _env(**values) -> dict:
    env = {k: v for k, v in os.environ.items() if not k.startswith("NAO_FUSION_")}
    env.update({k: str(v) for k, v in values.items()})
    return env


def _threads(n: int) -> dict:
    return {k: n for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")}


def test_colour_spread_outputs_do_not_depend_on_threads_or_a_concurrent_build(
    tmp_path, monkeypatch
):
    data, other, cache2 = tmp_path / "data", tmp_path / "other", tmp_path / "cache2"
    copy_of_built_dataset(NAME, data)  # as `make unit` built (and checked) it
    monkeypatch.setenv("NAO_FUSION_DATA", str(data))
    monkeypatch.setenv("NAO_FUSION_SIM_CACHE", str(tmp_path / "cache"))

    builder = subprocess.Popen(
        [sys.executable, "-c", _BUILD, NAME],
        env=_env(NAO_FUSION_DATA=other, NAO_FUSION_SIM_CACHE=cache2),
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    runs = {}
    try:
        # start the outputs once the builder renders (it has written into its cold cache)
        deadline = time.monotonic() + 90
        while not any(cache2.glob("*")) and builder.poll() is None:
            assert time.monotonic() < deadline, "the concurrent build did not start rendering"
            time.sleep(0.2)
        # hash seeds 0 and 4 iterate a set of the three camera names in different orders
        for threads, hash_seed in ((1, 0), (2, 4)):
            out = tmp_path / f"figures_{threads}"
            runs[threads] = (
                out,
                subprocess.Popen(
                    [sys.executable, "-c", _PRODUCE, str(threads), NAME],
                    env=_env(
                        NAO_FUSION_DATA=data,
                        NAO_FUSION_FIGURES=out,
                        PYTHONHASHSEED=hash_seed,
                        **_threads(threads),
                    ),
                    stdout=subprocess.PIPE,
                    stderr=subprocess.STDOUT,
                    text=True,
                ),
            )
        for _, proc in runs.values():
            log, _ = proc.communicate(timeout=120)
            assert proc.returncode == 0, log
        log, _ = builder.communicate(timeout=180)
        assert builder.returncode == 0, log  # it, too, reproduced the recorded bytes
    finally:
        for proc in [builder, *(p for _, p in runs.values())]:
            if proc.poll() is None:
                proc.kill()
                proc.wait()

    (one, _), (two, _) = runs[1], runs[2]
    names = sorted(p.name for p in one.iterdir())
    assert names == [
        "01_colour_spread_by_camera.csv",
        "01_colour_spread_red.png",
        "01_colour_spread_red.svg",
    ]
    assert sorted(p.name for p in two.iterdir()) == names
    for name in names:
        assert (one / name).read_bytes() == (two / name).read_bytes(), name
    assert registry.verify(NAME, data_root=other) == []
