"""nao_fusion.experiments on a synthetic observations table (cameras = colour + noise).

The table is made here from known sRGB colours with seeded noise, so that the expected
behaviour is clear: a noisier camera is less reliable, and fusion is checked against a
direct, per-trial combination with nao_fusion.belief.
"""

import numpy as np
import pandas as pd
import pytest

from nao_fusion import belief, colours, experiments, masses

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
