"""The Dask engine (nao_fusion.data.engine), the sweep (nao-fusion sweep) and dataset builds on
a real scheduler and real worker processes on 127.0.0.1: results in item order, identical with
one worker, two workers and an external cluster, and clear errors."""

import hashlib
import os
import sys
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from nao_fusion import cli, sweep
from nao_fusion.data import engine, registry
from nao_fusion.studies import sweep as sweep_study

sys.path.insert(0, str(Path(__file__).parent))
import _engine_tasks as tasks
from _built_data import TINY_OBJECTS_MANIFEST

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def cluster():
    """An external Dask cluster: a scheduler and two worker processes on 127.0.0.1."""
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=":0"
    ) as c:
        c.get_client().run(sys.path.insert, 0, str(Path(__file__).parent))
        yield c


def test_map_in_order_in_process_and_on_a_cluster(cluster):
    items = list(range(12))
    here = engine.map_tasks(tasks.square, items, workers=1)
    assert here == [x * x for x in items]
    assert engine.map_tasks(tasks.square, items, scheduler=cluster.scheduler_address) == here
    with engine.using_scheduler(cluster.scheduler_address):
        assert engine.current_scheduler() == cluster.scheduler_address
        shared = engine.map_tasks(tasks.add_shared, items, shared={"k": 100})
    assert shared == [100 + x for x in items] and engine.current_scheduler() is None


def test_a_failed_task_is_named(cluster):
    with pytest.raises(engine.EngineError, match=r"task 3 \(3\) failed: ValueError: three"):
        engine.map_tasks(tasks.fail_on_three, range(6), scheduler=cluster.scheduler_address)
    with pytest.raises(ValueError, match="three"):  # in this process: the task's own error
        engine.map_tasks(tasks.fail_on_three, range(6), workers=1)


def test_local_workers_keep_glibc_trimming_and_leave_this_process_environment(monkeypatch):
    """Workers start without Dask's MALLOC_TRIM_THRESHOLD_ (docs/design.md §4.53) but with its
    other settings, and the nanny's variables do not stay in this process's environment."""
    names = ["MALLOC_TRIM_THRESHOLD_", "OMP_NUM_THREADS", "PYTHONHASHSEED"]
    for name in names:
        monkeypatch.delenv(name, raising=False)
    before = dict(os.environ)
    seen = engine.map_tasks(os.getenv, names, workers=2)
    assert seen[0] is None and seen[1] == "1" and seen[2] is not None
    assert dict(os.environ) == before


def test_bad_arguments_and_an_unreachable_scheduler_are_named():
    with pytest.raises(ValueError, match="workers"):
        engine.map_tasks(tasks.square, [1], workers=0)
    with pytest.raises(ValueError, match="scheduler: expected a Dask scheduler address"):
        engine.map_tasks(tasks.square, [1], scheduler="localhost")
    with pytest.raises(engine.EngineError, match="cannot reach the Dask scheduler"):
        with engine.cluster_client(scheduler="tcp://127.0.0.1:9", timeout=1):
            pass


#: A small grid: 2 ε × 2 spaces × 2 rules × 1 set × 2 rule bases × (all + lightings).
GRID = sweep_study.SweepGrid(
    eps=(0.1, 0.3),
    rules=("dempster", "florea"),
    camera_sets=(("nao", "ip", "webcam"),),
    conditions=("all", "lighting"),
    n_boot=50,
)


@pytest.mark.parametrize(
    ("axes", "match"),
    [
        ({"spaces": ("rgb",)}, "space: expected one of"),
        ({"camera_sets": (("nao", "nao"),)}, "camera_sets: expected distinct cameras"),
        ({"camera_sets": (("nao",),)}, "two cameras or more"),
        ({"rules": ("average",)}, "rules"),
        ({"eps": ()}, "eps: expected a non-empty sequence"),
    ],
)
def test_a_sweep_grid_names_a_bad_axis_before_any_data_is_read(axes, match):
    with pytest.raises(ValueError, match=match):
        sweep_study.SweepGrid(**{"eps": (0.1,), **axes})


def _digests(out: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(out.iterdir())}


def test_sweep_is_byte_identical_on_one_worker_two_workers_and_a_cluster(cluster, tmp_path):
    """On balls_quick (``make unit`` builds it first)."""
    runs = {}
    for name, kw in {
        "one": {"workers": 1},
        "two": {"workers": 2},
        "cluster": {"scheduler": cluster.scheduler_address},
    }.items():
        done = sweep.run_sweep(
            tmp_path / name, grid=GRID, dataset="balls_quick", progress=False, **kw
        )
        runs[name] = _digests(tmp_path / name)
    assert runs["one"] == runs["two"] == runs["cluster"]
    assert set(runs["one"]) == {
        "sweep.parquet",
        "sweep_summary.csv",
        "sweep_heatmap.png",
        "sweep_heatmap.svg",
    }
    table = pd.read_parquet(done.parquet)
    assert list(table.columns) == list(sweep_study.COLUMNS)
    lightings = table.loc[table["condition"] == "lighting", "condition_value"].nunique()
    assert done.n_configurations == 2 * 2 * 2 * 1 * 2 * (1 + lightings)
    assert len(table) == done.n_configurations * 2 * 5  # two splits, five metrics
    summary = pd.read_csv(done.summary)
    assert len(summary) == 2 * 2 * 2 and set(summary["eps"]) <= {0.1, 0.3}


def test_sweep_command_line_errors(tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    assert cli.main(["sweep", "--quick", "--out", str(tmp_path / "file")]) == 1
    assert "is not a directory" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main(["sweep", "--workers", "2", "--scheduler", "tcp://127.0.0.1:1", "--out", "x"])
    with pytest.raises(SystemExit):
        cli.main(["sweep", "--workers", "0", "--out", "x"])
    with pytest.raises(sweep.SweepError, match="one or the other"):
        sweep.run_sweep(tmp_path, workers=2, scheduler="tcp://127.0.0.1:1")


def test_sweep_axes_from_the_command_line_replace_only_those_axes(tmp_path, capsys):
    out = tmp_path / "sweep"
    args = ["--eps", "0.1:0.3:0.1", "--rules", "dempster,pcr6", "--camera-sets", "nao+ip"]
    args += ["--spaces", "hsv", "--rule-bases", "shipped", "--conditions", "all"]
    argv = ["sweep", "--quick", *args, "--n-boot", "20", "--workers", "1", "--out", str(out)]
    assert cli.main(argv) == 0
    printed = capsys.readouterr().out
    summary = pd.read_csv(out / "sweep_summary.csv")
    assert len(summary) == 2 and "ε chosen on the calibration split" in printed
    for r in summary.itertuples():  # every chosen setting, with its interval as the file has it
        assert f"{r.test_rate:.3f} [{r.test_ci_low:.3f}, {r.test_ci_high:.3f}]" in printed
    table = pd.read_parquet(out / "sweep.parquet")
    configurations = table[["rule_base", "space", "cameras", "rule", "eps", "condition"]]
    assert set(map(tuple, configurations.drop_duplicates().to_numpy())) == {
        ("shipped", "hsv", "nao+ip", rule, eps, "all")
        for rule in ("dempster", "pcr6")
        for eps in (0.1, 0.2, 0.3)
    }
    # an axis left out keeps the quick grid's own
    parsed = cli.build_parser().parse_args(["sweep", "--quick", "--rules", "yager", "--out", "x"])
    grid = cli.sweep_grid(parsed)
    quick = sweep_study.quick_grid()
    assert grid.rules == ("yager",)
    assert (grid.eps, grid.spaces, grid.camera_sets) == (quick.eps, quick.spaces, quick.camera_sets)
    assert (grid.rule_bases, grid.conditions, grid.n_boot) == (
        quick.rule_bases,
        quick.conditions,
        quick.n_boot,
    )


@pytest.mark.parametrize(
    ("text", "values"),
    [
        ("0:0.5:0.05", tuple(round(0.05 * i, 6) for i in range(11))),
        ("0.1:0.45:0.1", (0.1, 0.2, 0.3, 0.4)),
        ("0.25", (0.25,)),
        ("0.1, 0.4", (0.1, 0.4)),
    ],
)
def test_eps_on_the_command_line_is_a_list_or_a_range_with_its_end(text, values):
    parsed = cli.build_parser().parse_args(["sweep", "--eps", text, "--out", "x"])
    assert parsed.eps == values


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--eps", "0:0.5:0"], "argument --eps: expected thresholds"),
        (["--eps", "0:inf:0.1"], "argument --eps: expected thresholds"),
        (["--eps", "0.1,nan"], "argument --eps: expected finite thresholds"),
        (["--eps", "0:0.5:0.0001"], "at most 101 thresholds"),
        (["--eps", "low"], "argument --eps"),
        (["--camera-sets", "nao+"], "argument --camera-sets"),
        (["--rules", "dempster,"], "argument --rules"),
        (["--n-boot", "-1"], "argument --n-boot"),
    ],
)
def test_sweep_axes_that_do_not_parse_are_named(args, message, capsys):
    with pytest.raises(SystemExit) as exit_:
        cli.main(["sweep", "--quick", *args, "--out", "x"])
    assert exit_.value.code == 2 and message in capsys.readouterr().err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--rules", "dempster,magic"], "rules: ['magic'] are not rules of"),
        (["--eps", "0.1,0.7"], "eps: expected a number in [0, 0.5]"),
        (["--camera-sets", "nao"], "camera_sets: expected sets of two cameras or more"),
        (["--conditions", "weather"], "conditions: ['weather'] are not among"),
    ],
)
def test_a_sweep_axis_outside_the_grid_is_named_before_any_work(args, message, tmp_path, capsys):
    assert cli.main(["sweep", "--quick", *args, "--out", str(tmp_path / "out")]) == 1
    assert message in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_data_build_on_a_scheduler_gives_the_in_process_bytes(cluster, tmp_path):
    outputs = {}
    for name, kw in {
        "here": {"jobs": 1},
        "cluster": {"scheduler": cluster.scheduler_address},
    }.items():
        folder = tmp_path / name
        folder.mkdir()
        (folder / "tiny.toml").write_text(TINY_OBJECTS_MANIFEST)
        registry.build("tiny", manifest_dir=folder, data_root=folder, **kw)
        outputs[name] = tomllib.loads((folder / "tiny.toml").read_text())["outputs"]
    assert outputs["here"] == outputs["cluster"] and len(outputs["here"]) == 2 * 7 + 2


def test_the_printed_sweep_summary_says_none_for_no_test_trial_and_stays_short(tmp_path, capsys):
    row = {"rule_base": "balls", "space": "hsv", "cameras": "nao+ip", "rule": "dempster"}
    rates = {"test_rate": 0.9, "test_ci_low": 0.8, "test_ci_high": 0.95}
    table = pd.DataFrame([{**row, "eps": 0.1, **rates}, {**row, "eps": 0.2, "test_rate": np.nan}])
    table.to_csv(tmp_path / "short.csv", index=False)
    cli._print_sweep_summary(tmp_path / "short.csv")
    printed = capsys.readouterr().out
    assert "0.900 [0.800, 0.950]" in printed and "none (no test trial)" in printed
    assert "nan" not in printed
    long = pd.concat([table.iloc[:1]] * (cli.SUMMARY_ROWS_PRINTED + 1), ignore_index=True)
    long.to_csv(tmp_path / "long.csv", index=False)
    cli._print_sweep_summary(tmp_path / "long.csv")
    assert capsys.readouterr().out.strip() == (
        f"sweep: {cli.SUMMARY_ROWS_PRINTED + 1} chosen settings in long.csv"
    )
