"""The committed claims table: claims that can fail, credited to the thesis only where it says so.

These read ``figures/claims.csv`` (written by ``make reproduce``), ``docs/thesis.md`` and the
README's results block, so a stale or typed result fails here.
"""

from __future__ import annotations

import re
from pathlib import Path

import pandas as pd
import pytest

from nao_fusion.evaluation import claims, statistics

ROOT = Path(__file__).resolve().parent.parent
CLAIMS = ROOT / "figures" / "claims.csv"


@pytest.fixture(scope="module")
def table() -> pd.DataFrame:
    return pd.read_csv(CLAIMS)


def _thesis_sections() -> dict[str, str]:
    """docs/thesis.md: anchor → the text of its section (up to the next anchor)."""
    text = (ROOT / "docs" / "thesis.md").read_text()
    parts = re.split(r'<a id="([^"]+)"></a>', text)
    return {parts[i]: parts[i + 1] for i in range(1, len(parts) - 1, 2)}


def test_every_claim_has_a_kind_and_a_verdict_that_can_go_either_way(table):
    assert list(table.columns[: len(claims.CLAIM_COLUMNS)]) == list(claims.CLAIM_COLUMNS)
    assert set(table["kind"]) <= set(claims.KINDS)
    assert set(table["verdict"]) <= set(statistics.VERDICTS)
    assert table["claim_id"].is_unique
    recomputed = [
        statistics.verdict(lo - f, hi - f)
        for lo, hi, f in zip(table.ci_low, table.ci_high, table.floor, strict=True)
    ]
    assert table["verdict"].tolist() == recomputed
    # the forced eps rows (coverage up, gross down: true by construction) are properties now
    assert not table["claim_id"].str.contains("eps_certainty|eps_reliability").any()


def test_thesis_claims_cite_sections_that_docs_thesis_md_quotes(table):
    sections = _thesis_sections()
    problems = []
    for row in table[table["kind"] == "thesis"].itertuples():
        cited = re.findall(r"§(\d+(?:\.\d+)*)", row.source)
        anchors = ["s" + c.replace(".", "-") for c in cited]
        if "Résumé" in row.source:
            anchors.append("resume")
        if not anchors:
            problems.append(f"{row.claim_id}: no section in {row.source!r}")
        for anchor in anchors:
            if anchor not in sections:
                problems.append(f"{row.claim_id}: docs/thesis.md has no section {anchor}")
            elif "Stated" not in sections[anchor]:
                problems.append(f"{row.claim_id}: docs/thesis.md {anchor} states nothing")
    assert not problems, "\n".join(problems)


def test_readme_results_block_is_rendered_from_the_claims_table(table):
    text = (ROOT / "README.md").read_text()
    assert claims.RESULTS_BEGIN in text and claims.RESULTS_END in text
    block = text.split(claims.RESULTS_BEGIN, 1)[1].split(claims.RESULTS_END, 1)[0]
    assert block.strip() == claims.results_markdown(table).strip(), (
        "README's results block is not what make reproduce writes from figures/claims.csv"
    )


def test_update_results_block_rewrites_only_the_block(tmp_path, table):
    readme = tmp_path / "README.md"
    readme.write_text(f"# x\n{claims.RESULTS_BEGIN}\nold 0.97\n{claims.RESULTS_END}\ntail\n")
    csv = tmp_path / "claims.csv"
    table.to_csv(csv, index=False)
    assert claims.update_results_block(readme, csv) is True
    new = readme.read_text()
    assert new.startswith("# x\n") and new.endswith("tail\n") and "old 0.97" not in new
    assert claims.update_results_block(readme, csv) is False
    readme.write_text("no markers")
    with pytest.raises(ValueError, match="block"):
        claims.update_results_block(readme, csv)


def test_the_results_block_says_what_each_verdict_means_with_the_margin_used(table):
    head = claims.results_markdown(table).splitlines()[0]
    margin = f"±{statistics.PRACTICAL_MARGIN:g}"
    for verdict in statistics.VERDICTS:
        assert f"{verdict}: " in head, verdict
    assert margin in head
    # the margin is the one verdict() uses: an interval just inside it does not hold
    inside = 0.99 * statistics.PRACTICAL_MARGIN
    assert statistics.verdict(-inside, inside) == "does not hold"
    assert statistics.verdict(-inside, 1.01 * statistics.PRACTICAL_MARGIN) == "inconclusive"
