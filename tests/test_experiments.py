"""nao_fusion.studies.colour_fusion on a synthetic observations table (cameras = colour + noise).

The table is made here from known sRGB colours with seeded noise, so that the expected
behaviour is clear: a noisier camera is less reliable, and fusion is checked against a
direct, per-trial combination with nao_fusion.core.belief.
"""

import numpy as np
import pandas as pd
import pytest

from nao_fusion.core import belief, colours, masses
from nao_fusion.studies import colour_fusion as experiments

NOISE = {"nao": 0.08, "ip": 0.05, "web": 0.12}


@pytest.fixture(scope="module")
def obs():
    rng = np.random.default_rng(0)
    rows = []
    for trial in range(360):
        truth = colours.COLOURS[trial % 9]
        for camera, sd in NOISE.items():
            rgb = np.clip(np.array(colours.DISPLAY_RGB[truth]) + rng.normal(0, sd, 3), 0, 1)
            seen = rng.random() > 0.05
            h, s, v = colours.to_hsv(rgb) if seen else (np.nan,) * 3
            L, a, b = colours.to_lab(rgb) if seen else (np.nan,) * 3
            rows.append(
                dict(
                    trial=trial,
                    camera=camera,
                    split="test" if trial % 2 else "calibration",
                    truth=truth,
                    h=h,
                    s=s,
                    v=v,
                    L=L,
                    a=a,
                    b=b,
                    temperature_K=2700 if trial % 3 == 0 else 6500,
                )
            )
    return experiments.add_fuzzy_outputs(pd.DataFrame(rows))


def test_fuzzy_outputs_nan_where_unseen(obs):
    unseen = obs["h"].isna()
    assert obs.loc[unseen, "y_hsv"].isna().all() and obs.loc[unseen, "y_lab"].isna().all()
    assert obs.loc[~unseen, "y_hsv"].notna().mean() > 0.9


def test_reliability_orders_cameras_by_noise(obs):
    r = experiments.camera_reliability(obs, "hsv", 0.25)
    assert set(r.index) == set(NOISE)
    assert r["ip"] > r["web"] and ((0 <= r) & (r <= 1)).all()


def test_single_camera_rates_are_on_the_test_split(obs):
    rates = experiments.single_camera_rates(obs, "lab", [0.1, 0.4], n_boot=50)
    n_test = (obs["split"] == "test").sum() // len(NOISE)
    overall = rates[(rates.colour == "all") & (rates.metric == "reliable")]
    assert set(overall["n"]) == {n_test}
    assert set(overall["camera"]) == set(NOISE) and set(rates["space"]) == {"lab"}


def test_fuse_matches_direct_combination(obs):
    rel = {"nao": 0.7, "ip": 0.8}
    trials = experiments.fuse(obs, ["nao", "ip"], "hsv", 0.2, rules=["dempster"], reliability=rel)
    test = obs[obs.split == "test"].pivot(index="trial", columns="camera", values="y_hsv")
    m = [masses.from_fuzzy_output(test[c].to_numpy(), 0.2) for c in ("nao", "ip")]
    direct = belief.combine(
        belief.discount(m, [0.7, 0.8]), rule="dempster", on_total_conflict="vacuous"
    )
    np.testing.assert_array_equal(trials["dempster"], experiments.pignistic_decision(direct))
    np.testing.assert_array_equal(trials["trial"], test.index)


def test_fusion_beats_the_noisiest_camera(obs):
    trials = experiments.fuse(obs, ["nao", "ip", "web"], "hsv", 0.25)
    table = experiments.accuracy_table(trials, ["web", "dempster"], n_boot=100)
    overall = table[table.colour == "all"].set_index("method")["rate"]
    assert overall["dempster"] > overall["web"]
    diff = experiments.paired_difference(trials, "dempster", "web", n_boot=200)
    assert diff["ci_low"] > 0


def test_condition_table(obs):
    trials = experiments.fuse(obs, ["nao", "ip"], "lab", 0.25)
    table = experiments.condition_table(trials, ["nao", "dempster"], "temperature_K")
    assert list(table["temperature_K"]) == [2700, 6500]
    assert table["n"].sum() == len(trials)


def test_vacuous_camera_makes_no_decision():
    m = masses.from_fuzzy_output(np.array([np.nan, 4.0]), 0.25)
    assert experiments.pignistic_decision(m).tolist() == [-1, 3]


def test_worked_example_tables():
    ex = experiments.worked_example({"ip": 4.4, "nao": 2.8}, 0.25, {"ip": 0.8, "nao": 0.6})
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
    ],
)
def test_fuse_bad_input(obs, kwargs, message):
    args = dict(space="hsv", eps=0.25) | kwargs
    with pytest.raises(ValueError, match=message):
        experiments.fuse(obs, **args)


def test_missing_columns_are_named():
    with pytest.raises(ValueError, match=r"missing column\(s\) \['L', 'a', 'b'\]"):
        experiments.add_fuzzy_outputs(
            pd.DataFrame(columns=["trial", "camera", "split", "truth", "h", "s", "v"])
        )


# ---- chapter 2–3 reproduction helpers -------------------------------------------------------


def test_compare_camera_sets_matches_fuse_per_set(obs):
    rel = experiments.camera_reliability(obs, "hsv", 0.25)
    both = experiments.compare_camera_sets(
        obs, [("nao", "ip"), ("nao", "ip", "web")], "hsv", 0.25, rules=["dempster", "yager"]
    )
    two = experiments.fuse(obs, ["nao", "ip"], "hsv", 0.25, rules=["dempster", "yager"])
    three = experiments.fuse(obs, ["nao", "ip", "web"], "hsv", 0.25, rules=["dempster"])
    np.testing.assert_array_equal(both["nao+ip/dempster"], two["dempster"])
    np.testing.assert_array_equal(both["nao+ip/yager"], two["yager"])
    np.testing.assert_array_equal(both["nao+ip+web/dempster"], three["dempster"])
    np.testing.assert_array_equal(both["web"], three["web"])
    np.testing.assert_allclose(both["conflict_nao+ip"], two["conflict"])
    assert len(both) == len(two) and experiments.set_label(["nao", "ip"]) == "nao+ip"
    # an explicit reliability is the default one
    same = experiments.compare_camera_sets(obs, [("nao", "ip")], "hsv", 0.25, reliability=rel)
    np.testing.assert_array_equal(same["nao+ip/dempster"], two["dempster"])
    with pytest.raises(ValueError, match="at least one camera set"):
        experiments.compare_camera_sets(obs, [], "hsv", 0.25)


def test_condition_accuracy_agrees_with_condition_table(obs):
    trials = experiments.fuse(obs, ["nao", "ip"], "lab", 0.25)
    tidy = experiments.condition_accuracy(trials, ["nao", "dempster"], "temperature_K", n_boot=50)
    wide = experiments.condition_table(trials, ["nao", "dempster"], "temperature_K")
    for _, row in tidy.iterrows():
        ref = wide.set_index("temperature_K").loc[row["temperature_K"]]
        assert row["rate"] == pytest.approx(ref[row["method"]])
        assert row["n"] == ref["n"] and row["ci_low"] <= row["rate"] <= row["ci_high"]
    assert list(tidy.columns) == ["temperature_K", "method", "rate", "ci_low", "ci_high", "n"]
    with pytest.raises(ValueError, match="by: no column 'kelvin'"):
        experiments.condition_accuracy(trials, ["nao"], "kelvin")


def test_eps_tradeoff_is_paired_and_monotone(obs):
    t = experiments.eps_tradeoff(obs, "hsv", "nao", 0.1, 0.4, n_boot=200).set_index("metric")
    sub = obs[(obs.split == "test") & (obs.camera == "nao")]
    from nao_fusion.core import threshold

    for eps, col in ((0.1, "rate_low"), (0.4, "rate_high")):
        ref = threshold.outcomes(sub["y_hsv"].to_numpy(), sub["truth"].to_numpy(), eps).mean()
        assert t.loc["coverage", col] == pytest.approx(ref["coverage"])
        assert t.loc["gross", col] == pytest.approx(ref["gross"])
    # a wider certainty zone can only add certain decisions and remove hesitations
    assert t.loc["coverage", "change"] >= 0 and t.loc["gross", "change"] <= 0
    assert (t["ci_low"] <= t["change"] + 1e-12).all() and (
        t["change"] <= t["ci_high"] + 1e-12
    ).all()
    with pytest.raises(ValueError, match="eps_low < eps_high"):
        experiments.eps_tradeoff(obs, "hsv", "nao", 0.4, 0.1)
    with pytest.raises(ValueError, match="per-trial rates"):
        experiments.eps_tradeoff(obs, "hsv", "nao", 0.1, 0.4, metrics=["selective_risk"])
    with pytest.raises(ValueError, match="camera: no 'test' rows for camera 'kinect'"):
        experiments.eps_tradeoff(obs, "hsv", "kinect", 0.1, 0.4)


def test_decoy_camera_keeps_marginals_and_loses_information(obs):
    d = experiments.decoy_camera(obs, "ip", seed=1)
    decoy = d[d.camera == "decoy"].set_index("trial")
    ip = obs[obs.camera == "ip"].set_index("trial")
    for split in ("calibration", "test"):
        a = np.sort(decoy.loc[decoy.split == split, "y_hsv"].to_numpy())
        b = np.sort(ip.loc[ip.split == split, "y_hsv"].to_numpy())
        np.testing.assert_array_equal(a, b)  # same outputs, other balls
    rel = experiments.camera_reliability(d, "hsv", 0.25)
    assert rel["decoy"] < 0.5 * rel["ip"]
    assert (decoy["truth"] == ip.loc[decoy.index, "truth"]).all()
    with pytest.raises(ValueError, match="already in obs"):
        experiments.decoy_camera(obs, "ip", name="nao")
    with pytest.raises(ValueError, match="source: camera 'kinect' not in obs"):
        experiments.decoy_camera(obs, "kinect")


def test_claims_rows(obs):
    from nao_fusion.evaluation import claims as reporting

    rows = experiments.claims_chapter2_3(
        obs, two=("nao", "ip"), three=("nao", "ip", "web"), n_boot=200, spaces=("hsv",)
    )
    table = pd.DataFrame(rows)
    assert list(table.columns) == list(reporting.CLAIM_COLUMNS)
    assert table["claim_id"].is_unique
    ids = set(table["claim_id"])
    assert {"ch2_single_unreliable_hsv", "ch3_three_beat_two_hsv"} <= ids
    assert {"ch3_two_beat_single_nao_hsv", "ch3_three_beat_single_web_hsv"} <= ids
    trials = experiments.compare_camera_sets(
        obs, [("nao", "ip"), ("nao", "ip", "web")], "hsv", 0.25
    )
    ref = experiments.paired_difference(trials, "nao+ip/dempster", "nao", n_boot=200)
    row = table.set_index("claim_id").loc["ch3_two_beat_single_nao_hsv"]
    assert row["value"] == pytest.approx(ref["value"]) and row["holds"] == (ref["ci_low"] > 0)
    assert row["ci_low"] == pytest.approx(ref["ci_low"])
    # the same call twice gives the same rows (seeded bootstrap)
    again = experiments.claims_chapter2_3(
        obs, two=("nao", "ip"), three=("nao", "ip", "web"), n_boot=200, spaces=("hsv",)
    )
    assert pd.DataFrame(again).equals(table)


def test_calibrated_rule_base_uses_only_the_calibration_split(obs):
    calibrated = experiments.calibrate_rule_base(obs, "hsv")
    assert calibrated.name == "hsv-balls"
    # the same fit from a table whose test rows are scrambled gives the same rules
    scrambled = obs.copy()
    test = scrambled["split"] == "test"
    scrambled.loc[test, "truth"] = (
        scrambled.loc[test, "truth"].sample(frac=1, random_state=1).to_numpy()
    )
    again = experiments.calibrate_rule_base(scrambled, "hsv")
    assert [str(r) for r in again.rules] == [str(r) for r in calibrated.rules]
    # and it is at least as good as the shipped base on the calibration observations
    y = experiments.add_fuzzy_outputs(obs, ["hsv"], systems={"hsv": calibrated})
    base = experiments.camera_reliability(obs, "hsv", 0.25).mean()
    refit = experiments.camera_reliability(y, "hsv", 0.25).mean()
    assert refit >= base - 0.02


def test_claims_variant_label(obs):
    rows = experiments.claims_chapter2_3(
        obs,
        n_boot=20,
        spaces=["hsv"],
        three=("nao", "ip", "web"),
        variant="v2",
        variant_note="note",
    )
    assert all(r["claim_id"].endswith("_v2") and r["condition"].endswith("; note") for r in rows)


def test_calibration_held_out_never_sees_the_held_out_condition(obs):
    table = experiments.calibration_held_out(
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
    again = experiments.calibration_held_out(
        moved, "hsv", 0.25, by="temperature_K", three=("nao", "ip", "web")
    )
    pd.testing.assert_series_equal(again.iloc[0], table.iloc[0])
