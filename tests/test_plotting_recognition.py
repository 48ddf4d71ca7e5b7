"""Tests of nao_fusion.plotting.recognition: labelled axes, colour bars and interval bars."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

from nao_fusion.plotting import recognition as pr


def test_confusion_has_axis_labels_and_a_colour_bar():
    cm = pd.DataFrame([[3, 1, 0], [0, 2, 2]], index=["a", "b"], columns=["a", "b", "none"])
    fig, ax = plt.subplots()
    pr.plot_confusion(ax, cm, "t")
    assert ax.get_xlabel() and ax.get_ylabel() == "true object"
    assert len(fig.axes) == 2 and fig.axes[1].get_ylabel()  # the colour bar, labelled
    plt.close(fig)


def test_rates_draw_their_intervals():
    rates = pd.DataFrame(
        {
            "combination": ["nao", "nao+ip"],
            "rule": ["none", "dempster"],
            "recognition_rate": [0.8, 0.9],
            "ci_low": [0.7, 0.85],
            "ci_high": [0.88, 0.95],
            "n": [40, 40],
        }
    )
    fig, ax = plt.subplots()
    pr.plot_rates(ax, rates)
    segments = [c for c in ax.collections if hasattr(c, "get_segments")]
    ends = np.sort(np.concatenate([s[:, 1] for c in segments for s in c.get_segments()]))
    np.testing.assert_allclose(ends, [0.7, 0.85, 0.88, 0.95])
    assert "n = 40" in ax.get_title() and ax.get_xlabel() == "sensor set"
    plt.close(fig)


def test_condition_rates_plot_one_series_per_method():
    rates = pd.DataFrame(
        {
            "condition": "blur_px",
            "value": ["0", "0", "8", "8"],
            "method": ["nao", "xtion", "nao", "xtion"],
            "rate": [0.9, 0.4, 0.6, 0.4],
            "ci_low": [0.8, 0.3, 0.5, 0.3],
            "ci_high": [1.0, 0.5, 0.7, 0.5],
            "n": [10, 10, 5, 5],
        }
    )
    fig, ax = plt.subplots()
    pr.plot_condition_rates(ax, rates, "blur (px)")
    assert ax.get_xlabel() == "blur (px)" and len(ax.containers) == 2
    assert [t.get_text() for t in ax.get_xticklabels()] == ["0\nn = 10", "8\nn = 5"]
    with pytest.raises(ValueError, match="rates: expected rows"):
        pr.plot_condition_rates(ax, rates.iloc[:0])
    plt.close(fig)
