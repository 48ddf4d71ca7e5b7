"""nao_fusion.plotting.fusion on small tables built with the package (headless, Agg).

The plots are checked through what they draw: the heights of the bars, the data of the lines
and bands, the texts of the decisions — compared with the tables they were drawn from.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from matplotlib.collections import PolyCollection

from nao_fusion.core import colours
from nao_fusion.evaluation.rates import detection_rates
from nao_fusion.plotting import fusion as pf
from nao_fusion.plotting import rules as pr
from nao_fusion.studies import colour_fusion, colour_observations


@pytest.fixture(scope="module")
def obs():
    """Three cameras seeing nine colours: y = constant + seeded noise (noisier = worse)."""
    rng = np.random.default_rng(3)
    rows = []
    for trial in range(180):
        truth = colours.COLOURS[trial % 9]
        for camera, sd in {"nao": 0.35, "ip": 0.2, "webcam": 0.5}.items():
            y = colours.SCALE[truth] + rng.normal(0, sd)
            rows.append(
                dict(
                    trial=trial,
                    camera=camera,
                    split="test" if trial % 2 else "calibration",
                    truth=truth,
                    h=0.0,
                    s=0.0,
                    v=0.0,
                    L=0.0,
                    a=0.0,
                    b=0.0,
                    y_hsv=float(np.mod(y - 0.5, 9) + 0.5),
                    lighting="warm" if trial % 4 < 2 else "cold",
                )
            )
    return pd.DataFrame(rows)


@pytest.fixture(scope="module")
def trials(obs):
    return colour_fusion.compare_camera_sets(
        obs, [("nao", "ip"), ("nao", "ip", "webcam")], "hsv", 0.25
    )


def test_method_colour():
    assert pr.method_colour("nao+ip/dempster") == pr.METHOD_STYLE["dempster"]
    assert pr.method_colour("nao+ip/dempster = yager") == pr.METHOD_STYLE["dempster"]
    with pytest.raises(TypeError, match="method: expected a str"):
        pr.method_colour(3)


def test_rule_palette_is_grey_and_apart_from_the_colour_names():
    from matplotlib.colors import to_rgb

    for rule in pr.RULE_MARKER:
        r, g, b = to_rgb(pr.METHOD_STYLE[rule])
        assert max(r, g, b) - min(r, g, b) < 1e-9  # a grey: no hue to mistake for a colour name
    assert len({pr.RULE_MARKER[r] for r in pr.RULE_MARKER}) == len(pr.RULE_MARKER)
    assert len({str(pr.RULE_LINESTYLE[r]) for r in pr.RULE_LINESTYLE}) == len(pr.RULE_LINESTYLE)
    two, three = pr.method_style("nao+ip/dempster"), pr.method_style("nao+ip+webcam/dempster")
    assert two["color"] == three["color"] and (two["ls"], two["mfc"]) != (three["ls"], three["mfc"])
    assert pr.method_style("nao")["marker"] == "s"
    assert pr.method_colour("ip") == pr.METHOD_STYLE["ip"]
    assert pr.method_colour("something", 3) == "C3"


def test_rates_vs_eps_lines_and_bands(obs):
    rates = colour_observations.single_camera_rates(obs, "hsv", [0.0, 0.2, 0.4], n_boot=50)
    ax = pf.plot_rates_vs_eps(rates, metrics=("gross", "reliable"))
    assert len(ax.lines) == 3 * 2
    ip_rel = rates[(rates.camera == "ip") & (rates.colour == "all") & (rates.metric == "reliable")]
    line = next(ln for ln in ax.lines if ln.get_label() == "ip · reliable")
    np.testing.assert_allclose(line.get_ydata(), ip_rel.sort_values("eps")["value"])
    assert line.get_linestyle() == "--"
    bands = [c for c in ax.collections if isinstance(c, PolyCollection)]
    assert len(bands) == 6
    # one colour subset, no hue column
    rates1 = detection_rates(obs.y_hsv.to_numpy(), obs.truth.to_numpy(), [0.1, 0.3], n_boot=0)
    ax = pf.plot_rates_vs_eps(rates1, hue=None, colour="red", metrics=("coverage",))
    assert [ln.get_label() for ln in ax.lines] == ["coverage"] and ax.get_title() == "red"


def test_rates_vs_eps_bad_input(obs):
    with pytest.raises(ValueError, match=r"rates: missing column\(s\) \['ci_low', 'ci_high'\]"):
        pf.plot_rates_vs_eps(pd.DataFrame(columns=["eps", "colour", "metric", "value"]))
    rates = colour_observations.single_camera_rates(obs, "hsv", 0.2, n_boot=0)
    with pytest.raises(ValueError, match="no rows for colour 'mauve'"):
        pf.plot_rates_vs_eps(rates, colour="mauve")
    with pytest.raises(TypeError, match="rates: expected a pandas DataFrame"):
        pf.plot_rates_vs_eps([1, 2])


def test_accuracy_bars_heights_are_rates(trials):
    methods = ["nao", "ip", "nao+ip/dempster", "nao+ip+webcam/dempster"]
    table = colour_fusion.recognition_table(trials, methods, n_boot=50)
    ax = pf.plot_accuracy_bars(table, methods=methods)
    groups = ["all", *colours.COLOURS]
    assert [t.get_text() for t in ax.get_xticklabels()] == groups
    heights = np.array([p.get_height() for p in ax.patches]).reshape(len(methods), len(groups))
    wide = table.pivot(index="colour", columns="method", values="rate").reindex(groups)
    np.testing.assert_allclose(heights, wide[methods].to_numpy().T)
    # two camera sets with the same rule: same colour, told apart by the hatch
    hatches = [ax.patches[j * len(groups)].get_hatch() for j in range(len(methods))]
    assert hatches[2] in ("", None) and hatches[3] == "xx"
    colours_drawn = [ax.patches[j * len(groups)].get_facecolor() for j in range(len(methods))]
    assert colours_drawn[2] == colours_drawn[3]
    with pytest.raises(ValueError, match=r"methods: \['kinect'\] not in table"):
        pf.plot_accuracy_bars(table, methods=["kinect"])


def test_condition_plot(trials):
    methods = ["nao", "nao+ip/dempster"]
    table = colour_fusion.rates_by_condition(trials, methods, "lighting", n_boot=50)
    ax = pf.plot_condition(table, "lighting", methods=methods)
    assert [t.get_text() for t in ax.get_xticklabels()] == ["cold", "warm"]
    assert ax.get_xlabel() == "lighting"
    with pytest.raises(ValueError, match=r"table: missing column\(s\) \['distance_m'\]"):
        pf.plot_condition(table, "distance_m")


def test_condition_plot_numeric_axis_with_units(trials):
    t = trials.assign(distance_m=np.where(trials["trial"] % 3 == 0, 1.0, 3.5))
    methods = ["nao", "nao+ip/dempster", "nao+ip+webcam/dempster"]
    table = colour_fusion.rates_by_condition(t, methods, "distance_m", n_boot=20)
    ax = pf.plot_condition(table, "distance_m", methods=methods)
    assert ax.get_xlabel() == "distance to the ball (m)"
    np.testing.assert_allclose(ax.get_xticks(), [1.0, 3.5])
    # each method's points sit near the values, in rate order
    for line, m in zip(ax.lines[::1], methods, strict=False):
        x = line.get_xdata()
        assert np.all(np.abs(x - np.array([1.0, 3.5])) < 0.5), m
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == methods
    with pytest.raises(ValueError, match=r"methods: \['kinect'\] not in table"):
        pf.plot_condition(table, "distance_m", methods=["kinect"])


@pytest.fixture(scope="module")
def fusions(obs):
    from nao_fusion.studies import rule_comparison

    return rule_comparison.fuse_camera_sets(obs, [("nao", "ip")], ["hsv"], 0.25)


def test_rule_risk_coverage_draws_the_table(fusions):
    from nao_fusion.studies import rule_comparison

    rc = rule_comparison.risk_coverage_by_rule(fusions, taus=[0.0, 0.3, 0.6, 0.9])
    ax = pr.plot_rule_risk_coverage(rc)
    curves = [ln for ln in ax.lines if not ln.get_label().startswith("_")]
    for line in curves:
        g = rc[rc["rule"] == line.get_label()].sort_values("tau")
        np.testing.assert_allclose(line.get_xdata(), g["coverage"])
    assert [ln.get_label() for ln in curves] == list(rule_comparison.RULES)
    assert len(ax.texts) <= len(rule_comparison.RULES)  # τ = 0.5 written once per rule
    with pytest.raises(ValueError, match="several cameras"):
        pr.plot_rule_risk_coverage(pd.concat([rc, rc.assign(cameras="x")]))


def test_rule_reliability_diagram(fusions):
    from nao_fusion.studies import rule_comparison

    summary, bins = rule_comparison.calibration_by_rule(fusions, n_bins=5)
    ax = pr.plot_rule_reliability(bins, summary)
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    ece = summary.set_index("rule")["ece"]
    assert f"dempster (ECE {ece['dempster']:.3f})" in texts
    line = next(ln for ln in ax.lines if ln.get_label().startswith("florea"))
    g = bins[bins["rule"] == "florea"].sort_values("confidence")
    np.testing.assert_allclose(line.get_ydata(), g["accuracy"])


def test_set_rates_bars_stack_to_one(obs, fusions):
    from nao_fusion.studies import rule_comparison

    rates = rule_comparison.set_rates_by_rule(fusions, obs, 0.25, n_boot=20)
    ax = pr.plot_set_rates(rates)
    n = rates["rule"].nunique()
    widths = np.array([p.get_width() for p in ax.patches]).reshape(5, n)
    np.testing.assert_allclose(widths.sum(axis=0), 1.0, atol=1e-9)
    reliable = rates[rates.metric == "reliable"].set_index("rule")["value"]
    np.testing.assert_allclose(widths[0], reliable.reindex(pd.unique(rates["rule"])))
    with pytest.raises(ValueError, match="rates: missing metric"):
        pr.plot_set_rates(rates[rates.metric != "gross"])


def test_eps_decisions_texts():
    y = np.array([4.1, 4.5, 2.0, np.nan])
    truth = np.array(["red", "red", "pink", "cyan"])
    ax = pf.plot_eps_decisions(y, truth, 0.25, labels=["a", "b", "c", "d"])
    texts = [t.get_text() for t in ax.texts]
    assert "✓ red" in texts  # 4.1: certain, right
    assert "? {red, brown}" in texts  # 4.5: hesitation
    assert "✗ purple" in texts  # 2.0 is purple; the truth is pink
    assert "— no colour (true cyan)" in texts
    rows = dict(zip([t.get_text() for t in ax.get_yticklabels()], ax.get_yticks(), strict=True))
    assert rows == {"a": 3, "b": 2, "c": 1, "d": 0}  # first example on top
    with pytest.raises(ValueError, match="same length"):
        pf.plot_eps_decisions([1.0, 2.0], ["blue"], 0.2)


def test_eps_grid_one_panel_per_eps(obs):
    sub = obs[(obs.camera == "nao") & (obs.split == "test")].head(6)
    eps = [0.1, 0.25, 0.4]
    rates = detection_rates(sub.y_hsv.to_numpy(), sub.truth.to_numpy(), eps, n_boot=0)
    fig = pf.plot_eps_grid(sub.y_hsv, sub.truth, eps, rates=rates)
    assert len(fig.axes) == 3
    first = fig.axes[0].get_title()
    gross = rates[(rates.eps == 0.1) & (rates.colour == "all") & (rates.metric == "gross")]
    assert first.startswith("ε = 0.1") and f"gross {gross['value'].iloc[0]:.2f}" in first
    with pytest.raises(ValueError, match="at least one threshold"):
        pf.plot_eps_grid(sub.y_hsv, sub.truth, [])


def test_worked_example_panels():
    ex = colour_fusion.worked_example({"ip": 4.4, "nao": 2.8}, 0.25, {"ip": 0.8, "nao": 0.6})
    fig = pf.plot_worked_example(ex, title="two cameras")
    assert len(fig.axes) == 3
    raw_heights = [p.get_height() for p in fig.axes[0].patches]
    assert max(raw_heights) == pytest.approx(0.8)  # m_ip({red, brown}) (see test_colour_fusion)
    legend = [t.get_text() for t in fig.axes[2].get_legend().get_texts()]
    decisions = ex["decisions"].set_index("source")["decision"]
    assert legend == [f"{s} → {d}" for s, d in decisions.items()]
    with pytest.raises(ValueError, match="missing table 'decisions'"):
        pf.plot_worked_example({k: v for k, v in ex.items() if k != "decisions"})


def test_paired_differences_marks_winners():
    diffs = pd.DataFrame(
        {
            "label": ["wins", "ties", "loses"],
            "value": [0.1, 0.0, -0.1],
            "ci_low": [0.05, -0.02, -0.2],
            "ci_high": [0.2, 0.03, -0.01],
        }
    )
    ax = pf.plot_paired_differences(diffs)
    markers = [ln for ln in ax.lines if ln.get_marker() == "o"]
    assert [m.get_markerfacecolor() for m in markers][1] == "white"
    assert markers[0].get_color() == "#2166ac" and markers[2].get_color() == "#e08214"
    rows = dict(zip([t.get_text() for t in ax.get_yticklabels()], ax.get_yticks(), strict=True))
    assert rows == {"wins": 2, "ties": 1, "loses": 0}  # first comparison on top


def test_crop_around_and_ball_views():
    img = np.zeros((100, 200, 3), np.uint8)
    img[40:60, 140:160] = 255  # a "ball" of radius 10 at (150, 50)
    crop = pf.crop_around(img, 150, 50, 10, zoom=2)
    assert crop.shape == (40, 40, 3) and crop[20, 20].tolist() == [255, 255, 255]
    edge = pf.crop_around(img, 195, 5, 2, zoom=4)  # r < 8 counts as 8; clipped at the border
    assert edge.shape == (5 + 32, 200 - (195 - 32), 3)  # rows 0…36, columns 163…199
    fig = pf.plot_ball_views({"nao": img, "ip": img}, {"nao": (150, 50, 10), "ip": (20, 20, 5)})
    assert [ax.get_title() for ax in fig.axes] == ["nao camera", "ip camera"]
    assert fig.axes[0].images[0].get_array().shape == (80, 80, 3)
    with pytest.raises(ValueError, match=r"no ball position for camera\(s\) \['ip'\]"):
        pf.plot_ball_views({"ip": img}, {})
    with pytest.raises(ValueError, match="outside the 200x100 image"):
        pf.crop_around(img, 250, 50, 10)
    with pytest.raises(ValueError, match="finite pixel coordinates"):
        pf.crop_around(img, np.nan, 50, 10)


def test_conflict_warning_bars_are_the_aurocs(fusions):
    from nao_fusion.studies import rule_comparison

    warning = rule_comparison.conflict_warning(fusions)
    ax = pr.plot_conflict_warning(warning)
    heights = [p.get_height() for p in ax.patches]
    np.testing.assert_allclose(heights, warning["auroc"])  # one group: bars in rule order
    assert [t.get_text() for t in ax.get_xticklabels()] == ["HSV · nao+ip"]
    with pytest.raises(ValueError, match=r"warning: missing column"):
        pr.plot_conflict_warning(warning.drop(columns="auroc"))
