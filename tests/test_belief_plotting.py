"""Tables and bar charts of nao_fusion.plotting.belief (headless, Agg)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pytest

from nao_fusion.core.belief import Frame, combine
from nao_fusion.evaluation.tables import decision_table, focal_set_name, mass_table
from nao_fusion.plotting.belief import bar_bel_pl_betp, bar_rule_masses

F = Frame(["pink", "red", "brown"])


def test_focal_set_name():
    assert focal_set_name(F, 0) == "∅"
    assert focal_set_name(F, F.omega) == "Ω"
    assert focal_set_name(F, 0b011) == "{pink, red}"


def test_mass_and_decision_tables():
    m1 = F.mass({"red": 0.8, F.labels: 0.2})
    m2 = F.mass({("pink", "red"): 0.6, "pink": 0.4})
    res = {"cam 1": m1, "cam 2": m2, "Dempster": combine([m1, m2])}
    t = mass_table(res)
    assert list(t.columns) == ["cam 1", "cam 2", "Dempster"]
    assert list(t.index) == ["{pink}", "{red}", "{pink, red}", "Ω"]  # by size, Ω last
    assert t.loc["{red}", "Dempster"] == pytest.approx(0.48 / 0.68, abs=1e-4)
    assert t.loc["{pink}", "cam 1"] == 0
    d = decision_table(res)
    assert list(d["decision"]) == ["red", "pink", "red"]
    row = d.set_index("rule").loc["Dempster"]
    assert row["bel"] <= row["BetP"] <= row["pl"]
    # a vacuous mass ties every label: the first label by default, no decision with "reject"
    vac = {"blind": F.vacuous()}
    assert decision_table(vac)["decision"].item() == F.labels[0]
    blind = decision_table(vac, ties="reject").iloc[0]
    assert blind["decision"] == "(none)" and np.isnan(blind["BetP"])
    with pytest.raises(ValueError, match="ties"):
        decision_table(vac, ties="random")
    with pytest.raises(ValueError, match="non-empty dict"):
        mass_table({})
    with pytest.raises(ValueError, match=r"expected batch shape \(\)"):
        mass_table({"batch": F.vacuous(2)})


def test_bar_charts_draw_one_bar_per_value():
    m = F.mass({"red": 0.5, ("pink", "red"): 0.5})
    ax = bar_bel_pl_betp(m, title="t")
    assert len(ax.patches) == 3 * F.n
    heights = np.array([p.get_height() for p in ax.patches]).reshape(3, F.n)
    np.testing.assert_allclose(heights[1], m.pignistic())  # middle group is BetP
    plt.close(ax.figure)
    res = {"a": m, "b": F.vacuous()}
    ax = bar_rule_masses(res)
    assert len(ax.patches) == 2 * 3  # 3 focal sets ({red}, {pink, red}, Ω) × 2 rules
    plt.close(ax.figure)
