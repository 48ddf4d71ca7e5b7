"""The data registry under concurrency, interruption and bad manifests (docs/design.md §4.22–4.22).

Two builds of a new manifest at once end with one complete, verified set or a clear refusal;
Ctrl-C stops the workers and installs nothing; a build that does not reproduce its checksums
says whether to record them; every malformed manifest is one ManifestError naming the file
and the key, before anything is created; the simulator cache checks its files.
Tiny manifests (one or a few scenes of one ball) in temporary directories keep it fast.
"""

from __future__ import annotations

import glob
import os
import signal
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import pytest
from _built_data import TINY_OBJECTS_MANIFEST

from nao_fusion import cli, config
from nao_fusion.data import registry

ONE_SCENE = """name = "{name}"
generator = "balls"
generator_version = 1
seed = 11

[parameters]
colours = {colours}
balls_per_scene = 1
lightings = ["daylight"]
distances_m = [1.4]
replicates = 1
n_distractors = 0

[split]
method = "replicate"
calibration_replicates = 0
"""

# A build in a fresh process (the kind's code, the lock and the workers are the real ones).
# SIGINT as in a terminal: a shell starts background jobs with SIGINT ignored, and a child
# inherits that, so a test run started that way would otherwise send Ctrl-C to a deaf build.
_BUILD = """
import signal
import sys

signal.signal(signal.SIGINT, signal.default_int_handler)
from nao_fusion.data import registry
wait = None if sys.argv[4] == "none" else float(sys.argv[4])
try:
    registry.build(sys.argv[1], jobs=int(sys.argv[5]), wait=wait, manifest_dir=sys.argv[2],
                   data_root=sys.argv[3])
except registry.DatasetBusyError as exc:
    print(f"refused: {exc}", file=sys.stderr)
    sys.exit(3)
"""


def _manifest(folder: Path, name: str = "tiny", colours=("red",)) -> Path:
    path = folder / f"{name}.toml"
    path.write_text(ONE_SCENE.format(name=name, colours=list(colours)).replace("'", '"'))
    return path


def _env() -> dict:
    env = dict(os.environ)
    env.pop("NAO_FUSION_DATA", None)
    return env


def _start(tmp_path: Path, name: str, wait: str, jobs: int, log: Path) -> subprocess.Popen:
    args = [name, str(tmp_path), str(tmp_path / "data"), wait, str(jobs)]
    with open(log, "w") as err:  # the child keeps its own copy of the descriptor
        return subprocess.Popen(
            [sys.executable, "-c", _BUILD, *args],
            env=_env(),
            stdout=subprocess.DEVNULL,
            stderr=err,
            start_new_session=True,
        )


def _wait_for(predicate, procs, what: str, timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        for proc in procs:
            assert proc.poll() is None, f"a build exited before {what}"
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.05)


def _group(pgid: int) -> list[str]:
    """Command lines of the live processes of a process group (Linux /proc)."""
    out = []
    for stat in glob.glob("/proc/[0-9]*/stat"):
        try:
            fields = Path(stat).read_text().rsplit(")", 1)[1].split()
            cmd = Path(stat).with_name("cmdline").read_bytes().replace(b"\0", b" ").decode()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            out.append(cmd)
    return out


# --------------------------------------------------------------------------------------------
# Concurrency and the lock
# --------------------------------------------------------------------------------------------


def test_two_concurrent_builds_of_a_new_manifest_give_one_complete_verified_set(tmp_path):
    """Two builds of a new manifest start while the lock is held; both wait, then compete.

    The test holds the dataset's lock until both builds say they wait, so that they really
    run at the same time; one builds, the other waits for it and finds the set built. A
    stale ``.partial`` of an earlier crash is planted too: removed, never installed. (A
    build that may not wait refuses: ``test_a_held_lock_makes_a_build_wait_or_refuse…``.)
    """
    _manifest(tmp_path)
    data = tmp_path / "data"
    stale = data / "tiny.partial" / "images"
    stale.mkdir(parents=True)
    (stale / "s0099_nao.png").write_bytes(b"left by a crash")
    root = data / "tiny"
    logs = [tmp_path / f"build{i}.log" for i in range(2)]
    procs = []
    try:
        with registry._build_lock(root, "tiny", None):
            procs = [_start(tmp_path, "tiny", "none", 1, log) for log in logs]
            _wait_for(
                lambda: all("waiting for it to finish" in log.read_text() for log in logs),
                procs,
                "both builds to wait for the lock",
            )
            assert not root.exists()
        for proc in procs:
            assert proc.wait(timeout=180) == 0, [log.read_text() for log in logs]
    finally:
        for proc in procs:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
    manifest = tomllib.loads((tmp_path / "tiny.toml").read_text())
    files = sorted(p.relative_to(root).as_posix() for p in root.rglob("*") if p.is_file())
    images = [f"images/s0000_{camera}.png" for camera in ("ip", "nao", "webcam")]
    assert files == ["balls.csv", "frames.csv", *images]
    assert sorted(manifest["outputs"]) == files
    assert registry.verify("tiny", manifest_dir=tmp_path, data_root=data) == []
    assert not (data / "tiny.partial").exists()  # the stale one was removed, not installed


def test_a_held_lock_makes_a_build_wait_or_refuse_and_verify_report_it(tmp_path):
    _manifest(tmp_path)
    data = tmp_path / "data"
    root = data / "tiny"
    kw = {"manifest_dir": tmp_path, "data_root": data}
    with registry._build_lock(root, "tiny", None):
        (data / "tiny.partial").mkdir()
        started = time.monotonic()
        with pytest.raises(registry.DatasetBusyError, match=rf"process {os.getpid()}.*0.2 s"):
            registry.build("tiny", jobs=1, wait=0.2, **kw)
        assert time.monotonic() - started >= 0.2
        assert registry.verify("tiny", **kw)[-1].endswith(
            f"a build of 'tiny' is in progress (process {os.getpid()})"
        )
    problems = registry.verify("tiny", **kw)
    assert "is not built" in problems[0] and "interrupted or failed" in problems[1]
    with pytest.raises(ValueError, match="wait: expected seconds"):
        registry.build("tiny", wait=-1, **kw)


def test_verify_reports_leftovers_and_a_plain_file_in_place_of_the_dataset(tmp_path):
    _manifest(tmp_path)
    data = tmp_path / "data"
    data.mkdir()
    (data / "tiny").write_text("not a directory")
    (data / "tiny.old").mkdir()
    kw = {"manifest_dir": tmp_path, "data_root": data}
    problems = registry.verify(**kw)  # all datasets: found through its leftovers
    assert any("is a file, not a dataset directory" in p for p in problems)
    assert any("tiny.old: the previous copy" in p for p in problems)
    with pytest.raises(registry.DatasetError, match="is a file, not a dataset directory"):
        registry.build("tiny", jobs=1, **kw)


# --------------------------------------------------------------------------------------------
# Interruption
# --------------------------------------------------------------------------------------------


def test_ctrl_c_stops_the_workers_and_installs_nothing(tmp_path):
    """SIGINT to the process group (as Ctrl-C in a terminal) of a build with two workers."""
    _manifest(tmp_path, colours=("red", "blue", "green", "yellow", "cyan", "pink"))
    before = (tmp_path / "tiny.toml").read_text()
    data = tmp_path / "data"
    log = tmp_path / "build.log"
    proc = _start(tmp_path, "tiny", "none", 2, log)
    try:
        # both workers started (they are rendering or importing what they render with)
        _wait_for(
            lambda: sum("spawn_main" in cmd for cmd in _group(proc.pid)) == 2,
            [proc],
            "the two workers",
        )
        time.sleep(0.5)
        os.killpg(proc.pid, signal.SIGINT)
        sent = time.monotonic()
        proc.wait(timeout=60)
        stopped = time.monotonic() - sent
        left = [cmd for cmd in _group(proc.pid) if "spawn_main" in cmd]
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode != 0, "the build ran to its end: the SIGINT did not stop it"
    assert "KeyboardInterrupt" in log.read_text()
    assert left == []  # no worker outlives the build (they were terminated, not waited for)
    print(f"build stopped {stopped:.2f} s after SIGINT")
    assert not (data / "tiny").exists() and not (data / "tiny.partial").exists()
    assert (tmp_path / "tiny.toml").read_text() == before  # nothing recorded


def test_an_error_in_one_worker_stops_the_others(tmp_path):
    import functools
    import math
    import multiprocessing
    import operator

    items = [functools.partial(math.sqrt, -1.0)] + [functools.partial(time.sleep, 60)] * 3
    started = time.monotonic()
    with pytest.raises(ValueError, match="math domain error"):
        registry.run_jobs(operator.call, items, jobs=2, progress=False, desc="", unit="")
    assert time.monotonic() - started < 60  # the sleeping items were cancelled or terminated
    assert multiprocessing.active_children() == []
    with pytest.raises(ValueError, match="jobs: expected a positive number"):
        registry.run_jobs(abs, [1], jobs=True, progress=False, desc="", unit="")


# --------------------------------------------------------------------------------------------
# Checksums that do not reproduce; --force over a plain file
# --------------------------------------------------------------------------------------------


def test_a_mismatch_says_build_again_then_record_and_force_replaces_a_plain_file(tmp_path):
    path = _manifest(tmp_path)
    path.write_text(path.read_text() + '\n[outputs]\n"balls.csv" = "sha256:' + "0" * 64 + '"\n')
    data = tmp_path / "data"
    kw = {"manifest_dir": tmp_path, "data_root": data}
    with pytest.raises(registry.DatasetError, match="build again") as first:
        registry.build("tiny", jobs=1, **kw)
    assert "--record" not in str(first.value)
    assert "1 differ, 0 recorded file(s) were not written, 4 are new" in str(first.value)
    assert any("did not reproduce the recorded checksums" in p for p in registry.verify(**kw))
    with pytest.raises(registry.DatasetError, match="exactly the same fresh files") as second:
        registry.build("tiny", jobs=1, **kw)
    assert "--record" in str(second.value) and "environment.lock" in str(second.value)
    assert not (data / "tiny").exists()  # neither build installed anything
    (data / "tiny").write_text("a file where the dataset goes")
    with pytest.raises(registry.DatasetError, match="is a file"):
        registry.build("tiny", jobs=1, record=True, **kw)
    registry.build("tiny", jobs=1, record=True, force=True, **kw)
    assert registry.verify("tiny", **kw) == []  # no leftover: .partial and the note are gone
    outputs = registry.read_manifest("tiny", manifest_dir=tmp_path)["outputs"]
    assert len(outputs) == 5 and outputs["balls.csv"] != "sha256:" + "0" * 64


# --------------------------------------------------------------------------------------------
# Malformed manifests
# --------------------------------------------------------------------------------------------

GOOD = ONE_SCENE.format(name="bad", colours=["red"]).replace("'", '"')
OBJECTS = TINY_OBJECTS_MANIFEST.replace('name = "tiny"', 'name = "bad"')


@pytest.mark.parametrize(
    ("text", "key"),
    [
        (GOOD.replace("seed = 11", "seed = 11\nseed ="), "not valid TOML"),
        (GOOD.replace("[parameters]", "parameters = 3\n[x]"), "parameters: expected a table"),
        (GOOD.replace('lightings = ["daylight"]', "lightings = []"), "parameters.lightings"),
        (GOOD.replace("distances_m = [1.4]", 'distances_m = ["far"]'), "parameters.distances_m"),
        (GOOD.replace("distances_m = [1.4]", "distances_m = [40]"), "parameters.distances_m"),
        (GOOD.replace("seed = 11", "seed = -1"), "seed: expected an integer in"),
        (GOOD.replace("seed = 11", "seed = true"), "seed: expected an integer"),
        (GOOD.replace("seed = 11", "seed = 1.5"), "seed: expected an integer"),
        (GOOD.replace("seed = 11", "seed = 11\nsede = 12"), "unknown keys ['sede']"),
        (GOOD.replace('name = "bad"', 'name = "good"'), "name: expected 'bad'"),
        (GOOD.replace('generator = "balls"', 'generator = "teapots"'), "generator must be"),
        (GOOD.replace("seed = 11", "seed = 11\noutputs = 3"), "outputs: expected a table"),
        (GOOD + '[outputs]\n"a.csv" = "md5:00"\n', "outputs.'a.csv'"),
        (GOOD + '[outputs]\n"../a.csv" = "sha256:' + "0" * 64 + '"\n', "'../a.csv' is not"),
        (GOOD.replace("balls_per_scene = 1", "balls_per_scene = 0"), "parameters.balls_per_scene"),
        (GOOD.replace("replicates = 1\n", "replicates = 0\n"), "parameters.replicates"),
        (GOOD.replace("calibration_replicates = 0", "calibration_replicates = 2"), "split.cal"),
        (GOOD.replace("n_distractors = 0", "n_distractors = -1"), "parameters.n_distractors"),
        (GOOD.replace('["red"]', '["teal"]'), "parameters.colours[0]"),
        (GOOD.replace('["red"]', '["red", "red"]'), "parameters.colours: repeated"),
        (GOOD + "[parameters.hough]\nparam2 = 2.0\n", "parameters.hough: param2"),
        (GOOD.replace("n_distractors = 0", "n_distractors = 0\nrig = 3"), "parameters.rig"),
        (OBJECTS.replace("n_learn_yaws = 1", "n_learn_yaws = 0"), "parameters.n_learn_yaws"),
        (OBJECTS.replace("[split]", "test_lightings = []\n[split]"), "parameters.test_lig"),
        (OBJECTS.replace("[split]", "test_distance_m = [0.6]\n[split]"), "test_distance_m"),
        (OBJECTS.replace('"learn / test"', "3"), "split.method"),
        (OBJECTS.replace("n_learn_yaws = 1", "n_learn_yaws = 2\nmin_yaw_gap_deg = 170.0"), "yaw"),
    ],
)
def test_a_malformed_manifest_is_one_typed_error_naming_the_file_and_key(tmp_path, text, key):
    (tmp_path / "bad.toml").write_text(text)
    data = tmp_path / "data"
    with pytest.raises(registry.ManifestError) as err:
        registry.build("bad", jobs=1, manifest_dir=tmp_path, data_root=data)
    message = str(err.value)
    assert "bad.toml" in message and key in message, message
    assert isinstance(err.value, registry.DatasetError) and isinstance(err.value, ValueError)
    assert not data.exists()  # refused before anything was created
    problems = registry.verify("bad", manifest_dir=tmp_path, data_root=data)
    assert problems == [message]  # verify reports it as a problem, it does not crash


def test_data_list_and_verify_report_a_broken_manifest_and_go_on(tmp_path, monkeypatch, capsys):
    (tmp_path / "balls_quick.toml").write_bytes(
        (config.MANIFEST_DIR / "balls_quick.toml").read_bytes()
    )
    broken = GOOD.replace('name = "bad"', 'name = "broken"')
    (tmp_path / "broken.toml").write_text(broken.replace("[parameters]", "parameters = 3\n[x]"))
    monkeypatch.setattr(config, "MANIFEST_DIR", tmp_path)
    monkeypatch.setenv("NAO_FUSION_DATA", str(tmp_path / "data"))
    assert cli.main(["data", "list"]) == 1
    out, err = capsys.readouterr()
    assert "balls_quick" in out and "broken" in out
    assert "broken.toml: parameters: expected a table" in err and "Traceback" not in err
    assert cli.main(["data", "verify", "broken"]) == 1
    out, err = capsys.readouterr()
    assert "broken.toml" in err and "Traceback" not in err
    assert cli.main(["data", "build", "broken"]) == 1
    assert "error:" in capsys.readouterr().err
    assert not (tmp_path / "data").exists()


def test_cli_refuses_jobs_zero_and_negative_wait(capsys):
    for args in (["--jobs", "0"], ["--jobs", "-2"], ["--wait", "-1"], ["--wait", "soon"]):
        with pytest.raises(SystemExit) as exit_:
            cli.main(["data", "build", "balls_quick", *args])
        assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "leave the option out for one process per core" in err and "expected seconds" in err


# --------------------------------------------------------------------------------------------
# The simulator cache
# --------------------------------------------------------------------------------------------


def test_the_sim_cache_is_per_user_checked_and_regenerated(tmp_path, monkeypatch):
    from nao_fusion.sim import objects, scenes

    monkeypatch.delenv(scenes.CACHE_ENV, raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert scenes.cache_dir() == tmp_path / "xdg" / "nao-fusion" / "sim"
    assert (scenes.cache_dir().stat().st_mode & 0o777) == 0o700
    monkeypatch.setenv(scenes.CACHE_ENV, str(tmp_path / "cache"))
    mesh = objects.object_mesh("duck")
    texture = scenes.texture_png("parquet", (0.5, 0.4, 0.3), 1)
    good = {p: p.read_bytes() for p in (mesh, texture)}
    mesh.write_bytes(good[mesh][: len(good[mesh]) // 2])  # truncated
    flipped = bytearray(good[texture])
    flipped[100] ^= 0xFF  # same length, one byte altered
    texture.write_bytes(bytes(flipped))
    assert objects.object_mesh("duck").read_bytes() == good[mesh]
    assert scenes.texture_png("parquet", (0.5, 0.4, 0.3), 1).read_bytes() == good[texture]
    Path(f"{mesh}.sha256").unlink()  # a file without its checksum is not trusted either
    mesh.write_bytes(b"planted")
    assert objects.object_mesh("duck").read_bytes() == good[mesh]
    shared = tmp_path / "shared"
    shared.mkdir()
    shared.chmod(0o777)
    monkeypatch.setenv(scenes.CACHE_ENV, str(shared))
    with pytest.raises(PermissionError, match="writable by other users"):
        scenes.sphere_obj()
    if os.getuid() == 0:  # root can hand a directory to another user
        other = tmp_path / "other"
        other.mkdir(mode=0o700)
        os.chown(other, 1, 1)
        monkeypatch.setenv(scenes.CACHE_ENV, str(other))
        with pytest.raises(PermissionError, match="belongs to another user"):
            scenes.cache_dir()
