"""nao_fusion.plotting.non_distinct on tables of nao_fusion.studies.non_distinct (headless).

Each plot is checked through what it draws, against the table it was drawn from.
"""

from __future__ import annotations

import numpy as np
import pytest

from nao_fusion.plotting import non_distinct as pnd
from nao_fusion.studies import non_distinct as nd

CAMS = ["nao", "ip", "web"]


@pytest.fixture(scope="module")
def tables(obs):
    fusions = nd.fuse_discounted(obs, [CAMS], "hsv", 0.25)
    trials = nd.decision_table(fusions, "hsv")
    distinct = nd.distinctness(trials, CAMS, by=["colour"], n_boot=20)
    learned = nd.learn_discounts(obs, "hsv", 0.25)
    gain = nd.gain_by_group(
        trials, "nao+ip+web/normalized_cautious", "nao+ip+web/dempster", distinct, CAMS, n_boot=20
    )
    copies = nd.copy_test(obs, "hsv", 0.25, n_boot=20)
    return {"distinct": distinct, "learned": learned.table(), "gain": gain, "copies": copies}


def test_dependence_draws_every_pair_and_its_all_line(tables):
    ax = pnd.plot_dependence(tables["distinct"])
    d = tables["distinct"]
    assert len(ax.containers) == 3  # one errorbar series per pair
    y = ax.containers[0].lines[0].get_ydata()
    first = d[(d["pair"] == "nao–ip") & (d["group"] != "all")]["yule_q"].to_numpy()
    np.testing.assert_allclose(y[: len(first)], first)
    dashed = [ln for ln in ax.get_lines() if ln.get_linestyle() == "--"]
    assert len(dashed) == 3
    with pytest.raises(ValueError, match="measure"):
        pnd.plot_dependence(d, measure="kappa")
    with pytest.raises(ValueError, match="grouped by"):
        pnd.plot_dependence(d, by="lighting")


def test_both_wrong_puts_one_point_per_pair_and_group(tables):
    ax = pnd.plot_both_wrong(tables["distinct"])
    d = tables["distinct"]
    points = sum(len(c.get_offsets()) for c in ax.collections)
    assert points == len(d)
    np.testing.assert_allclose(ax.get_lines()[0].get_xdata(), [0, 1])  # the diagonal


def test_learned_reliabilities_draw_the_contextual_points(tables):
    ax = pnd.plot_learned_reliabilities(tables["learned"])
    ctx = tables["learned"].query("discounting == 'contextual' and camera == 'nao'")
    np.testing.assert_allclose(ax.get_lines()[0].get_ydata(), ctx["reliability"].to_numpy())


def test_copy_test_figure(tables):
    fig = pnd.plot_copy_test(tables["copies"])
    left, _ = fig.axes
    heights = [p.get_height() for p in left.patches]
    copies = tables["copies"]
    np.testing.assert_allclose(heights, (copies["n_changed"] / copies["n"]).to_numpy())


def test_gain_vs_dependence_skips_undefined_q(tables):
    ax = pnd.plot_gain_vs_dependence(tables["gain"])
    shown = np.isfinite(tables["gain"]["mean_q"]).sum()
    assert len(ax.containers) == shown
