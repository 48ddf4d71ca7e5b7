"""The nao-fusion command line: data list / verify / build errors, bench discovery."""

import pytest

from nao_fusion import cli


def test_data_list_names_every_manifest(capsys):
    assert cli.main(["data", "list"]) == 0
    out = capsys.readouterr().out
    for name in ("balls", "balls_quick", "objects", "objects_quick", "xkcd_names"):
        assert name in out


def test_unknown_dataset_is_a_clear_error(capsys):
    assert cli.main(["data", "build", "nosuch"]) == 1
    err = capsys.readouterr().err
    assert "no manifest nosuch.toml" in err and "Traceback" not in err


def test_verify_reports_a_missing_file(tmp_path, monkeypatch, capsys):
    from nao_fusion.data import registry as datasets

    monkeypatch.setenv("NAO_FUSION_DATA", str(tmp_path))
    root = datasets.dataset_dir("balls_quick")
    root.mkdir(parents=True)
    (root / "balls.csv").write_text("not the recorded bytes\n")
    assert cli.main(["data", "verify", "balls_quick"]) == 1
    err = capsys.readouterr().err
    assert "balls.csv" in err and "nothing was rebuilt" in err


def test_bench_rejects_unknown_names():
    with pytest.raises(SystemExit):
        cli.main(["bench", "no_such_benchmark"])
