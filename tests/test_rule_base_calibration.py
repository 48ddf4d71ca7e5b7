"""nao_fusion.studies.rule_base_calibration: refit on the calibration split, held-out test."""

import pandas as pd
import pytest

from nao_fusion.studies import colour_observations as co
from nao_fusion.studies import rule_base_calibration as rbc


def test_calibrated_rule_base_uses_only_the_calibration_split(obs):
    calibrated = rbc.calibrate_rule_base(obs, "hsv")
    assert calibrated.name == "hsv-balls"
    # the same fit from a table whose test rows are scrambled gives the same rules
    scrambled = obs.copy()
    test = scrambled["split"] == "test"
    scrambled.loc[test, "truth"] = (
        scrambled.loc[test, "truth"].sample(frac=1, random_state=1).to_numpy()
    )
    again = rbc.calibrate_rule_base(scrambled, "hsv")
    assert [str(r) for r in again.rules] == [str(r) for r in calibrated.rules]
    # and it is at least as good as the shipped base on the calibration observations
    y = co.add_fuzzy_outputs(obs, ["hsv"], systems={"hsv": calibrated})
    base = co.discount_reliability(obs, "hsv", 0.25).mean()
    refit = co.discount_reliability(y, "hsv", 0.25).mean()
    assert refit >= base - 0.02


def test_calibration_held_out_never_sees_the_held_out_condition(obs):
    table = rbc.calibration_held_out(
        obs, "hsv", 0.25, by="temperature_K", three=("nao", "ip", "web")
    )
    assert list(table["held_out"]) == [2700, 6500]
    assert table["n"].sum() == obs.loc[obs["split"] == "test", "trial"].nunique()
    rates = table[["nao", "ip", "web", "nao+ip/dempster", "nao+ip+web/dempster"]].to_numpy()
    assert ((rates >= 0) & (rates <= 1)).all()
    # the held-out lighting's own calibration balls are never used for its row: scrambling
    # their labels leaves that row unchanged
    moved = obs.copy()
    held = (moved["temperature_K"] == 2700) & (moved["split"] == "calibration")
    moved.loc[held, "truth"] = "cyan"
    again = rbc.calibration_held_out(
        moved, "hsv", 0.25, by="temperature_K", three=("nao", "ip", "web")
    )
    pd.testing.assert_series_equal(again.iloc[0], table.iloc[0])


def test_cross_fitted_discount_reliability_scores_each_ball_with_a_rule_base_that_never_saw_it(obs):
    crossed = rbc.cross_fitted_discount_reliability(obs, "hsv", 0.25, folds=2, seed=1)
    fitted = co.discount_reliability(
        co.add_fuzzy_outputs(obs, ["hsv"], systems={"hsv": rbc.calibrate_rule_base(obs, "hsv")}),
        "hsv",
        0.25,
    )
    assert set(crossed.index) == set(fitted.index)
    assert ((crossed >= 0) & (crossed <= 1)).all()
    # the in-sample reliabilities are at least as optimistic, camera by camera, on average
    assert crossed.mean() <= fitted.mean() + 1e-12
    again = rbc.cross_fitted_discount_reliability(obs, "hsv", 0.25, folds=2, seed=1)
    pd.testing.assert_series_equal(crossed, again)
    with pytest.raises(ValueError, match="folds"):
        rbc.cross_fitted_discount_reliability(obs, "hsv", 0.25, folds=1)
