"""nao_fusion.studies.fusion_settings: the fast pipeline of one setting, checked against the
chapter-3 studies (colour_fusion, eps_selection, rule_base_calibration) on the synthetic
observations of tests/conftest.py."""

import numpy as np
import pandas as pd
import pytest

from nao_fusion.core import colours
from nao_fusion.studies import colour_fusion, eps_selection, fusion_settings, rule_base_calibration
from nao_fusion.studies.fusion_settings import Setting

SETS = [("nao", "ip"), ("nao", "ip", "web")]


@pytest.fixture(scope="module")
def data(obs):
    return fusion_settings.prepare(obs)


def _rate(data, setting, split="test"):
    r = fusion_settings.fused_decision(data, setting, split=split)
    return float(np.mean(r.decision == r.truth))


@pytest.mark.parametrize("split", ["calibration", "test"])
def test_rates_are_those_of_the_chapter_3_studies(obs, data, split):
    rules = ("dempster", "yager", "florea")
    ref = eps_selection.rates_against_eps(
        obs, "hsv", SETS, grid=(0.0, 0.25, 0.4), rules=rules, split=split
    )
    for row in ref.itertuples():
        cams, rule = row.method.split("/") if "/" in row.method else (row.method, "dempster")
        setting = Setting(tuple(cams.split("+")), "hsv", rule, row.eps)
        assert _rate(data, setting, split) == pytest.approx(row.rate, abs=1e-12), row


def test_without_discounting_the_reliability_is_one(obs, data):
    setting = Setting(("nao", "ip", "web"), "lab", "yager", 0.3, discount=False)
    r = fusion_settings.fused_decision(data, setting)
    assert r.reliability == {"nao": 1.0, "ip": 1.0, "web": 1.0}
    trials = colour_fusion.fuse(
        obs, ["nao", "ip", "web"], "lab", 0.3, rules=["yager"], reliability=r.reliability
    )
    np.testing.assert_array_equal(r.point, trials["yager"].to_numpy())


def test_balls_rule_base_uses_the_calibrated_outputs_and_cross_fitted_reliabilities(obs, data):
    system = rule_base_calibration.calibrate_rule_base(obs, "hsv")
    reliability = rule_base_calibration.cross_fitted_discount_reliability(obs, "hsv", 0.2)
    from nao_fusion.studies.colour_observations import add_fuzzy_outputs

    rescored = add_fuzzy_outputs(obs, ["hsv"], systems={"hsv": system})
    trials = colour_fusion.fuse(
        rescored, ["nao", "ip"], "hsv", 0.2, rules=["florea"], reliability=reliability
    )
    r = fusion_settings.fused_decision(
        data, Setting(("nao", "ip"), "hsv", "florea", 0.2, rule_base="balls")
    )
    assert r.reliability == pytest.approx(reliability[["nao", "ip"]].to_dict())
    np.testing.assert_array_equal(r.point, trials["florea"].to_numpy())


def test_per_camera_eps(obs, data):
    same = Setting(("nao", "ip"), eps=(0.25, 0.25))
    assert same.eps == 0.25 and _rate(data, same) == _rate(data, Setting(("nao", "ip"), eps=0.25))
    mixed = fusion_settings.fused_decision(data, Setting(("nao", "ip"), eps=(0.1, 0.4)))
    assert mixed.setting.camera_eps() == {"nao": 0.1, "ip": 0.4}
    assert mixed.reliability["nao"] == data.reliability("hsv", "shipped", "nao", 0.1)
    assert mixed.reliability["ip"] == data.reliability("hsv", "shipped", "ip", 0.4)
    # each camera's mass is built at its own ε: the fused decision is the direct combination
    from nao_fusion.core import belief, masses

    frame = masses.colour_frame()
    test = obs[obs["split"] == "test"].pivot(index="trial", columns="camera", values="y_hsv")
    m = [
        belief.discount(
            masses.from_fuzzy_output(test[c].to_numpy(), e, frame), mixed.reliability[c]
        )
        for c, e in (("nao", 0.1), ("ip", 0.4))
    ]
    fused = belief.combine(m, rule="dempster", on_total_conflict="vacuous")
    np.testing.assert_array_equal(mixed.point, belief.decide(fused, "pignistic", ties="reject"))


def test_rejection_tau_decides_only_confident_trials(data):
    base = fusion_settings.fused_decision(data, Setting(SETS[1]))
    strict = fusion_settings.fused_decision(data, Setting(SETS[1], tau=0.6))
    np.testing.assert_array_equal(strict.point, base.point)
    np.testing.assert_array_equal(strict.decision >= 0, base.confidence >= 0.6)
    curve, point = fusion_settings.risk_coverage_point(strict)
    at = curve[np.isclose(curve["tau"], 0.6)].iloc[0]
    assert point["tau"] == 0.6
    assert point["coverage"] == pytest.approx(at["coverage"])
    assert point["risk"] == pytest.approx(at["risk"])
    assert np.all(np.diff(curve["coverage"]) <= 0)  # a larger τ never decides more


def test_rates_colour_table_and_confusion_agree(data):
    r = fusion_settings.fused_decision(data, Setting(SETS[0], "lab", "florea", 0.3))
    rates = fusion_settings.setting_rates(r, n_boot=200).set_index("metric")
    per = fusion_settings.colour_rates(r, n_boot=200)
    overall = per[per["colour"] == "all"].set_index("metric")
    pd.testing.assert_series_equal(rates["value"], overall["value"])
    cm = fusion_settings.setting_confusion(r)
    n = len(r.truth)
    assert cm.to_numpy().sum() == n
    assert np.trace(cm.to_numpy()[:, :-1]) / n == pytest.approx(rates.loc["recognition", "value"])
    assert cm["none"].sum() / n == pytest.approx(rates.loc["no_decision", "value"])
    assert rates.loc["recognition", "value"] + rates.loc["error", "value"] == pytest.approx(
        rates.loc["coverage", "value"]
    )
    for m in fusion_settings.METRICS:
        lo, v, hi = rates.loc[m, ["ci_low", "value", "ci_high"]]
        assert lo <= v + 1e-12 and v <= hi + 1e-12
    red = per[(per["colour"] == "red") & (per["metric"] == "recognition")].iloc[0]
    assert red["value"] == pytest.approx(cm.loc["red", "red"] / cm.loc["red"].sum())


def test_one_camera_is_that_camera_alone(obs, data):
    alone = fusion_settings.fused_decision(data, Setting(("web",), rule="florea"))
    trials = colour_fusion.fuse(obs, ["nao", "web"], "hsv", 0.25, rules=["dempster"])
    np.testing.assert_array_equal(alone.point, trials["web"].to_numpy())
    assert np.all(alone.conflict == 0)


def test_example_masses(data):
    examples = fusion_settings.default_examples(data, 3)
    assert len(examples) == 3
    r = fusion_settings.fused_decision(data, Setting(SETS[0]))
    table = fusion_settings.example_masses(r, examples)
    assert list(table["source"]) == ["nao", "ip", "fused"] * 3
    truth = r.trials.set_index("trial").loc[examples, "truth"]
    assert list(table["truth"][::3]) == [colours.COLOURS[k] for k in truth]
    assert table["masses"].str.startswith("m(").all()
    with pytest.raises(ValueError, match="not trials"):
        fusion_settings.example_masses(r, ["no such ball"])


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"cameras": "nao"}, TypeError, "cameras"),
        ({"cameras": ("nao", "nao")}, ValueError, "distinct"),
        ({"space": "rgb"}, ValueError, "space"),
        ({"rule": "average"}, ValueError, "rule"),
        ({"eps": 0.7}, ValueError, "eps"),
        ({"eps": (0.1, 0.2, 0.3)}, ValueError, "one ε per camera"),
        ({"eps": "0.2"}, TypeError, "eps"),
        ({"discount": "yes"}, TypeError, "discount"),
        ({"rule_base": "mine"}, ValueError, "rule_base"),
        ({"tau": 1.5}, ValueError, "tau"),
    ],
)
def test_bad_settings_are_named(kwargs, error, match):
    with pytest.raises(error, match=match):
        Setting(**{"cameras": ("nao", "ip"), **kwargs})


def test_unprepared_choices_are_named(obs):
    data = fusion_settings.prepare(obs, spaces=["hsv"], rule_bases=["shipped"])
    with pytest.raises(ValueError, match="not prepared"):
        fusion_settings.fused_decision(data, Setting(SETS[0], "lab"))
    with pytest.raises(ValueError, match="not in the data"):
        fusion_settings.fused_decision(data, Setting(("nao", "xtion")))


def test_explore_bundles_every_view_of_one_setting(data):
    setting = Setting(("nao", "web"), "hsv", "florea", (0.2, 0.3), tau=0.5, rule_base="balls")
    view = fusion_settings.explore(data, setting, n_boot=100)
    r = fusion_settings.fused_decision(data, setting)
    pd.testing.assert_frame_equal(view.rates, fusion_settings.setting_rates(r, n_boot=100))
    pd.testing.assert_frame_equal(view.confusion, fusion_settings.setting_confusion(r))
    assert view.point == fusion_settings.risk_coverage_point(r)[1]
    assert view.n == len(r.truth) and view.reliability == r.reliability
    assert len(view.examples) == 3 * len(fusion_settings.default_examples(data))
    again = fusion_settings.explore(data, setting, n_boot=100)
    pd.testing.assert_frame_equal(view.colours, again.colours)  # seeded intervals
