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


# --- every rule and one ε per camera (studies.fusion_settings underneath) ------------------


@pytest.fixture(scope="module")
def data(obs):
    from nao_fusion.studies import fusion_settings

    return fusion_settings.prepare(obs)


def test_fused_rates_against_eps_are_rates_against_eps(obs, data):
    rules = ("dempster", "florea")
    fast = eps_selection.fused_rates_against_eps(
        data, SETS, spaces=["lab"], rules=rules, grid=GRID, splits=["calibration"], n_boot=50
    )
    slow = eps_selection.rates_against_eps(obs, "lab", SETS, grid=GRID, rules=rules)
    slow = slow[slow["method"].str.contains("/")]
    merged = fast.assign(method=fast["cameras"] + "/" + fast["rule"]).merge(
        slow, on=["method", "eps"], suffixes=("", "_slow")
    )
    assert len(merged) == len(slow) == len(fast)
    np.testing.assert_allclose(merged["rate"], merged["rate_slow"], atol=1e-12)
    assert (merged["ci_low"] <= merged["rate"] + 1e-12).all()
    assert (merged["rate"] <= merged["ci_high"] + 1e-12).all()


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda d: eps_selection.fused_rates_against_eps(d, SETS, rules="dempster"), "rules:"),
        (lambda d: eps_selection.fused_rates_against_eps(d, SETS, spaces="hsv"), "spaces:"),
        (lambda d: eps_selection.fused_rates_against_eps(d, ("nao", "ip")), r"camera_sets\[0\]:"),
        (lambda d: eps_selection.rates_against_camera_eps(d, "nao"), "cameras:"),
    ],
)
def test_a_bare_string_for_a_sequence_is_named(data, call, match):
    with pytest.raises(ValueError, match=match + " expected a sequence of names, got the string"):
        call(data)


def test_per_camera_eps_grid_selection_and_test(data):
    grid = (0.0, 0.2, 0.4)
    curves = eps_selection.rates_against_camera_eps(
        data, ("nao", "web"), rules=("dempster",), grid=grid
    )
    assert len(curves) == 9 and curves["common"].sum() == 3
    common = eps_selection.fused_rates_against_eps(
        data,
        [("nao", "web")],
        spaces=["hsv"],
        rules=["dempster"],
        grid=grid,
        splits=["calibration"],
        n_boot=0,
    )
    on_diagonal = curves[curves["common"]].sort_values("eps_nao")["rate"].to_numpy()
    np.testing.assert_allclose(on_diagonal, common.sort_values("eps")["rate"], atol=1e-12)
    chosen = eps_selection.select_camera_eps(curves).set_index("choice")
    best = curves["rate"].max()
    assert chosen.loc["per camera", "rate"] == pytest.approx(best)
    assert chosen.loc["common", "rate"] <= chosen.loc["per camera", "rate"]
    # ties: the smallest total ε among the best
    ties = curves[np.isclose(curves["rate"], best)]
    total = chosen.loc["per camera", ["eps_nao", "eps_web"]].sum()
    assert total == pytest.approx((ties["eps_nao"] + ties["eps_web"]).min())
    scored = eps_selection.camera_eps_on_test(data, chosen.reset_index(), n_boot=100)
    row = scored.iloc[0]
    assert row["gain"] == pytest.approx(row["rate_per_camera"] - row["rate_common"])
    assert row["gain_ci_low"] <= row["gain"] <= row["gain_ci_high"]
    with pytest.raises(ValueError, match="calibration split only"):
        eps_selection.select_camera_eps(curves.assign(split="test"))
