"""Tests of nao_fusion.data.objects: a tiny objects dataset builds, verifies, loads, refuses
tampering; manifest errors; reading one view."""

from __future__ import annotations

import hashlib
import tomllib

import numpy as np
import pytest
from _built_data import TINY_OBJECTS_MANIFEST

from nao_fusion.data import objects as od
from nao_fusion.data import registry
from nao_fusion.sim import objects as ob


def test_build_manifest_verify_and_tamper(tmp_path):
    man_path = tmp_path / "tiny.toml"
    man_path.write_text(TINY_OBJECTS_MANIFEST)
    root = tmp_path / "tiny"
    kw = {"manifest_dir": tmp_path, "data_root": tmp_path}
    assert registry.verify("tiny", **kw) == [
        f"{root}: dataset 'tiny' is not built (run `nao-fusion data build tiny`)"
    ]
    with pytest.raises(registry.DatasetError, match="is not built"):
        registry.load_table("tiny", "views", build_missing=False, **kw)
    registry.build("tiny", jobs=1, **kw)
    man = tomllib.loads(man_path.read_text())
    assert (
        man["parameters"] == tomllib.loads(TINY_OBJECTS_MANIFEST)["parameters"]
    )  # hand-written part kept
    # 2 views × (3 RGB + 3 masks + 1 depth) + views.csv + cameras.csv, hashed by the code
    assert len(man["outputs"]) == 2 * 7 + 2
    for rel, digest in man["outputs"].items():
        assert digest == "sha256:" + hashlib.sha256((root / rel).read_bytes()).hexdigest()
    assert registry.verify("tiny", **kw) == []
    assert registry.build("tiny", **kw) == root  # verifies: left alone
    views = registry.load_table("tiny", **kw)  # the first table of the kind: views
    assert list(views.split) == ["learn", "test"]
    assert list(views.columns[: len(od.VIEW_FIELDS)]) == list(od.VIEW_FIELDS)
    cams = registry.load_table("tiny", "cameras", **kw)
    assert len(cams) == 2 * 3 and set(cams.camera) == {"nao", "ip", "xtion"}
    img = od.read_view(root, views.view_id[0], "xtion")
    assert img["rgb"].shape == (480, 640, 3) and img["mask"].any()
    assert 0.4 < np.median(img["depth_m"][img["mask"] & (img["depth_m"] > 0)]) < 1.5
    assert "depth_m" not in od.read_view(root, views.view_id[0], "nao")
    with pytest.raises(registry.DatasetError, match="view_id, camera: no image"):
        od.read_view(root, "nope", "nao")
    first = sorted(man["outputs"])[0]
    (root / first).write_bytes(b"tampered")
    (root / "extra.txt").write_text("x")
    problems = registry.verify("tiny", **kw)
    assert any("SHA-256 mismatch" in p and first in p for p in problems)
    assert any("unexpected file" in p for p in problems)
    with pytest.raises(registry.DatasetError, match="does not verify"):
        registry.build("tiny", jobs=1, **kw)
    with pytest.raises(registry.DatasetError, match="does not verify"):
        registry.load_table("tiny", **kw)


def test_a_view_row_is_an_object_view():
    row = ob.view_plan(n_learn_yaws=1, n_test_per_object=1, seed=0).iloc[0].to_dict()
    view = od.view_from_row(row)
    assert isinstance(view, ob.ObjectView) and view.view_id == row["view_id"]
    with pytest.raises(ValueError, match=r"row: missing view fields \['seed'\]"):
        od.view_from_row({k: v for k, v in row.items() if k != "seed"})


def test_manifest_errors(tmp_path):
    bad = tmp_path / "bad.toml"
    good = TINY_OBJECTS_MANIFEST.replace('name = "tiny"', 'name = "bad"')
    bad.write_text(good.replace('generator = "objects"', 'generator = "teapots"'))
    with pytest.raises(registry.DatasetError, match="generator must be one of"):
        registry.read_manifest("bad", manifest_dir=tmp_path)
    bad.write_text(good.replace("n_learn_yaws = 1", "n_learn_yaws = 1\ncolour = 3"))
    with pytest.raises(registry.DatasetError, match="parameters: unknown keys"):
        od.plan(registry.read_manifest("bad", manifest_dir=tmp_path))
    bad.write_text(good)
    with pytest.raises(ValueError, match="table: expected one of"):
        registry.load_table("bad", "balls", manifest_dir=tmp_path, data_root=tmp_path)
    with pytest.raises(ValueError, match=r"name: no manifest nope\.toml"):
        registry.read_manifest("nope", manifest_dir=tmp_path)
