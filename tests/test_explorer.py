"""The explorers (nao_fusion.plotting.explorer) wire controls to tested computations
(nao_fusion.studies.fusion_settings, nao_fusion.studies.threshold_view); here: the wiring, the
static rendering of batch runs, and the threshold view's rates against the Table 2.4 analogue."""

import dataclasses

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

from nao_fusion.core import colours
from nao_fusion.evaluation.rates import risk_coverage
from nao_fusion.plotting import explorer
from nao_fusion.studies import fusion_settings, threshold_view
from nao_fusion.studies.fusion_settings import Setting


@pytest.fixture(scope="module")
def data(obs):
    return fusion_settings.prepare(obs)


def test_camera_sets_fused_first_then_alone():
    assert explorer.camera_sets(["nao", "ip", "web"]) == [
        ("nao", "ip"),
        ("nao", "web"),
        ("ip", "web"),
        ("nao", "ip", "web"),
        ("nao",),
        ("ip",),
        ("web",),
    ]


def test_plot_explorer_draws_every_panel(data):
    setting = Setting(("nao", "ip", "web"), "lab", "florea", (0.1, 0.2, 0.3), tau=0.5)
    view = fusion_settings.explore(data, setting, n_boot=50)
    fig = explorer.plot_explorer(view)
    titles = [ax.get_title() for ax in fig.axes]
    assert {"rates", "per true colour"} <= set(titles)
    assert setting.label() in fig._suptitle.get_text()
    table = explorer.examples_table(view)
    assert table.index.names == ["ball (true colour)", "source"]
    assert len(table) == len(view.examples)
    plt.close(fig)


def test_the_displayed_png_is_drawn_once_uncropped_and_reproducible(data):
    """view_png skips the inline backend's tight bounding box, so the fixed margins must hold
    everything the figure draws."""
    view = fusion_settings.explore(data, Setting(("nao", "ip", "web"), "lab"), n_boot=50)
    png = explorer.view_png(view)
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and png == explorer.view_png(view)
    width, height = int.from_bytes(png[16:20], "big"), int.from_bytes(png[20:24], "big")
    fig = explorer.plot_explorer(view)
    assert (width, height) == tuple(round(v * fig.dpi) for v in fig.get_size_inches())
    drawn = fig.get_tightbbox(fig.canvas.get_renderer())  # in inches
    w, h = fig.get_size_inches()
    assert drawn.x0 >= 0 and drawn.y0 >= 0 and drawn.x1 <= w and drawn.y1 <= h, drawn
    plt.close(fig)


def test_a_figure_updated_in_place_draws_what_a_new_one_draws(data):
    """The widget keeps one ExplorerFigure and moves its artists: after any sequence of
    views, its PNG must be byte-identical to a fresh figure of the last view."""
    settings = [
        Setting(("nao", "ip")),
        Setting(("nao", "ip", "web"), "lab", "florea", (0.1, 0.3, 0.4), tau=0.6),
        Setting(("ip", "web"), "hsv", "pcr6", 0.45, discount=False, rule_base="balls"),
        Setting(("web",), "lab", eps=0.0, tau=0.95),
    ]
    views = [fusion_settings.explore(data, s, n_boot=30) for s in settings]
    kept = explorer.ExplorerFigure(views[0])
    for view in [*views[1:], views[0], views[2]]:
        assert kept.fits(view)
        assert kept.update(view).png() == explorer.view_png(view), view.setting.label()
    other = views[1]
    shrunk = dataclasses.replace(other, confusion=other.confusion.iloc[:-1])
    assert not kept.fits(shrunk)
    with pytest.raises(ValueError, match="confusion labels"):
        kept.update(shrunk)


def test_the_widget_builds_the_setting_its_controls_show(data):
    pytest.importorskip("ipywidgets")
    live = explorer.Explorer(data, Setting(("nao", "ip")), n_boot=20)
    assert live.setting() == Setting(("nao", "ip"))
    live.cameras.value = ("nao", "ip", "web")
    live.per_camera.value = True
    live.camera_eps["web"].value = 0.4
    live.decision.value = True
    live.tau.value = 0.7
    live.rule_base.value = "balls"
    live.discount.value = False
    expected = Setting(("nao", "ip", "web"), eps=(0.25, 0.25, 0.4), tau=0.7)
    expected = Setting(**{**expected.__dict__, "rule_base": "balls", "discount": False})
    assert live.setting() == expected
    assert live.eps.layout.display == "none" and live.camera_eps["web"].layout.display is None
    view = live.view()
    pd.testing.assert_frame_equal(
        view.rates, fusion_settings.explore(data, expected, n_boot=20).rates
    )
    kept = live._figure
    live.tau.value = 0.8
    assert live._figure is kept  # redrawn in place, not rebuilt
    live.cameras.value = ("ip",)
    assert live.rule.disabled and live.camera_eps["web"].layout.display == "none"
    assert "updated in" in live.status.value
    with pytest.raises(TypeError, match="SettingData"):
        explorer.Explorer(object())


def test_batch_runs_draw_the_explorer_statically(data, monkeypatch, capsys):
    monkeypatch.setenv("NAO_FUSION_BATCH", "1")
    assert explorer.explorer(data, Setting(("nao", "web")), n_boot=20) is None
    assert "Image" in capsys.readouterr().out  # displayed once (view_png), no widget


def test_threshold_view_examples_and_rates(obs, monkeypatch, capsys):
    test = obs[obs["split"] == "test"]
    ex = threshold_view.hardest_examples(test, "ip", "lab")
    assert list(ex["truth"]) == [c for c in colours.COLOURS if c in set(ex["truth"])]
    rows = test[test["camera"] == "ip"].dropna(subset=["y_lab"])
    dist = colours.circular_scale_distance(
        rows["y_lab"].to_numpy(), rows["truth"].map(colours.SCALE).to_numpy()
    )
    worst = rows.assign(d=dist).groupby("truth")["d"].max()
    got = colours.circular_scale_distance(
        ex["y_lab"].to_numpy(), ex["truth"].map(colours.SCALE).to_numpy()
    )
    np.testing.assert_allclose(got, worst.loc[ex["truth"]].to_numpy(), atol=1e-9)
    # the rates count every ball, the ones without a colour too, as the Table 2.4 analogue
    cam = test[test["camera"] == "ip"]
    table = risk_coverage(cam["y_lab"], cam["truth"], [0.3]).iloc[0]
    rates = threshold_view.threshold_rates(test, "ip", "lab", 0.3)
    for metric in ("gross", "reliable", "coverage", "error"):
        assert rates[metric] == pytest.approx(table[metric])
    ax = explorer.plot_threshold_view(test, "ip", "lab", 0.3)
    assert f"reliable {table['reliable']:.2f}" in ax.get_title()
    with pytest.raises(ValueError, match="camera"):
        threshold_view.hardest_examples(test, "xtion", "hsv")
    monkeypatch.setenv("NAO_FUSION_BATCH", "1")
    explorer.threshold_explorer(test, eps=0.2, camera="web", space="hsv")
