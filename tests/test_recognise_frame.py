"""frame_pipeline.recognise_frame: the whole chapter-3 chain on one real three-camera frame."""

import numpy as np
import pytest
from _built_data import first_test_frame

from nao_fusion.studies.colour_observations import load_observations
from nao_fusion.studies.frame_pipeline import recognise_frame


@pytest.fixture(scope="module")
def frame():
    return first_test_frame("balls_quick")


def test_frame_chain_matches_the_table_pipeline(frame):
    images, near, rows = frame
    out = recognise_frame(images, "hsv", 0.25, dict.fromkeys(images, 0.8), near=near)
    assert set(out["y"]) == set(images)
    assert out["betp"].shape == (9,) and out["betp"].sum() == pytest.approx(1.0)
    # the per-camera y equals the rule base on the dataset's mean colour of that ball (found again)
    obs = load_observations("balls_quick")
    trial = f"{rows['scene_id'].iloc[0]}:0"
    ref = obs[obs["trial"] == trial].set_index("camera")["y_hsv"]
    for cam, y in out["y"].items():
        if np.isfinite(ref[cam]):
            assert y == pytest.approx(ref[cam], abs=1e-4)  # the CSV keeps 6 significant digits


def test_blind_cameras_give_no_decision(frame):
    images, _, _ = frame
    blank = {c: np.zeros_like(im) for c, im in images.items()}
    out = recognise_frame(blank, "lab", 0.25, dict.fromkeys(blank, 0.8))
    assert out["decision"] is None and all(np.isnan(v) for v in out["y"].values())


@pytest.mark.parametrize("space", ["hsv", "lab"])
def test_the_window_gives_the_whole_image_s_result(frame, space):
    images, near, _ = frame
    rel = {"nao": 0.7, "ip": 0.8, "webcam": 0.6}
    fast = recognise_frame(images, space, 0.25, rel, near=near)
    slow = recognise_frame(images, space, 0.25, rel, near=near, window=False)
    assert fast["y"] == slow["y"] and fast["decision"] == slow["decision"]
    np.testing.assert_array_equal(fast["betp"], slow["betp"])
    assert fast["conflict"] == slow["conflict"]
    with pytest.raises(TypeError, match="window"):
        recognise_frame(images, space, 0.25, rel, near=near, window="yes")
