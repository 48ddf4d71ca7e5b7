"""nao_fusion.studies.colour_observations on a synthetic observations table."""

import pandas as pd
import pytest

from nao_fusion.studies import colour_observations as co


def test_fuzzy_outputs_nan_where_unseen(obs):
    unseen = obs["h"].isna()
    assert obs.loc[unseen, "y_hsv"].isna().all() and obs.loc[unseen, "y_lab"].isna().all()
    assert obs.loc[~unseen, "y_hsv"].notna().mean() > 0.9


def test_reliability_orders_cameras_by_noise(obs, camera_noise):
    r = co.discount_reliability(obs, "hsv", 0.25)
    assert set(r.index) == set(camera_noise)
    assert r["ip"] > r["web"] and ((0 <= r) & (r <= 1)).all()


def test_single_camera_rates_are_on_the_test_split(obs, camera_noise):
    rates = co.single_camera_rates(obs, "lab", [0.1, 0.4], n_boot=50)
    n_test = (obs["split"] == "test").sum() // len(camera_noise)
    overall = rates[(rates.colour == "all") & (rates.metric == "reliable")]
    assert set(overall["n"]) == {n_test}
    assert set(overall["camera"]) == set(camera_noise) and set(rates["space"]) == {"lab"}


def test_missing_columns_are_named():
    with pytest.raises(ValueError, match=r"missing column\(s\) \['L', 'a', 'b'\]"):
        co.add_fuzzy_outputs(
            pd.DataFrame(columns=["trial", "camera", "split", "truth", "h", "s", "v"])
        )


def test_observations_from_balls_keeps_only_found_colours():
    table = pd.DataFrame(
        {
            "scene_id": ["s1", "s1"],
            "ball": [0, 0],
            "camera": ["nao", "ip"],
            "split": ["test", "test"],
            "colour": ["red", "red"],
            "found": [True, False],
            **{c: [1.0, 2.0] for c in ("hsv_h", "hsv_s", "hsv_v", "lab_l", "lab_a", "lab_b")},
            "lighting": ["daylight", "daylight"],
        }
    )
    obs = co.observations_from_balls(table)
    assert list(obs["trial"]) == ["s1:0", "s1:0"] and list(obs["lighting"]) == ["daylight"] * 2
    assert obs.loc[0, "h"] == 1.0 and obs.loc[1, ["h", "s", "v", "L", "a", "b"]].isna().all()
    with pytest.raises(ValueError, match=r"missing column\(s\) \['found'\]"):
        co.observations_from_balls(table.drop(columns="found"))


def test_bad_space_and_split_are_named(obs):
    with pytest.raises(ValueError, match="space: expected one of"):
        co.discount_reliability(obs, "rgb", 0.25)
    with pytest.raises(ValueError, match="split: expected one of"):
        co.single_camera_rates(obs, "hsv", 0.25, split="train")
    with pytest.raises(TypeError, match="obs: expected a pandas DataFrame"):
        co.check_observations(obs.to_numpy())
