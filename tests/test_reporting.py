"""Claims rows, claims merging and the figures gallery."""

import pandas as pd
import pytest

from nao_fusion.evaluation import claims as reporting


def test_claim_holds_when_interval_above_zero():
    row = reporting.claim("c1", 3, "two beat one", "§3.4", "diff", 0.1, 0.02, 0.2, 100)
    assert row["holds"] is True and list(row) == list(reporting.CLAIM_COLUMNS)
    row = reporting.claim("c2", 3, "two beat one", "§3.4", "diff", 0.1, -0.02, 0.2, 100)
    assert row["holds"] is False


def test_merge_and_gallery(tmp_path):
    pd.DataFrame([reporting.claim("b", 4, "x", "§4", "m", 1, 0.5, 1.5, 3)]).to_csv(
        tmp_path / "claims_ch4.csv", index=False
    )
    pd.DataFrame([reporting.claim("a", 2, "y", "§2", "m", -1, -2, -0.5, 3)]).to_csv(
        tmp_path / "claims_ch2_3.csv", index=False
    )
    out = reporting.merge_claims(tmp_path)
    merged = pd.read_csv(out)
    assert merged["claim_id"].tolist() == ["a", "b"]
    (tmp_path / "04_demo.png").write_bytes(b"png")
    (tmp_path / "04_demo.svg").write_bytes(b"svg")
    text = reporting.write_gallery(tmp_path).read_text()
    assert "![04_demo](04_demo.png)" in text and "[SVG](04_demo.svg)" in text
    assert "[claims.csv](claims.csv) — 2 rows" in text


def test_merge_without_claims(tmp_path):
    assert reporting.merge_claims(tmp_path) is None


@pytest.mark.parametrize("bad", [None])
def test_claim_requires_numbers(bad):
    with pytest.raises(TypeError):
        reporting.claim("c", 3, "t", "s", "m", bad, 0, 0, 1)
