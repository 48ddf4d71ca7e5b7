"""README's benchmark block is rendered from the committed benchmark results, never typed."""

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _report():
    spec = importlib.util.spec_from_file_location("bench_report", ROOT / "benchmarks" / "report.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_readme_benchmark_block_is_rendered_from_the_results():
    report = _report()
    assert report.readme_block(ROOT / "README.md") == report.render(ROOT / "benchmarks" / "results")


def test_results_hold_every_path_and_peer():
    import pandas as pd

    colour = pd.read_csv(ROOT / "benchmarks" / "results" / "colour.csv")
    for method in _report().COLOUR_ROWS:
        assert set(colour.loc[colour["method"] == method, "rule_base"]) == {"hsv", "lab"}, method
    exact = colour[colour["method"].str.startswith("colour_map exact")]
    assert (exact["same_colour"] == 1.0).all() and (exact["max_abs_dy"] == 0.0).all()


def test_the_memory_benchmark_combines_with_every_rule():
    """Each rule of belief.RULES runs on the benchmark's sources (dogmatic in most rows: the
    cautious rules discount them first), so ``make bench`` never stops on one of them."""
    from nao_fusion.core.belief import RULES

    spec = importlib.util.spec_from_file_location(
        "bench_memory", ROOT / "benchmarks" / "bench_memory.py"
    )
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    for rule in RULES:
        row = bench._measure(rule, 200)
        assert row["rule"] == rule and row["n"] == 200 and row["result_width"] >= 1
