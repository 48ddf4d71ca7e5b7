"""nao_fusion.studies.number_of_sources: camera subsets, one camera added, a decoy camera."""

import numpy as np
import pandas as pd
import pytest

from nao_fusion.studies import colour_fusion as cf
from nao_fusion.studies import colour_observations as co
from nao_fusion.studies import number_of_sources as ns

SETS = [("nao", "ip"), ("nao", "ip", "web"), ("nao", "web"), ("ip", "web")]


@pytest.fixture(scope="module")
def trials(obs):
    return cf.compare_camera_sets(obs, SETS, "hsv", 0.25, rules=["dempster", "yager"])


def test_source_count_rates_are_the_recognition_table(trials):
    table = ns.source_count_rates(trials, SETS, ["dempster", "yager"], n_boot=50)
    assert list(table.columns) == ["n_sources", "cameras", "rule", "rate", "ci_low", "ci_high", "n"]
    assert list(table["n_sources"]) == [1, 1, 1, 2, 2, 3, 3, 2, 2, 2, 2]
    assert list(table["cameras"][:3]) == ["nao", "ip", "web"]
    assert (table["rule"][:3] == "(alone)").all()
    methods = ["nao", "ip", "web"] + [
        f"{cf.set_label(s)}/{r}" for s in SETS for r in ("dempster", "yager")
    ]
    ref = cf.recognition_table(trials, methods, n_boot=50)
    ref = ref[ref["colour"] == "all"]
    np.testing.assert_allclose(table["rate"], ref["rate"])
    np.testing.assert_allclose(table["ci_low"], ref["ci_low"])
    with pytest.raises(ValueError, match="at least two cameras"):
        ns.source_count_rates(trials, [("nao",)], ["dempster"])


def test_add_one_camera_differences(trials):
    table = ns.add_one_camera(trials, SETS, "dempster", n_boot=100)
    assert list(table["label"][:3]) == ["nao+ip + web", "nao+web + ip", "ip+web + nao"]
    assert list(table["label"][3:5]) == ["nao + ip", "ip + nao"]
    assert len(table) == 3 + 2 * 3
    row = table.iloc[0]
    ref = cf.paired_difference(trials, "nao+ip+web/dempster", "nao+ip/dempster", n_boot=100)
    assert row[list(ref)].to_dict() == pytest.approx(ref)
    assert (row["before"], row["added"], row["after"]) == ("nao+ip", "web", "nao+ip+web")
    # the noisiest camera, alone, is the worst baseline: adding the best camera to it helps
    web_plus_ip = table.set_index("label").loc["web + ip"]
    assert web_plus_ip["ci_low"] > 0
    with pytest.raises(ValueError, match="no set whose one-camera-less subset"):
        ns.add_one_camera(trials.drop(columns=["nao", "ip", "web"]), [("nao", "ip")])


def test_decoy_camera_keeps_marginals_and_loses_information(obs):
    d = ns.decoy_camera(obs, "ip", seed=1)
    decoy = d[d.camera == "decoy"].set_index("trial")
    ip = obs[obs.camera == "ip"].set_index("trial")
    for split in ("calibration", "test"):
        a = np.sort(decoy.loc[decoy.split == split, "y_hsv"].to_numpy())
        b = np.sort(ip.loc[ip.split == split, "y_hsv"].to_numpy())
        np.testing.assert_array_equal(a, b)  # same outputs, other balls
    rel = co.discount_reliability(d, "hsv", 0.25)
    assert rel["decoy"] < 0.5 * rel["ip"]
    assert (decoy["truth"] == ip.loc[decoy.index, "truth"]).all()
    with pytest.raises(ValueError, match="already in obs"):
        ns.decoy_camera(obs, "ip", name="nao")
    with pytest.raises(ValueError, match="source: camera 'kinect' not in obs"):
        ns.decoy_camera(obs, "kinect")


def test_discounting_trials_raw_is_reliability_one(obs):
    t = ns.discounting_trials(obs, [("nao", "ip")], "hsv", 0.25)
    assert list(t.columns) == ["trial", "truth", "nao+ip disc", "nao+ip raw"]
    raw = cf.fuse(
        obs, ["nao", "ip"], "hsv", 0.25, rules=["dempster"], reliability={"nao": 1.0, "ip": 1.0}
    )
    disc = cf.fuse(obs, ["nao", "ip"], "hsv", 0.25, rules=["dempster"])
    np.testing.assert_array_equal(t["nao+ip raw"], raw["dempster"])
    np.testing.assert_array_equal(t["nao+ip disc"], disc["dempster"])


def test_decoy_control_discounting_protects(obs):
    with_decoy = ns.decoy_camera(obs, "ip", seed=0)
    out = ns.decoy_control(
        with_decoy,
        "hsv",
        0.25,
        [("nao", "ip", "decoy"), ("nao", "ip")],
        [("nao+ip+decoy disc", "nao+ip+decoy raw"), ("nao+ip+decoy disc", "nao+ip disc")],
        n_boot=100,
    )
    rates = out["rates"].set_index(["cameras", "discounting"])["rate"]
    assert list(out["rates"].columns) == ["cameras", "discounting", "rate"]
    # the decoy hurts less when it is discounted by its (low) calibration reliability
    assert rates["nao+ip+decoy", "discounted"] > rates["nao+ip+decoy", "not discounted"]
    diffs = out["differences"].set_index("label")
    assert diffs.loc["nao+ip+decoy disc − nao+ip+decoy raw", "ci_low"] > 0
    assert out["reliability"]["decoy"] < out["reliability"]["ip"]
    assert isinstance(out["reliability"], pd.Series)
