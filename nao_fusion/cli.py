"""The ``nao-fusion`` command line.

``nao-fusion data build NAME`` · ``nao-fusion data verify [NAME]`` · ``nao-fusion data list`` ·
``nao-fusion reproduce [--quick] [--only …] [--out DIR]`` · ``nao-fusion bench [--quick] [--save] [NAME ...]``
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from nao_fusion import config


def _data(args: argparse.Namespace) -> int:
    from nao_fusion.data import registry as datasets

    try:
        return _data_command(args, datasets)
    except (datasets.DatasetError, ValueError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 1


def _data_command(args: argparse.Namespace, datasets) -> int:
    if args.data_command == "list":
        print(datasets.list_datasets().to_string(index=False))
        return 0
    if args.data_command == "build":
        datasets.build(
            args.name, progress=True, jobs=args.jobs, force=args.force, record=args.record
        )
        return 0
    problems = datasets.verify(args.name)
    for problem in problems:
        print(problem, file=sys.stderr)
    if problems:
        print(f"verify: {len(problems)} problem(s) found; nothing was rebuilt.", file=sys.stderr)
        return 1
    print("verify: every file matches its manifest checksum.")
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    import papermill

    from nao_fusion import reproduce
    from nao_fusion.data import registry

    try:
        reproduce.reproduce(quick=args.quick, only=args.only, out=args.out)
    except (reproduce.ReproduceError, registry.DatasetError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    except papermill.PapermillExecutionError as error:
        # the executed copy, kept where it was written, shows the whole traceback
        print(
            f"error: cell [{error.exec_count}] raised {error.ename}: {error.evalue}",
            file=sys.stderr,
        )
        return 1
    return 0


def _bench(args: argparse.Namespace) -> int:
    import importlib.util

    path = config.REPO_ROOT / "benchmarks" / "run.py"
    spec = importlib.util.spec_from_file_location("benchmarks_run", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    flags = (["--quick"] if args.quick else []) + (["--save"] if args.save else [])
    return module.main(flags + list(args.names))


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="nao-fusion", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    data = sub.add_parser("data", help="build, verify and list datasets from data_manifests/")
    data_sub = data.add_subparsers(dest="data_command", required=True)
    build = data_sub.add_parser("build", help="build a dataset from its manifest")
    build.add_argument("name", help="manifest name, e.g. balls or balls_quick")
    build.add_argument(
        "--jobs", type=int, default=None, help="worker processes (default: all cores)"
    )
    build.add_argument(
        "--force",
        action="store_true",
        help="rebuild over files that do not verify (they are named)",
    )
    build.add_argument(
        "--record",
        action="store_true",
        default=None,
        help="write the fresh checksums into the manifest (after a deliberate generator change)",
    )
    verify = data_sub.add_parser("verify", help="check built files against manifest checksums")
    verify.add_argument("name", nargs="?", default=None, help="one dataset (default: all built)")
    data_sub.add_parser("list", help="list the manifests and whether each is built")
    data.set_defaults(func=_data)

    rep = sub.add_parser(
        "reproduce",
        help="build the datasets, execute every notebook in order, write figures/",
    )
    rep.add_argument(
        "--quick", action="store_true", help="small sample sizes (written to --out, never over git)"
    )
    rep.add_argument(
        "--out",
        type=Path,
        default=None,
        help="directory for the executed notebooks/ and figures/ (default: the repository "
        "for a full run, a fresh temporary directory for --quick)",
    )
    rep.add_argument(
        "--only",
        nargs="*",
        default=None,
        help="run only notebooks whose name contains one of these",
    )
    rep.set_defaults(func=_reproduce)

    bench = sub.add_parser("bench", help="run benchmarks/ and print ratios against peers")
    bench.add_argument("--quick", action="store_true")
    bench.add_argument(
        "--save", action="store_true", help="write benchmarks/results/ and README's block"
    )
    bench.add_argument("names", nargs="*")
    bench.set_defaults(func=_bench)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
