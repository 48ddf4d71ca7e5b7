"""Claims rows and claims merging (the figures gallery: tests/test_reproduce.py)."""

import pandas as pd
import pytest

from nao_fusion.evaluation import claims as reporting


def test_claim_verdicts_and_floor():
    row = reporting.claim("c1", 3, "thesis", "two beat one", "§1.3", "diff", 0.1, 0.02, 0.2, 100)
    assert row["verdict"] == "holds" and list(row) == list(reporting.CLAIM_COLUMNS)
    assert row["mdd"] == pytest.approx(0.09)
    row = reporting.claim("c2", 3, "question", "three beat two", "ours", "d", 0.1, -0.02, 0.2, 9)
    assert row["verdict"] == "inconclusive"
    row = reporting.claim("c3", 3, "question", "x", "ours", "d", 0.0, -0.01, 0.01, 900)
    assert row["verdict"] == "does not hold"
    # a claim "above a floor": 0.3 with [0.25, 0.35] holds above 0.1, not above 0.3
    assert (
        reporting.claim("c4", 2, "thesis", "x", "§1.3", "m", 0.3, 0.25, 0.35, 9, floor=0.1)[
            "verdict"
        ]
        == "holds"
    )
    assert (
        reporting.claim("c5", 2, "thesis", "x", "§1.3", "m", 0.3, 0.25, 0.35, 9, floor=0.3)[
            "verdict"
        ]
        == "inconclusive"
    )
    with pytest.raises(ValueError, match="kind"):
        reporting.claim("c", 3, "guess", "x", "§1", "m", 0, 0, 0, 1)
    with pytest.raises(ValueError, match="source"):
        reporting.claim("c", 3, "thesis", "x", "somewhere", "m", 0, 0, 0, 1)


def test_merge(tmp_path):
    pd.DataFrame([reporting.claim("b", 4, "thesis", "x", "§4", "m", 1, 0.5, 1.5, 3)]).to_csv(
        tmp_path / "claims_ch4.csv", index=False
    )
    pd.DataFrame([reporting.claim("a", 2, "question", "y", "§2", "m", -1, -2, -0.5, 3)]).to_csv(
        tmp_path / "claims_ch2_3.csv", index=False
    )
    out = reporting.merge_claims(tmp_path)
    merged = pd.read_csv(out)
    assert merged["claim_id"].tolist() == ["a", "b"]


def test_merge_without_claims(tmp_path):
    assert reporting.merge_claims(tmp_path) is None


@pytest.mark.parametrize("bad", [None])
def test_claim_requires_numbers(bad):
    with pytest.raises(TypeError):
        reporting.claim("c", 3, "question", "t", "s", "m", bad, 0, 0, 1)


def test_non_distinct_claims_get_their_own_table():
    rows = [
        reporting.claim("ch3_x_hsv", 3, "thesis", "fusion helps", "§1.3", "m", 0.1, 0.05, 0.2, 9),
        reporting.claim("nd_y_hsv", 3, "question", "cautious helps", "ours", "m", 0.1, 0.0, 0.2, 9),
        reporting.claim("nd_y_lab", 3, "question", "cautious helps", "ours", "m", 0.2, 0.1, 0.3, 9),
    ]
    text = reporting.results_markdown(pd.DataFrame(rows))
    chapters, beyond = text.split("**Beyond the thesis")
    assert "fusion helps" in chapters and "cautious helps" not in chapters
    assert beyond.count("cautious helps") == 1 and "| HSV | Lab |" in beyond
