"""nao_fusion.plotting.colour and .rig: what they draw, and what they refuse (headless, Agg).

The drawings are checked through their data (one line per label, the curve's points); the
refusals name the argument, rather than failing inside matplotlib on an attribute.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pytest

from nao_fusion.core import rulebases
from nao_fusion.evaluation.rates import risk_coverage
from nao_fusion.plotting import colour as pc
from nao_fusion.plotting import rig as prig


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def test_memberships_draw_one_line_per_label():
    system = rulebases.load("hsv")
    variable = system.variables[0]
    ax = pc.plot_memberships(variable)
    assert [line.get_label() for line in ax.get_lines()] == list(variable.labels)
    x, mu = ax.get_lines()[0].get_data()
    np.testing.assert_allclose(mu, variable.memberships(x)[:, 0])
    fig = pc.plot_system_memberships(system)
    assert len(fig.axes) == system.n_inputs


def test_risk_coverage_draws_each_curve_from_its_table():
    y = np.array([1.0, 2.2, 3.5, 4.1, 5.0, 6.4, 7.0, 8.2, 9.0])
    truth = np.arange(9)
    curve = risk_coverage(y, truth, np.linspace(0, 0.5, 11))
    ax = pc.plot_risk_coverage({"hsv": curve})
    x, risk = ax.get_lines()[0].get_data()
    np.testing.assert_allclose(x, curve["coverage"])
    np.testing.assert_allclose(risk, curve["selective_risk"])


@pytest.mark.parametrize(
    ("call", "error", "match"),
    [
        (lambda: pc.plot_memberships("H"), TypeError, "variable: expected a LinguisticVariable"),
        (lambda: pc.plot_system_memberships({}), TypeError, "system: expected a SugenoSystem"),
        (lambda: pc.plot_decision_surface(None), TypeError, "system: expected a SugenoSystem"),
        (lambda: pc.plot_risk_coverage({}), ValueError, "curves: expected a non-empty dict"),
        (
            lambda: pc.plot_risk_coverage(
                {"hsv": risk_coverage(np.ones(2), np.zeros(2, int))[["eps"]]}
            ),
            ValueError,
            r"curves\['hsv'\]: missing column",
        ),
        (lambda: prig.rig_layout_figure(scene="balls"), TypeError, "scene: expected a Scene"),
        (lambda: prig.rig_layout_figure(rig="nao"), TypeError, "rig: expected a Rig"),
    ],
)
def test_bad_arguments_are_named(call, error, match):
    with pytest.raises(error, match=match):
        call()
