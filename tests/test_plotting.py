"""save_figure / save_table: written only when asked, byte-stable when written."""

import hashlib

import matplotlib.pyplot as plt
import pandas as pd
import pytest

from nao_fusion.plotting import style as plotting


def _figure():
    fig, ax = plt.subplots(figsize=(3, 2))
    ax.plot([0, 1, 2], [1, 0, 1], label="y")
    ax.set_title("stable")
    ax.legend()
    return fig


def test_nothing_written_without_figures_dir(monkeypatch, tmp_path):
    monkeypatch.delenv("NAO_FUSION_FIGURES", raising=False)
    assert plotting.save_figure(_figure(), "00_test") == []
    assert plotting.save_table(pd.DataFrame({"a": [1]}), "00_test") is None


def test_figures_and_tables_are_byte_stable(monkeypatch, tmp_path):
    digests = []
    for run in range(2):
        out = tmp_path / f"run{run}"
        monkeypatch.setenv("NAO_FUSION_FIGURES", str(out))
        paths = plotting.save_figure(_figure(), "00_test")
        table = plotting.save_table(pd.DataFrame({"x": [0.1, 1 / 3], "n": [1, 2]}), "t")
        digests.append([hashlib.sha256(p.read_bytes()).hexdigest() for p in [*paths, table]])
        plt.close("all")
    assert digests[0] == digests[1]
    assert (tmp_path / "run0" / "t.csv").read_text() == "x,n\n0.1,1\n0.333333,2\n"


def test_an_svg_does_not_depend_on_the_last_bit_of_an_axes_position(monkeypatch, tmp_path):
    """matplotlib hashes each clip rectangle's float bounds into its id; a last-bit difference
    (another CPU's SIMD maths) must not change the file when nothing drawn moves."""
    monkeypatch.setenv("NAO_FUSION_FIGURES", str(tmp_path))
    texts = []
    for nudge in (0.0, 1e-15):
        fig = _figure()
        fig.axes[0].set_position([0.125, 0.11 + nudge, 0.775, 0.77])
        texts.append(
            (tmp_path / "00_test.svg").read_text() if plotting.save_figure(fig, "00_test") else ""
        )
        plt.close(fig)
    assert texts[0] == texts[1] and 'clip-path="url(#clip0)"' in texts[0]
    with plt.rc_context({"svg.hashsalt": "nao-fusion"}):  # the raw ids do differ
        raw = []
        for nudge in (0.0, 1e-15):
            fig = _figure()
            fig.axes[0].set_position([0.125, 0.11 + nudge, 0.775, 0.77])
            fig.savefig(tmp_path / "raw.svg")
            raw.append((tmp_path / "raw.svg").read_text())
            plt.close(fig)
    assert raw[0] != raw[1]


@pytest.mark.parametrize("name", ["", "../x", ".hidden", "a/b"])
def test_bad_names(name):
    with pytest.raises(ValueError, match="plain file stem"):
        plotting.save_figure(_figure(), name)
