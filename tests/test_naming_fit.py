"""Rule bases fitted to human naming (nao_fusion.studies.naming_fit) and their baselines."""

import re

import numpy as np
import pytest

from nao_fusion.core import colours, rulebases
from nao_fusion.data import naming
from nao_fusion.studies import naming_fit


@pytest.fixture(scope="module")
def split():
    return naming.split()


@pytest.mark.parametrize("space", ["hsv", "lab"])
def test_any_parameters_give_ordered_valid_partitions(space):
    shipped = rulebases.load(space)
    theta0 = naming_fit._theta_start(shipped)
    rng = np.random.default_rng(0)
    for scale in (0.0, 0.3, 3.0):
        theta = theta0 + scale * rng.normal(size=theta0.shape) * np.maximum(np.abs(theta0), 1)
        variables = naming_fit.partition_variables(shipped, theta)
        for var, old in zip(variables, shipped.variables, strict=True):
            assert var.labels == old.labels and var.circular == old.circular
            lo, hi = old.range
            x = np.linspace(lo - 50, hi + 50, 2001)
            mu = var.memberships(x)
            assert np.all((mu >= 0) & (mu <= 1))
            if var.circular:
                assert all(mf.kind == "circular_trapezoid" for mf in var.terms.values())
                assert np.allclose(var.memberships(x + 360.0), mu)  # hue stays circular
            else:
                for mf in var.terms.values():
                    assert list(mf.params) == sorted(mf.params)  # ordered trapezoids


def test_start_reproduces_the_shipped_partition_shape():
    shipped = rulebases.load("hsv")
    variables = naming_fit.partition_variables(shipped, naming_fit._theta_start(shipped))
    s_new, s_old = variables[1].terms["mid"].params, shipped.variable("S").terms["mid"].params
    np.testing.assert_allclose(s_new, s_old, atol=1e-5)


def test_soft_agreement_rewards_the_right_constant():
    truth = np.array([0, 3, 4, 8])
    right = np.array([colours.SCALE[colours.COLOURS[t]] for t in truth], float)
    assert naming_fit.soft_agreement(right, truth) > 0.95
    assert naming_fit.soft_agreement(right + 2.0, truth) < 0.01
    assert naming_fit.soft_agreement(np.full(4, np.nan), truth) < 0.01
    np.testing.assert_array_equal(
        naming_fit.predicted_colour([1.2, 9.4, 0.6, np.nan]), [0, 8, 0, -1]
    )


def test_baselines(split):
    cal, ev = split
    assert np.array_equal(naming_fit.knn_predict(cal, cal, k=1), cal["truth"].to_numpy())
    floor = naming_fit.hue_partition_predict(cal, ev)
    assert floor.shape == (len(ev),) and set(floor) <= set(range(9))
    # a name at a colour's median hue takes that colour
    h = colours.to_hsv(naming.rgb_array(cal))[:, 0]
    red = colours.colour_index("red")
    med = colours.circular_median_hue(h[cal["truth"].to_numpy() == red])
    rgb = (colours.from_hsv([med, 1.0, 1.0]) * 255).round().astype(np.uint8)[None]
    probe = cal.iloc[:1].copy()
    probe[["r", "g", "b"]] = rgb
    assert naming_fit.hue_partition_predict(cal, probe)[0] == red


def test_a_short_fit_does_not_lower_the_surrogate(split):
    cal, _ = split
    fis, info = naming_fit.fit_rule_base("hsv", cal, maxiter=1)
    assert info["surrogate"] >= info["surrogate_start"]
    assert len(fis.rules) <= 40 and fis.space == "hsv"


@pytest.mark.parametrize(("name", "limit"), [("hsv_fitted", 40), ("lab_fitted", 80)])
def test_committed_fitted_rule_bases_and_their_stated_agreement(split, name, limit):
    cal, ev = split
    fis = rulebases.load(name)
    assert fis.space == name.split("_")[0] and len(fis.rules) <= limit
    text = (rulebases.Path(rulebases.__file__).parent / f"{name}.toml").read_text()
    stated = re.search(r"calibration (\d\.\d{3}); evaluation (\d\.\d{3})", text)
    row = naming_fit.agreement_table({name: fis}, cal, ev, n_boot=0).set_index("method").loc[name]
    assert float(stated.group(1)) == round(row["calibration"], 3)
    assert float(stated.group(2)) == round(row["agreement"], 3)
    assert (
        fis.explain(
            colours.to_hsv([0.5, 0.3, 0.1])
            if name.startswith("hsv")
            else colours.to_lab([0.5, 0.3, 0.1])
        ).shape[0]
        >= 1
    )


def test_ball_tables_hold_both_chapters_for_each_rule_base():
    from nao_fusion.studies.colour_observations import load_observations, single_camera_rates

    obs = load_observations("balls_quick")
    systems = {
        "shipped": {"hsv": rulebases.load("hsv")},
        "fitted": {"hsv": rulebases.load("hsv_fitted")},
    }
    t = naming_fit.ball_tables(obs, systems, 0.25, n_boot=0)
    assert set(t["table"]) == {"2.5-2.6 reliable", "3.11-3.14 recognition"}
    assert set(t["rule_base"]) == {"shipped", "fitted"} and (t["space"] == "hsv").all()
    assert t["rate"].between(0, 1).all()
    direct = single_camera_rates(obs, "hsv", [0.25], n_boot=0)
    nao = direct[
        (direct["camera"] == "nao") & (direct["colour"] == "all") & (direct["metric"] == "reliable")
    ]
    got = t[
        (t["rule_base"] == "shipped") & (t["table"] == "2.5-2.6 reliable") & (t["method"] == "nao")
    ]
    assert float(got["rate"].iloc[0]) == pytest.approx(float(nao["value"].iloc[0]))
    recognition = t[t["table"] == "3.11-3.14 recognition"]
    assert set(recognition["method"]) == {
        "nao",
        "ip",
        "webcam",
        "nao+ip/dempster",
        "nao+ip+webcam/dempster",
    }


def test_stratified_folds_deal_every_colour_evenly_and_depend_on_the_seed_only():
    truth = np.repeat(np.arange(9), [40, 3, 17, 30, 25, 12, 20, 50, 1])
    folds = naming_fit.stratified_folds(truth, 5, seed=1)
    sizes = np.bincount(folds, minlength=5)
    assert sizes.sum() == truth.size and sizes.max() - sizes.min() <= 1
    for colour in range(9):  # each colour spread as evenly as its count allows
        per_fold = np.bincount(folds[truth == colour], minlength=5)
        assert per_fold.max() - per_fold.min() <= 1
    np.testing.assert_array_equal(folds, naming_fit.stratified_folds(truth, 5, seed=1))
    assert not np.array_equal(folds, naming_fit.stratified_folds(truth, 5, seed=2))
    for bad in (1, 1000, 2.5):
        with pytest.raises(ValueError, match="folds"):
            naming_fit.stratified_folds(truth, bad, seed=1)


def test_choose_iterations_scores_inside_the_calibration_half(split):
    cal, _ = split
    table = naming_fit.choose_iterations("hsv", cal, maxiter=1, folds=2, repeats=2)
    assert list(table["iterations"]) == [0, 1]
    assert table["agreement"].between(0, 1).all()
    assert table.attrs["chosen"] in (0, 1)
    by_repeat = np.array(table.attrs["by_repeat"])
    assert by_repeat.shape == (2, 2)
    np.testing.assert_allclose(by_repeat.mean(axis=0), table["agreement"])
    start = naming_fit.system_at("hsv", naming_fit._theta_start(rulebases.load("hsv")), cal)
    assert len(start.rules) <= 40
    with pytest.raises(ValueError, match="repeats"):
        naming_fit.choose_iterations("hsv", cal, maxiter=1, repeats=0)


def test_choose_setting_keeps_the_setting_of_largest_cross_validated_agreement(split):
    cal, _ = split
    setting, table = naming_fit.choose_setting("hsv", cal, maxiter=1, folds=2, repeats=1)
    by_setting = table.attrs["agreement_by_setting"]
    assert [s for s, _ in by_setting] == naming_fit.settings("hsv")
    assert all(0 <= v <= 1 for _, v in by_setting)
    best = max(v for _, v in by_setting)
    assert setting == next(s for s, v in by_setting if v == best)  # the first of the best
    assert table["agreement"].max() == best


def test_settings_merge_along_lightness_in_lab_only(split):
    cal, _ = split
    assert naming_fit.settings("hsv") == [
        {"balance": True, "merge": False},
        {"balance": False, "merge": False},
    ]
    assert len(naming_fit.settings("lab")) == 4
    with pytest.raises(ValueError, match="space"):
        naming_fit.settings("rgb")
    theta = naming_fit._theta_start(rulebases.load("lab"))
    plain = naming_fit.system_at("lab", theta, cal, balance=False)
    merged = naming_fit.system_at("lab", theta, cal, balance=False, merge=True)
    assert len(merged.rules) < len(plain.rules)
    assert any(all(v != "L" for v, _ in r.premise) for r in merged.rules)
    with pytest.raises(ValueError, match="merge: the hsv rule base"):
        naming_fit.system_at("hsv", naming_fit._theta_start(rulebases.load("hsv")), cal, merge=True)
    with pytest.raises(ValueError, match="merge: the hsv rule base"):
        naming_fit.fit_rule_base("hsv", cal, maxiter=1, merge=True)


def test_the_per_name_surrogate_counts_every_name_alike():
    truth = np.array([0, 0, 0, 8])  # three blue names, one cyan
    y = np.array([1.0, 1.0, 1.0, 5.0])  # the blues right, the cyan wrong
    right = 1 / (1 + np.exp(-0.5 / naming_fit.TAU))  # σ((0.5 − d)/τ) at d = 0; ~0 at d = 4
    per_name = naming_fit.soft_agreement(y, truth, balance=False)
    assert per_name == pytest.approx(3 * right / 4, abs=1e-4)
    balanced = naming_fit.soft_agreement(y, truth)  # half per name, half per colour
    assert balanced == pytest.approx(0.5 * 3 * right / 4 + 0.5 * right / 2, abs=1e-4)


def test_linear_partition_is_a_partition_with_its_crossovers_at_one_half():
    var = naming_fit.linear_partition(
        "a", ["green1", "zero", "red1"], [-10.0, 10.0], [4.0, 2.0], unit="CIE a*"
    )
    assert var.labels == ("green1", "zero", "red1") and var.unit == "CIE a*"
    x = np.linspace(-60, 60, 2401)
    mu = var.memberships(x)
    np.testing.assert_allclose(mu.sum(axis=1), 1.0, atol=1e-9)
    np.testing.assert_allclose(var.memberships(np.array([-10.0, 10.0]))[:, 1], 0.5)
    assert var.terms["zero"].params == pytest.approx((-14.0, -6.0, 8.0, 12.0), abs=1e-5)
    for args, match in [
        ((["a"], [], 1.0), "K ≥ 2 distinct labels"),
        ((["a", "a"], [0.0], 1.0), "K ≥ 2 distinct labels"),
        ((["a", "b", "c"], [0.0], 1.0), "K − 1 crossovers"),
        ((["a", "b", "c"], [1.0, 0.0], 1.0), "crossovers: expected finite and increasing"),
        ((["a", "b"], [np.nan], 1.0), "crossovers: expected finite"),
        ((["a", "b"], [0.0], 0.0), "half_widths: expected one or 1 finite values > 0"),
        ((["a", "b", "c"], [0.0, 1.0], [1.0, 2.0, 3.0]), "half_widths: expected one or 2"),
    ]:
        with pytest.raises(ValueError, match=match):
            naming_fit.linear_partition("a", *args)


def test_a_fit_starts_from_the_variables_it_is_given(split):
    cal, _ = split
    shipped = rulebases.load("lab")
    assert naming_fit.start_variables("lab") == list(shipped.variables)
    fis, info = naming_fit.fit_rule_base("lab", cal, maxiter=1, balance=False)
    same, same_info = naming_fit.fit_rule_base(
        "lab", cal, maxiter=1, balance=False, start=shipped.variables
    )
    np.testing.assert_array_equal(info["theta"], same_info["theta"])
    assert [str(r) for r in fis.rules] == [str(r) for r in same.rules]
    # a finer a* grid: the fit keeps its labels
    labels = ["green3", "green2", "green1", "zero", "red1", "red2", "red3", "red4"]
    finer = naming_fit.linear_partition(
        "a", labels, [-45, -25, -12, -4, 8, 25, 50], 3.0, value_range=(-128, 128)
    )
    start = [shipped.variables[0], finer, shipped.variables[2]]
    fitted, _ = naming_fit.fit_rule_base("lab", cal, maxiter=1, balance=False, start=start)
    assert fitted.variables[1].labels == tuple(labels)
    at_start = naming_fit.system_at("lab", naming_fit._theta_start(start), cal, start=start)
    assert at_start.variables[1].labels == tuple(labels)


def test_a_bad_start_is_named_before_any_fit(split):
    cal, _ = split
    shipped = rulebases.load("lab")
    L, a, b = shipped.variables
    no_zero = naming_fit.linear_partition("a", ["g", "r"], [0.0], 5.0)
    for start, error, match in [
        ([L, a], ValueError, r"start: expected the lab variables \['L', 'a', 'b'\]"),
        ([L, no_zero, b], ValueError, "variable 'a' needs the label 'zero'"),
        ([L, a, "b"], TypeError, "start: expected a SugenoSystem or a sequence"),
        (5, TypeError, "start: expected a SugenoSystem or a sequence"),
        (rulebases.load("hsv"), ValueError, "start: expected the lab variables"),
    ]:
        with pytest.raises(error, match=match):
            naming_fit.choose_iterations("lab", cal, maxiter=1, start=start)
    flat = naming_fit.linear_partition("H", ["red", "green"], [120.0], 5.0)
    with pytest.raises(ValueError, match="variable 'H' must be circular=True"):
        naming_fit.fit_rule_base("hsv", cal, start=[flat, *rulebases.load("hsv").variables[1:]])
