"""nao_fusion.studies.eps_selection on the synthetic observations (tests/conftest.py)."""

import numpy as np
import pandas as pd
import pytest

from nao_fusion.studies import colour_claims, colour_fusion, eps_selection

SETS = [("nao", "ip"), ("nao", "ip", "web")]
GRID = (0.0, 0.1, 0.25, 0.4)


@pytest.fixture(scope="module")
def curves(obs):
    return eps_selection.rates_against_eps(obs, "hsv", SETS, grid=GRID)


def test_rates_against_eps_are_the_fused_rates_at_each_eps(obs, curves):
    assert set(curves["eps"]) == set(GRID)
    assert set(curves["method"]) == {"nao", "ip", "web", "nao+ip/dempster", "nao+ip+web/dempster"}
    trials = colour_fusion.compare_camera_sets(
        obs, SETS, "hsv", 0.25, rules=["dempster"], split="calibration"
    )
    expected = colour_fusion.correct_table(trials, ["nao+ip/dempster"]).mean().iloc[0]
    got = curves[(curves["eps"] == 0.25) & (curves["method"] == "nao+ip/dempster")]
    assert got["rate"].iloc[0] == pytest.approx(expected)


def test_select_eps_takes_the_best_rate_and_the_smallest_eps_on_ties():
    curves = pd.DataFrame(
        {
            "space": "hsv",
            "split": "calibration",
            "eps": [0.0, 0.1, 0.2, 0.0, 0.1, 0.2],
            "method": ["a", "a", "a", "b", "b", "b"],
            "rate": [0.5, 0.7, 0.6, 0.4, 0.4, 0.4],
            "n": 10,
        }
    )
    chosen = eps_selection.select_eps(curves).set_index("method")["eps"]
    assert chosen.to_dict() == {"a": 0.1, "b": 0.0}


def test_select_eps_refuses_the_test_split(obs, curves):
    test = eps_selection.rates_against_eps(obs, "hsv", SETS, grid=GRID, split="test")
    with pytest.raises(ValueError, match="calibration"):
        eps_selection.select_eps(test)
    with pytest.raises(ValueError, match="curves"):
        eps_selection.select_eps(curves.drop(columns="rate"))


def test_trials_at_selected_eps_use_each_methods_own_eps(obs):
    chosen = {"nao": 0.0, "ip": 0.0, "web": 0.0, "nao+ip/dempster": 0.1}
    chosen["nao+ip+web/dempster"] = 0.4
    trials = eps_selection.trials_at_selected_eps(obs, "hsv", SETS, chosen)
    for eps, method in ((0.1, "nao+ip/dempster"), (0.4, "nao+ip+web/dempster")):
        at = colour_fusion.compare_camera_sets(obs, SETS, "hsv", eps, rules=["dempster"])
        np.testing.assert_array_equal(trials[method].to_numpy(), at[method].to_numpy())
        assert (trials[f"eps_{method}"] == eps).all()
    with pytest.raises(ValueError, match="chosen"):
        eps_selection.trials_at_selected_eps(obs, "hsv", SETS, {"nao": 0.1})


def test_grid_errors_are_typed(obs):
    with pytest.raises(ValueError, match="grid"):
        eps_selection.rates_against_eps(obs, "hsv", SETS, grid=[])
    with pytest.raises(ValueError, match="grid"):
        eps_selection.rates_against_eps(obs, "hsv", SETS, grid=[0.1, 0.1])
    with pytest.raises(ValueError, match="eps"):
        eps_selection.rates_against_eps(obs, "hsv", SETS, grid=[0.7])


def test_claims_at_selected_eps_name_the_chosen_eps(obs):
    rows, chosen = colour_claims.claims_at_selected_eps(
        obs, grid=GRID, three=("nao", "ip", "web"), spaces=["hsv"], n_boot=50
    )
    ids = [r["claim_id"] for r in rows]
    assert ids == [
        "ch3_two_beat_single_tuned_eps_nao_hsv",
        "ch3_two_beat_single_tuned_eps_ip_hsv",
        "ch3_three_beat_two_tuned_eps_hsv",
    ]
    eps_two = chosen.set_index("method").loc["nao+ip/dempster", "eps"]
    assert f"eps {eps_two:g}" in rows[0]["measured"] and f"{eps_two:g}" in rows[0]["condition"]
    assert {r["kind"] for r in rows} == {"thesis", "question"}
