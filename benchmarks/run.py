"""Run every ``benchmarks/bench_*.py`` and print its table of ratios.

Each benchmark module defines ``main(quick: bool = False) -> pandas.DataFrame``; the frame
is printed as it is. Benchmarks are not tests: they measure, they never assert a time.
Usage: ``python benchmarks/run.py [--quick] [NAME ...]`` or ``nao-fusion bench``.
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
from pathlib import Path

import pandas as pd

HERE = Path(__file__).resolve().parent


def discover() -> dict[str, Path]:
    return {p.stem.removeprefix("bench_"): p for p in sorted(HERE.glob("bench_*.py"))}


def load(path: Path):
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help="benchmarks to run (default: all)")
    parser.add_argument("--quick", action="store_true", help="small sizes, for a smoke run")
    parser.add_argument(
        "--save",
        action="store_true",
        help="write benchmarks/results/NAME.csv and the README's benchmark block (full runs only)",
    )
    args = parser.parse_args(argv)
    if args.save and args.quick:
        parser.error("--save records full runs only")
    found = discover()
    unknown = sorted(set(args.names) - set(found))
    if unknown:
        parser.error(f"unknown benchmark(s) {unknown}; available: {sorted(found)}")
    pd.set_option("display.width", 160)
    pd.set_option("display.max_columns", 20)
    for name in args.names or found:
        print(f"\n=== {name} ===", flush=True)
        table = load(found[name]).main(quick=args.quick)
        print(table.to_string(index=False), flush=True)
        if args.save:
            out = HERE / "results" / f"{name}.csv"
            out.parent.mkdir(exist_ok=True)
            table.to_csv(out, index=False, float_format="%.6g", lineterminator="\n")
    if args.save:
        report = load(HERE / "report.py")
        if (HERE / "results" / "colour.csv").exists() and (
            HERE / "results" / "pipeline.csv"
        ).exists():
            print("README benchmark block", "rewritten" if report.update_readme() else "unchanged")
    return 0


if __name__ == "__main__":
    sys.exit(main())
