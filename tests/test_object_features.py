"""Tests of nao_fusion.studies.object_features: the configuration, the 2D/3D features of one
view and the parallel extraction over views."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from nao_fusion.data import registry
from nao_fusion.studies import object_features as of


def test_config_errors_and_table():
    with pytest.raises(ValueError, match="descriptor_3d: expected 'shot' or 'fpfh'"):
        of.RecognitionConfig(descriptor_3d="spin")
    with pytest.raises(ValueError, match="method_2d: expected one of"):
        of.RecognitionConfig(method_2d="akaze")
    for kwargs, match in (
        ({"ratio_2d": 1.5}, r"ratio_2d: expected a ratio in \(0, 1\]"),
        ({"ratio_3d": 0}, "ratio_3d"),
        ({"max_features_2d": 0}, "max_features_2d"),
        ({"mask_dilate_px": -3}, "mask_dilate_px: expected a whole number"),
        ({"box_margin_px": 2.5}, "box_margin_px"),
        ({"voxel_m": 0.0}, r"voxel_m: expected metres in \(0, 1\]"),
        ({"shot_radius_m": float("nan")}, "shot_radius_m"),
        ({"plane_threshold_m": "8 mm"}, "plane_threshold_m"),
    ):  # refused when the configuration is made, not after minutes of extraction
        with pytest.raises(ValueError, match=match):
            of.RecognitionConfig(**kwargs)
    assert of.RecognitionConfig(ratio_2d=None, ratio_3d=1.0).ratio_2d is None
    tab = of.config_table(of.RecognitionConfig())
    assert list(tab.columns) == ["parameter", "value"]
    assert tab.set_index("parameter").loc["shot_radius_m", "value"] == 0.04


def test_features_errors():
    cfg = of.RecognitionConfig()
    with pytest.raises(ValueError, match="mask: expected shape"):
        of.features_2d(np.zeros((40, 40, 3), np.uint8), np.zeros((4, 4), bool), cfg)
    with pytest.raises(ValueError, match="mask: expected shape"):
        of.features_3d(np.zeros((40, 40)), np.zeros((4, 4), bool), {}, cfg)
    empty = of.features_3d(np.zeros((40, 40)), np.zeros((40, 40), bool), {}, cfg)
    assert empty.descriptors.shape == (0, 352)
    fpfh = of.RecognitionConfig(descriptor_3d="fpfh")
    assert of.features_3d(
        np.zeros((40, 40)), np.zeros((40, 40), bool), {}, fpfh
    ).descriptors.shape == (
        0,
        33,
    )
    with pytest.raises(ValueError, match="workers: expected an integer ≥ 1"):
        of.extract_all(pd.DataFrame(), ".", cfg, workers=0)


@pytest.mark.slow
def test_extraction_is_deterministic_and_independent_of_workers():
    views = registry.load_table("objects_quick", "views", progress=False)
    root = registry.dataset_dir("objects_quick")
    some = views.groupby("split").head(2).reset_index(drop=True)
    pool = of.extract_all(some, root, workers=2, progress=False)
    serial = of.extract_all(some, root, workers=1, progress=False)
    assert set(pool) == set(some.view_id)
    for view_id in some.view_id:
        for cam in of.CAMERAS:
            np.testing.assert_array_equal(serial[view_id][cam], pool[view_id][cam])
            assert len(serial[view_id][cam]) > 0 and np.isfinite(serial[view_id][cam]).all()
    first = some.iloc[0].to_dict()  # and one view's features computed on their own
    alone = of.view_features(root, first, "xtion", of.RecognitionConfig()).descriptors
    np.testing.assert_array_equal(alone, serial[first["view_id"]]["xtion"])
    cams = of.view_cameras(some.iloc[0].to_dict())
    assert set(cams) == set(of.CAMERAS)
