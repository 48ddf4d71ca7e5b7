"""Numbers in prose come from the computed tables.

Every decimal number (``0.97``, ``11.5``) and percentage (``82 %``) in a notebook's markdown
cells, and in README's results block (between ``<!-- results:begin -->`` and
``<!-- results:end -->``), must be a value of the committed tables, at the precision printed:
a notebook's own ``figures/NN_*.csv`` (and the tables of :data:`EXTRA_TABLES`) and ``figures/claims.csv`` (README: every table of
``figures/``). The parameters a notebook sets in its ``parameters`` cell count as values too.
Section, table and figure numbers (§2.5.1, Table 3.11, Fig. 2.13), link targets and inline
code are not results and are skipped. A failure lists every number that no table holds.

Numbers a notebook computes should be printed by a code cell (e.g. Markdown rendered from the
DataFrame) rather than typed; this test catches the ones that were typed and went stale.
"""

from __future__ import annotations

import ast
import json
import re
from functools import cache
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parent.parent
FIGURES = ROOT / "figures"

#: Notebooks whose markdown is checked: every notebook (test_every_notebook_is_checked).
CHECKED: tuple[str, ...] = (
    "00_overview.ipynb",
    "01_colour_spaces.ipynb",
    "02_sugeno_colour_detection.ipynb",
    "03_threshold_tradeoff.ipynb",
    "04_belief_functions_primer.ipynb",
    "05_two_camera_fusion.ipynb",
    "06_three_camera_fusion.ipynb",
    "07_heterogeneous_object_recognition.ipynb",
    "08_find_the_ball.ipynb",
    "09_non_distinct_sources.ipynb",
    "10_explorer.ipynb",
)

#: Tables a notebook writes under names without its ``NN_`` prefix (the thesis's table numbers
#: and the rule-comparison tables), as glob patterns.
EXTRA_TABLES: dict[str, tuple[str, ...]] = {
    "02": ("table_2_*.csv",),
    "03": ("table_2_*.csv",),
    "05": ("table_3_1[12]*.csv",),
    "06": ("table_3_1[34]*.csv", "rules_*.csv", "fused_set_rates.csv"),
    "07": ("table_4_*.csv",),
    "09": ("claims_non_distinct.csv",),
    "00": ("claims.csv",),
}

# a percentage first, so that "41.5%" is read as a percentage, not as 41.5
_NUMBER = re.compile(r"(?<![\w.§])(-?\d+(?:\.\d+)?\s?%|-?\d+\.\d+)(?![\w.]*\d)")
_NOT_RESULTS = [
    re.compile(r"\]\([^)]*\)"),  # link targets
    re.compile(r"`[^`]*`"),  # inline code
    # the confidence level of every interval is a convention, not a result
    re.compile(r"95\s?%(?=\s*(paired |percentile )?(bootstrap )?(confidence )?(intervals?|CIs?))"),
    re.compile(
        r"(§|Tables?|Figs?\.?|Figures?|Appendix|[Cc]hapters?|ch\.|Eq\.?|version|v)\s*"
        r"\d[\d.]*(\s*(–|-|/|,|and)\s*\d[\d.]*)*"
    ),
]


def _prose(text: str) -> str:
    for pattern in _NOT_RESULTS:
        text = pattern.sub(" ", text)
    return text


def numbers_in(text: str) -> list[str]:
    """The decimal numbers and percentages of a piece of markdown, as written."""
    return [m.group(1).replace(" ", "") for m in _NUMBER.finditer(_prose(text))]


@cache
def _table_values(paths: tuple[Path, ...]) -> np.ndarray:
    values = []
    for path in paths:
        table = pd.read_csv(path)
        for column in table.columns:
            numeric = pd.to_numeric(table[column], errors="coerce").dropna()
            values.append(numeric.to_numpy(dtype=float))
            # numbers inside text cells ("reliable=0.439; holds if …")
            if table[column].dtype == object:
                text = " ".join(table[column].dropna().astype(str))
                values.append(np.array([float(x) for x in re.findall(r"-?\d+\.\d+", text)]))
    return np.concatenate(values) if values else np.zeros(0)


def is_in_tables(number: str, values: np.ndarray) -> bool:
    """True when a table value rounds to ``number`` at its printed precision."""
    percent = number.endswith("%")
    text = number.rstrip("%")
    decimals = len(text.split(".")[1]) if "." in text else 0
    target = float(text)
    scaled = values * 100 if percent else values
    half = 0.5 * 10.0**-decimals + 1e-9
    return bool(np.any(np.abs(scaled - target) <= half) or np.any(np.abs(values - target) <= half))


def _parameters(nb: dict) -> list[float]:
    out = []
    for cell in nb["cells"]:
        if "parameters" in cell.get("metadata", {}).get("tags", []):
            for node in ast.walk(ast.parse("".join(cell["source"]))):
                if isinstance(node, ast.Constant) and isinstance(node.value, int | float):
                    out.append(float(node.value))
    return out


def _notebook_values(notebook: Path, nb: dict) -> np.ndarray:
    """Every value of a notebook's own tables, the extra tables, claims.csv and its parameters."""
    prefix = notebook.name[:2]
    extra = [p for pattern in EXTRA_TABLES.get(prefix, ()) for p in sorted(FIGURES.glob(pattern))]
    tables = (*sorted(FIGURES.glob(f"{prefix}_*.csv")), *extra, FIGURES / "claims.csv")
    return np.concatenate([_table_values(tables), np.array(_parameters(nb))])


def stray_numbers(notebook: Path) -> list[str]:
    """The numbers of a notebook's markdown that no table of that notebook holds."""
    nb = json.loads(notebook.read_text())
    texts = (
        (f"cell {i}", "".join(c["source"]))
        for i, c in enumerate(nb["cells"])
        if c["cell_type"] == "markdown"
    )
    return _stray(notebook, nb, texts)


def _stray(notebook: Path, nb: dict, texts) -> list[str]:
    """``"<notebook> <where>: <number>"`` for each number of ``(where, text)`` no table holds."""
    values = _notebook_values(notebook, nb)
    return [
        f"{notebook.name} {where}: {number}"
        for where, text in texts
        for number in numbers_in(text)
        if not is_in_tables(number, values)
    ]


#: Notebooks whose *rendered* prose — the Markdown that code cells display, tables excluded —
#: is checked as well: its numbers are formatted from the computed tables at run time, and
#: must be values of the tables committed with it (a sentence from a stale run fails).
RENDERED_CHECKED: tuple[str, ...] = CHECKED


def rendered_prose(cell: dict) -> str:
    """The Markdown a code cell displayed, without its table rows (lines starting with "|")."""
    parts = []
    for output in cell.get("outputs", []):
        text = output.get("data", {}).get("text/markdown")
        if text is None:
            continue
        text = "".join(text) if isinstance(text, list) else text
        parts += [line for line in text.splitlines() if not line.lstrip().startswith("|")]
    return "\n".join(parts)


def rendered_stray_numbers(notebook: Path) -> list[str]:
    """The numbers of a notebook's rendered prose that no table of that notebook holds."""
    nb = json.loads(notebook.read_text())
    texts = (
        (f"cell {i} (output)", rendered_prose(c))
        for i, c in enumerate(nb["cells"])
        if c["cell_type"] == "code"
    )
    return _stray(notebook, nb, texts)


def test_number_detection_skips_references_and_code():
    text = "§2.5.1, Table 3.11, Figs 2.16–2.19, Figs 4.5/4.6: 0.97 (82 %), 95 % intervals, `-p EPSILON 0.3`, v1.2"
    assert numbers_in(text) == ["0.97", "82%"]
    assert numbers_in("41.5% of 0.25") == ["41.5%", "0.25"]
    assert numbers_in("+4.3% [-0.6%, +9.9%]") == ["4.3%", "-0.6%", "9.9%"]
    assert is_in_tables("-0.6%", np.array([-0.006])) and not is_in_tables(
        "0.6%", np.array([-0.006])
    )
    values = np.array([0.9648, 0.8213])
    assert is_in_tables("0.96", values) and not is_in_tables("0.97", values)
    assert is_in_tables("82%", values) and is_in_tables("0.965", values)


def test_every_notebook_is_checked():
    assert set(CHECKED) == {p.name for p in (ROOT / "notebooks").glob("*.ipynb")}


@pytest.mark.parametrize("name", CHECKED)
def test_notebook_markdown_numbers_are_in_its_tables(name):
    stray = stray_numbers(ROOT / "notebooks" / name)
    assert not stray, "numbers typed in markdown that no table holds:\n" + "\n".join(stray)


@pytest.mark.parametrize("name", RENDERED_CHECKED)
def test_notebook_rendered_prose_numbers_are_in_its_tables(name):
    notebook = ROOT / "notebooks" / name
    assert any(rendered_prose(c) for c in json.loads(notebook.read_text())["cells"]), name
    stray = rendered_stray_numbers(notebook)
    assert not stray, "numbers in rendered prose that no table holds:\n" + "\n".join(stray)


#: "nan" as a word: a value over no trials printed instead of said.
_NAN = re.compile(r"\bnan\b", re.IGNORECASE)


def printed_nans(cell: dict) -> list[str]:
    """The lines of a code cell's displayed Markdown (tables included) and printed text that
    show a NaN as a result."""
    lines = []
    for output in cell.get("outputs", []):
        text = output.get("data", {}).get("text/markdown")
        if output.get("output_type") == "stream":
            text = output.get("text")
        if text is None:
            continue
        text = "".join(text) if isinstance(text, list) else text
        lines += [line for line in text.splitlines() if _NAN.search(line)]
    return lines


@pytest.mark.parametrize("name", CHECKED)
def test_no_result_is_printed_as_nan(name):
    """A metric over no trials is said in words (e.g. "none (n = 0)"), not printed as "nan"
    in a notebook's rendered Markdown or printed output (pandas' own NaN in a displayed
    DataFrame marks a missing cell and is not checked)."""
    nb = json.loads((ROOT / "notebooks" / name).read_text())
    found = [f"cell {i}: {line}" for i, c in enumerate(nb["cells"]) for line in printed_nans(c)]
    assert not found, "NaN printed as a result:\n" + "\n".join(found)


def test_printed_nans_finds_the_word_not_the_letters():
    assert printed_nans({"outputs": [{"data": {"text/markdown": "| a | nan [nan, nan] |"}}]})
    assert not printed_nans({"outputs": [{"output_type": "stream", "text": ["finance, nano"]}]})


def test_rendered_prose_skips_tables_and_catches_a_stale_number():
    cell = {
        "outputs": [
            {"data": {"text/markdown": "| a | b |\n|---|---|\n| 0.123 | 4 |"}},
            {"data": {"text/markdown": ["Success in ", "41.5% [30.0%, 50.0%] of the episodes."]}},
        ]
    }
    prose = rendered_prose(cell)
    assert "0.123" not in prose and numbers_in(prose) == ["41.5%", "30.0%", "50.0%"]
    values = np.array([0.415, 0.30])
    assert [n for n in numbers_in(prose) if not is_in_tables(n, values)] == ["50.0%"]


def test_readme_results_block_numbers_are_in_the_tables():
    text = (ROOT / "README.md").read_text()
    begin, end = "<!-- results:begin -->", "<!-- results:end -->"
    assert begin in text and end in text, "README: the results block markers are missing"
    block = text[text.index(begin) : text.index(end)]
    values = _table_values(tuple(sorted(FIGURES.glob("*.csv"))))
    stray = [n for n in numbers_in(block) if not is_in_tables(n, values)]
    assert not stray, "README results block: numbers no table holds: " + ", ".join(stray)


def test_a_rendered_number_no_table_holds_is_caught(tmp_path):
    nb = json.loads((ROOT / "notebooks" / RENDERED_CHECKED[0]).read_text())
    cell = {"cell_type": "code", "metadata": {}, "source": [], "execution_count": 1}
    cell["outputs"] = [{"output_type": "display_data", "data": {"text/markdown": ["0.123456"]}}]
    nb["cells"].append(cell)
    path = tmp_path / RENDERED_CHECKED[0]
    path.write_text(json.dumps(nb))
    assert rendered_stray_numbers(path) == [
        f"{path.name} cell {len(nb['cells']) - 1} (output): 0.123456"
    ]
