"""The registry and the balls kind: the quick balls set builds reproducibly, verifies, refuses
corrupted data, loads; Hough recall on its NAO images; the layout of the data layer."""

import hashlib
import importlib
import shutil

import numpy as np
import pytest
from _built_data import copy_of_built_dataset

from nao_fusion import config
from nao_fusion.data import balls
from nao_fusion.data import registry as datasets
from nao_fusion.vision import balls as vb

NAME = "balls_quick"


@pytest.fixture(scope="session")
def quick_root(tmp_path_factory):
    """A verified copy of balls_quick in a temporary data directory (``make unit`` builds the
    set first, checking the recorded hashes; test_run_independence builds it again)."""
    data = tmp_path_factory.mktemp("data")
    root = copy_of_built_dataset(NAME, data)
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("NAO_FUSION_DATA", str(data))
        assert datasets.verify(NAME) == []
    return root


@pytest.fixture
def data_env(quick_root, monkeypatch):
    monkeypatch.setenv("NAO_FUSION_DATA", str(quick_root.parent))
    return quick_root


@pytest.fixture
def corrupt_env(quick_root, tmp_path, monkeypatch):
    """A private copy of the built dataset that a test may damage."""
    shutil.copytree(quick_root, tmp_path / NAME)
    monkeypatch.setenv("NAO_FUSION_DATA", str(tmp_path))
    return tmp_path / NAME


def test_manifest_records_every_output(data_env):
    manifest = datasets.read_manifest(NAME)
    files = sorted(p.relative_to(data_env).as_posix() for p in data_env.rglob("*") if p.is_file())
    assert sorted(manifest["outputs"]) == files
    assert all(v.startswith("sha256:") and len(v) == 71 for v in manifest["outputs"].values())
    assert "balls.csv" in files and "frames.csv" in files


def test_one_scene_rebuilt_in_process_gives_the_recorded_bytes(data_env, tmp_path):
    manifest = datasets.read_manifest(NAME)
    task = balls.plan(manifest)[3]
    (tmp_path / "images").mkdir()
    _, _, hashes = balls.scene_rows(task, str(tmp_path))
    assert hashes and all(manifest["outputs"][k] == v for k, v in hashes.items())


def test_load_table_columns_and_splits(data_env):
    balls = datasets.load_table(NAME)
    frames = datasets.load_table(NAME, "frames")
    assert len(balls) == 8 * 3 * 9 and len(frames) == 8 * 3
    assert set(balls["split"]) == {"calibration", "test"}
    assert set(balls["camera"]) == {"nao", "ip", "webcam"}
    for col in (
        "colour",
        "lighting",
        "temperature_k",
        "strength",
        "distance_m",
        "found",
        "det_x",
        "det_r",
        "hsv_h",
        "hsv_s",
        "lab_l",
        "lab_b",
        "true_hsv_h",
        "true_lab_a",
    ):
        assert col in balls.columns
    assert balls["found"].dtype == bool
    found = balls[balls["found"]]
    assert found[["hsv_h", "lab_l"]].notna().all().all()
    assert balls.loc[~balls["found"], "hsv_h"].isna().all()
    assert found["hsv_h"].between(0, 360).all() and found["lab_l"].between(0, 100).all()
    img = datasets.load_image(NAME, frames["image"].iloc[0])
    assert img.shape == (480, 640, 3) and img.dtype == np.uint8


def test_hough_recall_on_quick_nao_images_is_at_least_95_percent(data_env):
    frames = datasets.load_table(NAME, "frames")
    nao = vb.detection_rates(frames[frames["camera"] == "nao"], by=())
    assert nao["recall"].iloc[0] >= 0.95
    assert nao["precision"].iloc[0] >= 0.9
    per = vb.detection_rates(frames)
    assert set(per["camera"]) == {"nao", "ip", "webcam"} and len(per) == 6


def test_verify_names_a_flipped_byte(corrupt_env):
    victim = corrupt_env / "images" / "s0002_nao.png"
    data = bytearray(victim.read_bytes())
    data[len(data) // 2] ^= 0x01
    victim.write_bytes(bytes(data))
    problems = datasets.verify(NAME)
    assert len(problems) == 1
    assert "s0002_nao.png" in problems[0] and "SHA-256 mismatch" in problems[0]


def test_verify_names_missing_and_unexpected_files(corrupt_env):
    (corrupt_env / "balls.csv").unlink()
    (corrupt_env / "images" / "stray.png").write_bytes(b"x")
    problems = datasets.verify(NAME)
    assert any("balls.csv: missing" in p for p in problems)
    assert any("stray.png: unexpected file" in p for p in problems)


def test_build_refuses_to_build_over_bad_files(corrupt_env):
    victim = corrupt_env / "frames.csv"
    victim.write_bytes(victim.read_bytes() + b"\n")
    before = hashlib.sha256(victim.read_bytes()).hexdigest()
    with pytest.raises(datasets.DatasetError, match="does not verify"):
        datasets.build(NAME)
    with pytest.raises(datasets.DatasetError, match="does not verify"):
        datasets.load_table(NAME)
    assert hashlib.sha256(victim.read_bytes()).hexdigest() == before  # nothing rebuilt


def test_build_of_a_good_dataset_is_a_no_op(data_env):
    stamp = (data_env / "balls.csv").stat().st_mtime_ns
    assert datasets.build(NAME) == data_env
    assert (data_env / "balls.csv").stat().st_mtime_ns == stamp


def test_list_and_verify_all(data_env):
    table = datasets.list_datasets()
    row = table[table["name"] == NAME].iloc[0]
    assert row["built"] and row["scenes"] == 8 and row["images"] == 24
    assert row["recorded_files"] == 24 + 2
    assert "balls" in set(table["name"])
    assert datasets.verify() == []  # every built dataset (here: the quick one) verifies


def test_verify_reports_an_unbuilt_dataset(tmp_path, monkeypatch):
    monkeypatch.setenv("NAO_FUSION_DATA", str(tmp_path))
    problems = datasets.verify(NAME)
    assert len(problems) == 1 and "is not built" in problems[0]
    with pytest.raises(datasets.DatasetError, match="is not built"):
        datasets.load_table(NAME, build_missing=False)


def test_unknown_names_are_refused():
    with pytest.raises(ValueError, match=r"no manifest nope\.toml"):
        datasets.read_manifest("nope")
    with pytest.raises(ValueError, match="name: expected a manifest name"):
        datasets.dataset_dir("../x")
    with pytest.raises(ValueError, match=r"table: expected one of \('balls', 'frames'\)"):
        datasets.load_table(NAME, "images")
    assert config.MANIFEST_DIR.joinpath(f"{NAME}.toml").exists()


def test_cli_data_commands(data_env, capsys):
    from nao_fusion import cli

    assert cli.main(["data", "verify", NAME]) == 0
    assert "every file matches" in capsys.readouterr().out
    assert cli.main(["data", "list"]) == 0
    assert NAME in capsys.readouterr().out


def test_colour_spread_figure_plots_every_measured_ball(data_env):
    from nao_fusion.plotting import rig as figures

    table = datasets.load_table(NAME)
    fig = figures.colour_spread_figure(table, "red")
    n = int((table["colour"].eq("red") & table["hsv_h"].notna()).sum())
    ax_hsv, ax_lab = fig.axes[:2]
    assert sum(len(c.get_offsets()) for c in ax_hsv.collections) == n
    assert sum(len(c.get_offsets()) for c in ax_lab.collections) == n
    with pytest.raises(ValueError, match="table: missing column"):
        figures.colour_spread_figure(table.drop(columns="hsv_h"), "red")


def test_rig_figure_shows_every_camera_under_each_lighting():
    from nao_fusion.plotting import rig as figures

    fig = figures.rig_figure("blue", ("daylight", "tungsten_dim"))
    images = [ax for ax in fig.axes if ax.images]
    assert len(images) == 6
    assert {ax.get_title().split(" · ")[0] for ax in images} == {"nao", "ip", "webcam"}
    with pytest.raises(ValueError, match="lightings: unknown 'moonlight'"):
        figures.rig_figure("red", ("moonlight",))


def test_colour_spread_table_circular_statistics(data_env):
    from nao_fusion.plotting import rig as figures

    table = datasets.load_table(NAME)
    spread = figures.colour_spread_table(table)
    assert len(spread) == 9 * 3
    red = spread[spread["colour"] == "red"]
    # red straddles 0°: a circular mean stays near 0/360, never near 180
    assert ((red["H_mean"] < 40) | (red["H_mean"] > 320)).all()
    assert (spread["H_std"] >= 0).all() and spread["n"].sum() == int(table["found"].sum())
    one = table[table["found"]].iloc[[0, 0]]
    assert figures.colour_spread_table(one)["H_std"].iloc[0] == pytest.approx(0.0, abs=1e-6)


def test_png_round_trip_and_errors(tmp_path):
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 256, (5, 7, 3), dtype=np.uint8)
    depth = rng.integers(0, 5000, (5, 7), dtype=np.uint16)
    for image in (rgb, depth):
        path = tmp_path / f"{image.dtype}.png"
        path.write_bytes(datasets.encode_png(image, 3))
        np.testing.assert_array_equal(datasets.read_png(path), image)
    with pytest.raises(ValueError, match="image: expected uint8 or uint16"):
        datasets.encode_png(rgb.astype(float), 3)
    with pytest.raises(ValueError, match="image: expected"):
        datasets.encode_png(rng.integers(0, 9, (4, 4, 4), dtype=np.uint8), 3)
    with pytest.raises(ValueError, match="compression: expected an int"):
        datasets.encode_png(rgb, 10)
    with pytest.raises(datasets.DatasetError, match="missing"):
        datasets.read_png(tmp_path / "none.png")


def test_run_jobs_keeps_order_and_refuses_bad_jobs():
    out = datasets.run_jobs(abs, [-3, 1, -2], jobs=1, progress=False, desc="", unit="x")
    assert out == [3, 1, 2]
    with pytest.raises(ValueError, match="jobs: expected a positive number"):
        datasets.run_jobs(abs, [1], jobs=0, progress=False, desc="", unit="x")


def test_every_generator_is_a_data_module_with_the_kind_protocol():
    for generator, module_name in datasets.GENERATORS.items():
        assert module_name.startswith("nao_fusion.data."), generator
        module = importlib.import_module(module_name)
        assert callable(module.generate) and callable(module.count)
        assert module.TABLES and all(isinstance(t, str) for t in module.TABLES)


def test_the_simulator_holds_no_dataset_logic():
    import ast

    from nao_fusion.sim import objects as sim_objects

    for path in sorted((config.REPO_ROOT / "nao_fusion" / "sim").glob("*.py")):
        tree = ast.parse(path.read_text())
        imported = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)} | {
            a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names
        }
        assert not any(str(m).startswith("nao_fusion.data") for m in imported), path.name
    for gone in (
        "build_objects_dataset",
        "verify_objects_dataset",
        "load_objects_dataset",
        "read_manifest",
        "read_view",
        "generate_objects",
        "plan_from_manifest",
    ):
        assert not hasattr(sim_objects, gone), gone


def test_tune_detection_on_the_calibration_split(data_env):
    grid = {"channel": ["saturation"], "blur": [2.0], "param1": [150.0], "param2": [0.85, 0.95]}
    table = balls.tune_detection(NAME, grid, scene_step=2)
    assert len(table) == 2 and {"recall", "precision", "f1"} <= set(table.columns)
    assert table["recall"].between(0, 1).all()
    with pytest.raises(ValueError, match="scene_step: expected a positive int"):
        balls.tune_detection(NAME, grid, scene_step=0)
    with pytest.raises(ValueError, match="split: no rows with split 'train'"):
        balls.tune_detection(NAME, grid, split="train")
