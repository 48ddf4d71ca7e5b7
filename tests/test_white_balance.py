"""White balance before the fuzzy system (vision.white_balance, studies.colour_constancy)."""

import numpy as np
import pandas as pd
import pytest
from _built_data import first_test_frame

from nao_fusion.data import registry as datasets
from nao_fusion.studies import colour_constancy as cc
from nao_fusion.studies.colour_observations import load_observations
from nao_fusion.studies.frame_pipeline import recognise_frame
from nao_fusion.vision import balls as vb
from nao_fusion.vision import white_balance as wb


def _encode(linear: np.ndarray) -> np.ndarray:
    import colour

    return np.round(np.clip(colour.cctf_encoding(linear, "sRGB"), 0, 1) * 255).astype(np.uint8)


def _grey(rgb) -> float:
    rgb = np.asarray(rgb, float)
    return float(rgb.max() - rgb.min())


@pytest.mark.parametrize("transform", wb.TRANSFORMS)
def test_the_estimated_light_becomes_white(transform):
    light = np.array([1.0, 0.8, 0.55])  # a warm lamp
    image = _encode(np.full((30, 40, 3), 0.4) * light)
    balance = wb.grey_world(image, transform=transform)
    np.testing.assert_allclose(balance.matrix @ balance.white, 1.0, atol=1e-4)
    out = balance.apply(image[0, 0])
    assert _grey(out) < 2e-3 and _grey(image[0, 0] / 255) > 0.1


def test_neutral_light_changes_nothing():
    balance = wb.adaptation([1.0, 1.0, 1.0])
    np.testing.assert_allclose(balance.matrix, np.eye(3), atol=1e-4)
    px = np.random.default_rng(0).integers(0, 255, (50, 3), dtype=np.uint8)
    np.testing.assert_allclose(balance.apply(px), px / 255.0, atol=1e-3)


def test_luminance_is_kept():
    balance = wb.adaptation([2.0, 1.6, 1.1])  # the scale of the estimate does not matter
    same = wb.adaptation([1.0, 0.8, 0.55])
    np.testing.assert_allclose(balance.matrix, same.matrix, rtol=1e-12)
    assert wb.xyz_luminance(balance.white) == pytest.approx(1.0)


def test_reference_of_known_albedo_recovers_the_light():
    rng = np.random.default_rng(1)
    albedo = np.array([0.30, 0.25, 0.19])  # the simulated floor
    light = np.array([1.0, 0.75, 0.5])
    texture = rng.uniform(0.8, 1.2, (60, 80, 1))  # brightness grain, one chromaticity
    image = _encode(texture * albedo * light * 1.5)
    image[:10, :10] = (250, 10, 10)  # a red ball inside the region: the median ignores it
    balance = wb.reference_white(image, np.ones((60, 80), bool), albedo)
    expected = light / wb.xyz_luminance(light)
    np.testing.assert_allclose(balance.white, expected, rtol=0.03)
    assert balance.method == "reference"


def test_apply_is_vectorised_over_any_shape():
    balance = wb.adaptation([1.0, 0.9, 0.7])
    image = np.random.default_rng(2).integers(0, 256, (4, 5, 6, 3), dtype=np.uint8)
    out = balance.apply(image)
    assert out.shape == image.shape and out.dtype == np.float64
    np.testing.assert_array_equal(out[1, 2], balance.apply(image[1, 2]))
    assert out.min() >= 0 and out.max() <= 1
    np.testing.assert_allclose(balance.apply(image / 255.0), out, atol=1e-12)


def test_bottom_strip_leaves_the_balls_out():
    mask = wb.bottom_strip((100, 50), 0.2, [(25, 95, 3)])
    assert not mask[:80].any() and mask[80:, :10].all()
    assert not mask[95, 25] and mask[95, 40]


@pytest.mark.parametrize(
    ("call", "error", "argument"),
    [
        (lambda: wb.grey_world(np.zeros((4, 4), np.uint8)), ValueError, "image"),
        (lambda: wb.grey_world(np.zeros((4, 4, 3), np.float32)), ValueError, "image"),
        (lambda: wb.grey_world(np.full((4, 4, 3), 100, np.uint8)), ValueError, "image"),
        (lambda: wb.grey_world(np.full((20, 20, 3), 255, np.uint8)), ValueError, "image"),
        (
            lambda: wb.grey_world(np.full((20, 20, 3), 9, np.uint8), mask=np.ones((20, 20))),
            TypeError,
            "mask",
        ),
        (
            lambda: wb.grey_world(np.full((20, 20, 3), 9, np.uint8), mask=np.ones((20, 21), bool)),
            ValueError,
            "mask",
        ),
        (
            lambda: wb.reference_white(np.full((20, 20, 3), 9, np.uint8), None),
            TypeError,
            "mask",
        ),
        (
            lambda: wb.reference_white(
                np.full((20, 20, 3), 9, np.uint8), np.ones((20, 20), bool), (1, 0, 1)
            ),
            ValueError,
            "albedo",
        ),
        (lambda: wb.adaptation([1, 1, 1], transform="CAT99"), ValueError, "transform"),
        (lambda: wb.adaptation([1, 1, 1], transform=2), TypeError, "transform"),
        (lambda: wb.adaptation([1, np.nan, 1]), ValueError, "white_linear"),
        (lambda: wb.adaptation([1, 0, 1]), ValueError, "white_linear"),
        (lambda: wb.srgb_to_linear(np.zeros((3, 2))), ValueError, "rgb"),
        (lambda: wb.srgb_to_linear(np.full((2, 3), 1.5)), ValueError, "rgb"),
        (lambda: wb.srgb_to_linear(np.zeros((2, 3), np.int64)), TypeError, "rgb"),
        (lambda: wb.bottom_strip((10, 10), 0.0), ValueError, "fraction"),
        (lambda: wb.bottom_strip((10, 10), 0.5, margin=0.5), ValueError, "margin"),
        (lambda: wb.bottom_strip((10, 10), 0.5, [(1, 1, -1)]), ValueError, "circles"),
        (lambda: cc.check_method("retinex"), ValueError, "white_balance"),
    ],
)
def test_bad_input_raises_a_typed_error_naming_the_argument(call, error, argument):
    with pytest.raises(error, match=argument):
        call()


def test_mean_colour_refuses_a_white_balance_that_is_not_one():
    image = np.full((40, 40, 3), 120, np.uint8)
    with pytest.raises(TypeError, match="white_balance"):
        vb.mean_colour(image, (20, 20, 10), white_balance="grey_world")


def test_mean_colour_default_is_unchanged():
    image = np.random.default_rng(3).integers(0, 250, (40, 40, 3), dtype=np.uint8)
    for space in ("hsv", "lab"):
        np.testing.assert_array_equal(
            vb.mean_colour(image, (20, 20, 10), space),
            vb.mean_colour(image, (20, 20, 10), space, white_balance=None),
        )


@pytest.fixture(scope="module")
def frame():
    images, near, _ = first_test_frame("balls_quick")
    return images, near


def _same(a: dict, b: dict) -> None:
    assert a["decision"] == b["decision"] and a["conflict"] == b["conflict"]
    np.testing.assert_array_equal(a["betp"], b["betp"])
    np.testing.assert_array_equal(list(a["y"].values()), list(b["y"].values()))
    assert list(a["y"]) == list(b["y"])


@pytest.mark.parametrize("method", cc.METHODS)
@pytest.mark.parametrize("space", ["hsv", "lab"])
def test_the_thread_pool_gives_the_sequential_result(frame, method, space):
    images, near = frame
    rel = dict.fromkeys(images, 0.8)
    seq = recognise_frame(images, space, 0.25, rel, near=near, white_balance=method)
    for workers in (2, 3):
        par = recognise_frame(
            images, space, 0.25, rel, near=near, white_balance=method, workers=workers
        )
        _same(seq, par)


def test_recognise_frame_refuses_bad_workers_and_methods(frame):
    images, _ = frame
    rel = dict.fromkeys(images, 0.8)
    with pytest.raises(ValueError, match="workers"):
        recognise_frame(images, "hsv", 0.25, rel, workers=0)
    with pytest.raises(TypeError, match="workers"):
        recognise_frame(images, "hsv", 0.25, rel, workers=2.0)
    with pytest.raises(ValueError, match="white_balance"):
        recognise_frame(images, "hsv", 0.25, rel, white_balance="auto")


@pytest.fixture(scope="module")
def quick_observations():
    return cc.white_balanced_observations("balls_quick", jobs=1)  # xdist fills the other core


def test_no_white_balance_re_measures_the_dataset(quick_observations):
    stored = load_observations("balls_quick")
    again = quick_observations["none"]
    cols = ["h", "s", "v", "L", "a", "b"]
    a, b = again[cols].to_numpy(float), stored[cols].to_numpy(float)
    np.testing.assert_array_equal(np.isnan(a), np.isnan(b))
    ok = ~np.isnan(b)
    assert np.max(np.abs(a[ok] - b[ok]) / np.maximum(np.abs(b[ok]), 1e-3)) < 1e-5  # 6 digits


def test_the_pipeline_option_is_the_study_s(frame, quick_observations):
    """recognise_frame's white balance gives the y of white_balanced_observations."""
    images, near = frame
    table = datasets.load_table("balls_quick")
    rows = table[(table["split"] == "test") & (table["ball"] == 0)]
    trial = f"{rows['scene_id'].iloc[0]}:0"
    for method in ("grey_world", "floor"):
        out = recognise_frame(
            images, "hsv", 0.25, dict.fromkeys(images, 0.8), near=near, white_balance=method
        )
        obs = quick_observations[method]
        ref = obs[obs["trial"] == trial].set_index("camera")["y_hsv"]
        for cam, y in out["y"].items():
            if np.isfinite(ref[cam]):
                assert y == pytest.approx(ref[cam], abs=1e-9)


def test_effect_table_is_paired_and_labelled(quick_observations):
    plain = quick_observations["none"]
    effect = cc.white_balance_effect(
        plain, {"grey_world": quick_observations["grey_world"]}, 0.25, n_boot=100
    )
    assert set(effect["metric"]) == set(cc.EFFECT_METRICS)
    assert set(effect["effect"]) <= {"helps", "hurts", "inconclusive"}
    assert (effect["ci_low"] <= effect["difference"] + 1e-12).all()
    assert (effect["difference"] <= effect["ci_high"] + 1e-12).all()
    np.testing.assert_allclose(effect["with"] - effect["without"], effect["difference"])
    zero = cc.white_balance_effect(plain, {"none": plain}, 0.25, n_boot=50)
    assert (zero["difference"] == 0).all() and (zero["effect"] == "inconclusive").all()
    shuffled = plain.assign(truth=np.roll(plain["truth"].to_numpy(), 1))
    with pytest.raises(ValueError, match="same trials"):
        cc.white_balance_effect(plain, {"floor": shuffled}, 0.25, n_boot=10)
    assert isinstance(effect, pd.DataFrame)


def test_the_fused_rows_are_the_chapter_3_fusion(quick_observations):
    """Camera "fused": colour_fusion.fuse of each arm, with that arm's own reliabilities."""
    from nao_fusion.studies import colour_fusion

    plain, floor = quick_observations["none"], quick_observations["floor"]
    effect = cc.white_balance_effect(plain, {"floor": floor}, 0.25, spaces=["lab"], n_boot=50)
    fused = effect[(effect["camera"] == cc.FUSED) & (effect["lighting"] == "all")]
    fused = fused.set_index("metric")
    for arm, column in ((plain, "without"), (floor, "with")):
        trials = colour_fusion.fuse(arm, cc.FUSED_CAMERAS, "lab", 0.25, rules=["dempster"])
        decided = trials["dempster"].to_numpy()
        truth = trials["truth"].to_numpy()
        assert fused.loc["reliable", column] == pytest.approx(np.mean(decided == truth))
        assert fused.loc["no_decision", column] == pytest.approx(np.mean(decided < 0))
        assert fused.loc["reliable", "n"] == len(trials)
    single = effect[effect["camera"] != cc.FUSED]
    assert set(single["camera"]) == set(cc.FUSED_CAMERAS)
    none = cc.white_balance_effect(plain, {"floor": floor}, 0.25, fused=None, n_boot=10)
    assert cc.FUSED not in set(none["camera"])


def test_the_effect_figure_has_a_panel_per_space_and_camera(quick_observations):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from nao_fusion.plotting.colour import plot_white_balance_effect

    obs = quick_observations
    effect = cc.white_balance_effect(
        obs["none"], {"grey_world": obs["grey_world"], "floor": obs["floor"]}, 0.25, n_boot=20
    )
    fig = plot_white_balance_effect(effect, "error")
    titles = [ax.get_title() for ax in fig.axes]
    assert titles == [f"{c} · {s}" for s in ("HSV", "Lab") for c in (*cc.FUSED_CAMERAS, "fused")]
    plt.close(fig)
    with pytest.raises(ValueError, match="metric"):
        plot_white_balance_effect(effect, "gross")
    with pytest.raises(ValueError, match="effect"):
        plot_white_balance_effect(effect.drop(columns="ci_low"))


def test_verdict_counts_add_up_to_the_effect_table(quick_observations):
    obs = quick_observations
    effect = cc.white_balance_effect(
        obs["none"], {"grey_world": obs["grey_world"], "floor": obs["floor"]}, 0.25, n_boot=50
    )
    verdicts = cc.white_balance_verdicts(effect)
    lights = sorted(set(effect["lighting"]) - {"all"})
    assert list(verdicts["lighting"].unique()) == [*lights, "all", cc.EACH_LIGHT]
    for (method, metric, light), row in verdicts.set_index(
        ["method", "metric", "lighting"]
    ).iterrows():
        sel = (effect["method"] == method) & (effect["metric"] == metric)
        sel &= (
            effect["lighting"] != "all" if light == cc.EACH_LIGHT else effect["lighting"] == light
        )
        counts = effect.loc[sel, "effect"].value_counts()
        for verdict in ("helps", "hurts", "inconclusive"):
            assert row[verdict] == counts.get(verdict, 0)
        assert row["cells"] == sel.sum()
        assert row["chance"] == pytest.approx(cc.CHANCE_EXCLUSIONS * sel.sum())
    with pytest.raises(ValueError, match="effect"):
        cc.white_balance_verdicts(effect.drop(columns="effect"))


def test_the_prose_helpers_read_the_verdicts_and_rank_the_effects():
    """A hand-made effect table: the lights that lean one way, and the largest changes."""
    rows = [
        # lighting, effect, difference
        ("daylight", "helps", 0.05),
        ("daylight", "helps", 0.20),
        ("daylight", "hurts", -0.01),
        ("tungsten", "hurts", -0.30),
        ("tungsten", "inconclusive", 0.00),
        ("all", "helps", 0.02),
        ("all", "hurts", -0.04),
    ]
    effect = pd.DataFrame(rows, columns=["lighting", "effect", "difference"]).assign(
        method="floor", metric="reliable"
    )
    verdicts = cc.white_balance_verdicts(effect)
    assert cc.verdict_counts(verdicts, "floor", "reliable", cc.EACH_LIGHT)[
        ["helps", "hurts", "cells"]
    ].tolist() == [2, 2, 5]
    helps = cc.leaning_lights(verdicts, "floor", "reliable", "helps")
    assert helps.to_dict("records") == [{"lighting": "daylight", "count": 2, "cells": 3}]
    hurts = cc.leaning_lights(verdicts, "floor", "reliable", "hurts")
    assert hurts.to_dict("records") == [{"lighting": "tungsten", "count": 1, "cells": 2}]
    gains = cc.largest_effects(effect, "floor", "reliable", "helps")
    assert gains["difference"].tolist() == [0.20, 0.05]
    assert cc.largest_effects(effect, "floor", "reliable", "helps", top=1)[
        "difference"
    ].tolist() == [0.20]
    pooled = cc.largest_effects(effect, "floor", "reliable", "hurts", pooled=True)
    assert pooled["difference"].tolist() == [-0.04]
    with pytest.raises(ValueError, match="side"):
        cc.leaning_lights(verdicts, "floor", "reliable", "better")
    with pytest.raises(KeyError, match="grey_world"):
        cc.verdict_counts(verdicts, "grey_world", "reliable", "all")


def test_the_prose_of_the_effects_lists_the_largest_first_then_how_many_more():
    rows = [
        # lighting, effect, difference, without, with
        ("daylight", "helps", 0.05, 0.40, 0.45),
        ("daylight", "helps", 0.20, 0.30, 0.50),
        ("tungsten", "hurts", -0.30, 0.60, 0.30),
        ("all", "helps", 0.02, 0.50, 0.52),
    ]
    effect = pd.DataFrame(
        rows, columns=["lighting", "effect", "difference", "without", "with"]
    ).assign(method="floor", metric="reliable", camera="nao", space="hsv")
    effect["ci_low"], effect["ci_high"] = effect["difference"] - 0.01, effect["difference"] + 0.01
    first = "nao · HSV, daylight 0.30 → 0.50 (+0.20 [+0.19, +0.21])"
    assert cc.effect_text(effect.iloc[1]) == first
    assert cc.effects_text(effect, "floor", "reliable", "helps", top=1) == first + "; and 1 more"
    assert cc.effects_text(effect, "floor", "reliable", "helps", pooled=True) == (
        "nao · HSV 0.50 → 0.52 (+0.02 [+0.01, +0.03])"
    )
    assert cc.effects_text(effect.assign(space="lab"), "floor", "reliable", "hurts") == (
        "nao · Lab, tungsten 0.60 → 0.30 (-0.30 [-0.31, -0.29])"
    )
    assert cc.effects_text(effect, "grey_world", "reliable", "helps") == "none"
    verdicts = cc.white_balance_verdicts(effect)
    assert cc.lights_text(verdicts, "floor", "reliable", "helps") == "daylight (2 of 2)"
    assert cc.lights_text(verdicts, "floor", "error", "helps") == "none of the lights"
