"""nao_fusion.studies.colour_fusion on a synthetic observations table."""

import numpy as np
import pytest

from nao_fusion.core import belief, colours, masses
from nao_fusion.studies import colour_fusion as cf


def test_fuse_matches_direct_combination(obs):
    rel = {"nao": 0.7, "ip": 0.8}
    trials = cf.fuse(obs, ["nao", "ip"], "hsv", 0.2, rules=["dempster"], reliability=rel)
    test = obs[obs.split == "test"].pivot(index="trial", columns="camera", values="y_hsv")
    m = [masses.from_fuzzy_output(test[c].to_numpy(), 0.2) for c in ("nao", "ip")]
    direct = belief.combine(
        belief.discount(m, [0.7, 0.8]), rule="dempster", on_total_conflict="vacuous"
    )
    np.testing.assert_array_equal(
        trials["dempster"], belief.decide(direct, "pignistic", ties="reject")
    )
    np.testing.assert_array_equal(trials["trial"], test.index)


def test_fusion_beats_the_noisiest_camera(obs):
    trials = cf.fuse(obs, ["nao", "ip", "web"], "hsv", 0.25)
    table = cf.recognition_table(trials, ["web", "dempster"], n_boot=100)
    overall = table[table.colour == "all"].set_index("method")["rate"]
    assert overall["dempster"] > overall["web"]
    diff = cf.paired_difference(trials, "dempster", "web", n_boot=200)
    assert diff["ci_low"] > 0
    assert set(diff) == {"value", "ci_low", "ci_high", "n", "rate_a", "rate_b"}
    assert diff["rate_a"] == pytest.approx(overall["dempster"])
    assert diff["rate_b"] == pytest.approx(overall["web"])
    assert diff["value"] == pytest.approx(diff["rate_a"] - diff["rate_b"])


def test_recognition_table_per_colour(obs):
    trials = cf.fuse(obs, ["nao", "ip"], "hsv", 0.25)
    table = cf.recognition_table(trials, ["nao", "dempster"], n_boot=50)
    assert list(table.columns) == ["method", "colour", "rate", "ci_low", "ci_high", "n"]
    assert list(table["colour"].unique()) == ["all", *colours.COLOURS]
    red = trials[trials["truth"] == colours.colour_index("red")]
    row = table[(table.colour == "red") & (table.method == "nao")].iloc[0]
    assert row["rate"] == pytest.approx((red["nao"] == red["truth"]).mean())
    assert row["n"] == len(red) and row["ci_low"] <= row["rate"] <= row["ci_high"]
    with pytest.raises(ValueError, match=r"no decision column\(s\) \['kinect'\]"):
        cf.recognition_table(trials, ["kinect"])


def test_rates_by_condition(obs):
    trials = cf.fuse(obs, ["nao", "ip"], "lab", 0.25)
    tidy = cf.rates_by_condition(trials, ["nao", "dempster"], "temperature_K", n_boot=50)
    assert list(tidy.columns) == ["temperature_K", "method", "rate", "ci_low", "ci_high", "n"]
    assert list(tidy["temperature_K"].unique()) == [2700, 6500]
    ok = trials.assign(
        nao=trials["nao"] == trials["truth"], dempster=trials["dempster"] == trials["truth"]
    )
    ref = ok.groupby("temperature_K")[["nao", "dempster"]].mean()
    for _, row in tidy.iterrows():
        assert row["rate"] == pytest.approx(ref.loc[row["temperature_K"], row["method"]])
        assert row["ci_low"] <= row["rate"] <= row["ci_high"]
    assert tidy.groupby("method")["n"].sum().eq(len(trials)).all()
    rates_only = cf.rates_by_condition(trials, ["nao"], "temperature_K", n_boot=0)
    assert rates_only["ci_low"].isna().all()
    with pytest.raises(ValueError, match="by: no column 'kelvin'"):
        cf.rates_by_condition(trials, ["nao"], "kelvin")


def test_a_camera_that_saw_nothing_makes_no_decision(obs):
    blind = obs.copy()
    blind.loc[blind["camera"] == "nao", "y_hsv"] = np.nan
    trials = cf.fuse(blind, ["nao", "ip"], "hsv", 0.25, rules=["dempster"])
    assert (trials["nao"] == -1).all()
    # a vacuous source changes nothing: the fused decision is the discounted IP camera's
    alone = cf.fuse(obs, ["nao", "ip"], "hsv", 0.25, rules=["dempster"])
    np.testing.assert_array_equal(trials["dempster"], alone["ip"])


def test_worked_example_tables():
    ex = cf.worked_example({"ip": 4.4, "nao": 2.8}, 0.25, {"ip": 0.8, "nao": 0.6})
    # ip: y = 4.4, d = 0.4 > 0.25 -> hesitation red/brown: m({red, brown}) = 1 - |0.6 - 0.4| = 0.8
    masses_ip = ex["masses"].set_index("focal set")["ip"]
    assert masses_ip["{red, brown}"] == pytest.approx(0.8)
    # discounted by 0.8: 0.64 on the pair, Ω gets 1 - 0.8 = 0.2
    assert ex["discounted"].set_index("focal set").loc["Ω", "ip"] == pytest.approx(0.2)
    assert ex["combined"][["dempster", "yager", "florea"]].sum().to_numpy() == pytest.approx(1.0)
    assert set(ex["decisions"]["source"]) == {"ip", "nao", "dempster", "yager", "florea"}


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(cameras=["nao"]), "at least two cameras"),
        (dict(cameras=["nao", "kinect"]), r"\['kinect'\] not in obs"),
        (dict(cameras=["nao", "ip"], space="rgb"), "space: expected one of"),
        (
            dict(cameras=["nao", "ip"], reliability={"nao": 0.5}),
            r"no value for camera\(s\) \['ip'\]",
        ),
        (dict(cameras="nao"), "cameras: expected a sequence of names, got the string"),
        (dict(cameras=["nao", "nao"]), "cameras: expected distinct cameras"),
        (dict(cameras=["nao", "ip"], rules="dempster"), "rules: expected a sequence of names"),
    ],
)
def test_fuse_bad_input(obs, kwargs, message):
    args = dict(space="hsv", eps=0.25) | kwargs
    with pytest.raises(ValueError, match=message):
        cf.fuse(obs, **args)


def test_compare_camera_sets_matches_fuse_per_set(obs):
    rel = cf.discount_reliability(obs, "hsv", 0.25)
    both = cf.compare_camera_sets(
        obs, [("nao", "ip"), ("nao", "ip", "web")], "hsv", 0.25, rules=["dempster", "yager"]
    )
    two = cf.fuse(obs, ["nao", "ip"], "hsv", 0.25, rules=["dempster", "yager"])
    three = cf.fuse(obs, ["nao", "ip", "web"], "hsv", 0.25, rules=["dempster"])
    np.testing.assert_array_equal(both["nao+ip/dempster"], two["dempster"])
    np.testing.assert_array_equal(both["nao+ip/yager"], two["yager"])
    np.testing.assert_array_equal(both["nao+ip+web/dempster"], three["dempster"])
    np.testing.assert_array_equal(both["web"], three["web"])
    np.testing.assert_allclose(both["conflict_nao+ip"], two["conflict"])
    assert len(both) == len(two) and cf.set_label(["nao", "ip"]) == "nao+ip"
    for bad in ("nao", (), ("nao", 3)):
        with pytest.raises(ValueError, match="cameras: expected a"):
            cf.set_label(bad)
    # an explicit reliability is the default one
    same = cf.compare_camera_sets(obs, [("nao", "ip")], "hsv", 0.25, reliability=rel)
    np.testing.assert_array_equal(same["nao+ip/dempster"], two["dempster"])
    with pytest.raises(ValueError, match="at least one camera set"):
        cf.compare_camera_sets(obs, [], "hsv", 0.25)
