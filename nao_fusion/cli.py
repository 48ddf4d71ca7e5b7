"""The ``nao-fusion`` command line.

``nao-fusion data build NAME`` · ``nao-fusion data verify [NAME]`` · ``nao-fusion data list`` ·
``nao-fusion reproduce [--quick] [--only …] [--out DIR] [--jobs N]`` ·
``nao-fusion bench [--quick] [--save] [NAME ...]`` ·
``nao-fusion sweep [--quick] [--workers N | --scheduler ADDRESS] [--eps …] [--rules …] … --out DIR`` ·
``nao-fusion demo find-ball [--colour C | --speech WAV [--speech WAV …]] [--seed N] [--quick] --out DIR``
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from nao_fusion import config


def _data(args: argparse.Namespace) -> int:
    from nao_fusion.data import engine
    from nao_fusion.data import registry as datasets

    try:
        return _data_command(args, datasets)
    except (datasets.DatasetError, engine.EngineError, ValueError, TypeError, OSError) as error:
        # a bad manifest, a refused build, a busy lock, an unreadable file, a cluster that
        # cannot be reached: a message, never a traceback
        print(f"error: {error}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(
            "interrupted: the workers were stopped and the unfinished build removed; "
            "nothing was installed or recorded.",
            file=sys.stderr,
        )
        return 130


def _data_command(args: argparse.Namespace, datasets) -> int:
    if args.data_command == "list":
        table = datasets.list_datasets()
        print(table.drop(columns="problem").to_string(index=False))
        broken = table[table["problem"] != ""]
        for problem in broken["problem"]:
            print(f"error: {problem}", file=sys.stderr)
        return 1 if len(broken) else 0
    if args.data_command == "build":
        if args.jobs is not None and args.scheduler is not None:
            raise ValueError("--jobs, --scheduler: give one or the other")
        datasets.build(
            args.name,
            progress=True,
            jobs=args.jobs,
            force=args.force,
            record=args.record,
            wait=args.wait,
            scheduler=args.scheduler,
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
        reproduce.reproduce(quick=args.quick, only=args.only, out=args.out, jobs=args.jobs)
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


#: The grid axes ``nao-fusion sweep`` can set: SweepGrid fields, each the dest of its option.
SWEEP_AXES = ("eps", "spaces", "rules", "camera_sets", "rule_bases", "conditions", "n_boot")


def sweep_grid(args: argparse.Namespace):
    """The grid of ``nao-fusion sweep``: the quick or the full grid, with every axis given on
    the command line in place of its own (:class:`nao_fusion.studies.sweep.SweepGrid` checks
    the result)."""
    import dataclasses

    from nao_fusion.studies import sweep as study

    base = study.quick_grid() if args.quick else study.full_grid()
    given = {axis: getattr(args, axis) for axis in SWEEP_AXES}
    return dataclasses.replace(base, **{k: v for k, v in given.items() if v is not None})


def _sweep(args: argparse.Namespace) -> int:
    from nao_fusion import sweep
    from nao_fusion.data import engine, registry

    try:
        done = sweep.run_sweep(
            args.out,
            quick=args.quick,
            workers=args.workers,
            scheduler=args.scheduler,
            grid=sweep_grid(args),
        )
    except (sweep.SweepError, engine.EngineError, registry.DatasetError, ValueError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    where = config.display_path(done.parquet.parent)
    print(
        f"sweep: {done.n_configurations} configurations ({done.n_tasks} tasks) in "
        f"{done.seconds:.1f} s; wrote {where}/: {done.parquet.name}, {done.summary.name}, "
        + ", ".join(p.name for p in done.figures)
    )
    _print_sweep_summary(done.summary)
    return 0


#: A sweep summary of at most this many rows is printed after the run (else only its path).
SUMMARY_ROWS_PRINTED = 40


def _print_sweep_summary(path: Path) -> None:
    """The ε chosen on the calibration split per rule base, space, set and rule, with its test
    rate and interval, from ``sweep_summary.csv``; only the file's name when it is long."""
    import numpy as np
    import pandas as pd

    from nao_fusion.evaluation.tables import interval_text

    summary = pd.read_csv(path)
    if len(summary) > SUMMARY_ROWS_PRINTED:
        print(f"sweep: {len(summary)} chosen settings in {path.name}")
        return
    numbers = summary[["test_rate", "test_ci_low", "test_ci_high"]].to_numpy(dtype=float)
    rows = summary[["rule_base", "space", "cameras", "rule", "eps"]].assign(
        test_rate=[  # a rate over no test trial is said in words, not printed as "nan"
            interval_text(*values, 3) if np.isfinite(values).all() else "none (no test trial)"
            for values in numbers
        ]
    )
    print("ε chosen on the calibration split, and its test recognition rate [95 % interval]:")
    print(rows.rename(columns={"eps": "ε"}).to_string(index=False))


def _bench(args: argparse.Namespace) -> int:
    import importlib.util

    path = config.REPO_ROOT / "benchmarks" / "run.py"
    spec = importlib.util.spec_from_file_location("benchmarks_run", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    flags = (["--quick"] if args.quick else []) + (["--save"] if args.save else [])
    return module.main(flags + list(args.names))


def _positive_int(text: str) -> int:
    """argparse type: a whole number ≥ 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number ≥ 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number ≥ 1, got {value}")
    return value


def _names(text: str) -> tuple[str, ...]:
    """argparse type: comma-separated names, e.g. ``dempster,yager``."""
    names = tuple(t.strip() for t in text.split(","))
    if not all(names):
        raise argparse.ArgumentTypeError(f"expected names separated by commas, got {text!r}")
    return names


def _camera_sets(text: str) -> tuple[tuple[str, ...], ...]:
    """argparse type: comma-separated camera sets, cameras joined by ``+``, e.g.
    ``nao+ip,nao+ip+webcam``."""
    sets = tuple(tuple(c.strip() for c in part.split("+")) for part in _names(text))
    if not all(all(s) for s in sets):
        raise argparse.ArgumentTypeError(
            f"expected camera sets such as nao+ip,nao+ip+webcam, got {text!r}"
        )
    return sets


#: The most thresholds one --eps range may give (a typo such as 0:0.5:0.0001 fails at once).
MAX_EPS_VALUES = 101


def _eps_values(text: str) -> tuple[float, ...]:
    """argparse type: thresholds ε as ``0.1,0.25,0.4`` or as a range ``START:STOP:STEP``
    (STOP included when the steps reach it), each rounded to 6 decimals."""
    import numpy as np

    try:
        if ":" in text:
            start, stop, step = (float(v) for v in text.split(":"))
            if not (np.isfinite([start, stop, step]).all() and step > 0 and stop >= start):
                raise ValueError
            n = int(np.floor((stop - start) / step + 1e-9)) + 1
            if n > MAX_EPS_VALUES:
                raise argparse.ArgumentTypeError(
                    f"expected at most {MAX_EPS_VALUES} thresholds, {text!r} gives {n}"
                )
            values = start + step * np.arange(n)
        else:
            values = np.array([float(v) for v in text.split(",")])
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected thresholds such as 0.1,0.25 or a range START:STOP:STEP, got {text!r}"
        ) from None
    if not np.all(np.isfinite(values)):
        raise argparse.ArgumentTypeError(f"expected finite thresholds, got {text!r}")
    return tuple(float(v) for v in np.round(values, 6))


def _count(text: str) -> int:
    """argparse type: a whole number ≥ 0."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a whole number ≥ 0, got {text!r}")
    return value


def _processes(text: str) -> int:
    """argparse type: a number of worker processes, ≥ 1 (leaving the option out: one per
    core)."""
    try:
        return _positive_int(text)
    except argparse.ArgumentTypeError as error:
        raise argparse.ArgumentTypeError(
            f"{error} (leave the option out for one process per core)"
        ) from None


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seconds ≥ 0, got {text!r}") from None
    if not value >= 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"expected finite seconds ≥ 0, got {text!r}")
    return value


def _demo(args: argparse.Namespace) -> int:
    from nao_fusion.speech import audio, synthesis

    try:
        return _find_ball(args)
    except (ValueError, TypeError, audio.WavError, synthesis.SynthesisUnavailableError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 1


def _find_ball(args: argparse.Namespace) -> int:
    """Thesis Appendix B as one command: hear, search, fuse, decide, answer (docs/design.md §4.36)."""
    import json

    from nao_fusion.core import colours
    from nao_fusion.plotting import find_ball as plot
    from nao_fusion.speech import audio, synthesis
    from nao_fusion.studies import find_ball as fb

    if args.seed < 0:
        raise ValueError(f"--seed: expected a non-negative integer, got {args.seed}")
    if args.colour is not None:
        colours.colour_index(args.colour)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    recognised = None
    attempts = None
    requested = args.colour
    if args.speech:
        heard, attempts = fb.listen(args.speech)
        recognised = heard.as_dict()
        for attempt in attempts[:-1]:  # the robot asked again after each of these
            _write_answer(
                out, attempt["reply"], synthesis, audio, f"ask_again_{attempt['attempt']}"
            )
        if not heard.accepted:
            text = fb.GIVE_UP
            record = {
                "seed": args.seed,
                "requested": None,
                "recognised": recognised,
                "attempts": attempts,
                "found": False,
                "views": 0,
                "position_m": None,
                "answer": text,
            }
            wav = _write_answer(out, text, synthesis, audio)
            record["answer_wav"] = None if wav is None else wav.name
            plot.save_gif([_message_frame(a) for a in attempts], out / "episode.gif")
            (out / "episode.json").write_text(json.dumps(record, indent=2) + "\n")
            print(text)
            return 0
        requested = heard.colour
    setup = fb.episode_setup(args.seed, requested)
    method = fb.Method(("nao", "ip"), "dempster")
    pattern = fb.quick_search_pattern() if args.quick else None
    result = fb.run_episode(setup, method_list=(method,), pattern=pattern, keep_images=True)
    trace = result.traces[method.label]
    answer = None
    if trace.found:
        answer = fb.centre_on(setup, trace.positions[trace.stop_view][trace.chosen])
        text = fb.answer_text(setup.requested, answer["position_m"])
    else:
        text = fb.answer_text(setup.requested)
    wav = _write_answer(out, text, synthesis, audio)
    frames = plot.episode_frames(
        result, method.label, answer=None if answer is None else {**answer, "text": text}
    )
    plot.save_gif(frames, out / "episode.gif")
    record = fb.episode_record(
        result, method.label, answer=answer, text=text, recognised=recognised, attempts=attempts
    )
    record["answer_wav"] = None if wav is None else wav.name
    (out / "episode.json").write_text(json.dumps(record, indent=2) + "\n")
    print(text)
    return 0


def _write_answer(out: Path, text: str, synthesis, audio, name: str = "answer"):
    """Speak ``text`` into ``out/<name>.wav``; None (with a warning) without espeak-ng."""
    if not synthesis.espeak_available():
        print(f"warning: espeak-ng is not installed; {name}.wav not written", file=sys.stderr)
        return None
    rate, samples = synthesis.synthesise(text)
    return audio.write_wav(out / f"{name}.wav", rate, samples)


def _message_frame(attempt: dict):
    """One GIF frame of a spoken attempt: what was heard, and what the robot replied."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig = plt.figure(figsize=(6.0, 2.0), dpi=80)
    heard_text = attempt["text"] or "nothing"
    fig.text(
        0.5,
        0.62,
        f"attempt {attempt['attempt']}: heard {heard_text} "
        f"(confidence {attempt['confidence']:.2f})",
        ha="center",
    )
    fig.text(0.5, 0.32, attempt["reply"] or "", ha="center")
    fig.canvas.draw()
    frame = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
    plt.close(fig)
    return frame


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="nao-fusion", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    data = sub.add_parser("data", help="build, verify and list datasets from data_manifests/")
    data_sub = data.add_subparsers(dest="data_command", required=True)
    build = data_sub.add_parser("build", help="build a dataset from its manifest")
    build.add_argument("name", help="manifest name, e.g. balls or balls_quick")
    build.add_argument(
        "--jobs",
        type=_processes,
        default=None,
        help="worker processes of the local Dask cluster (default: all cores; 1: in this process)",
    )
    build.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="render on an existing Dask cluster (tcp://HOST:PORT) instead of a local one",
    )
    build.add_argument(
        "--wait",
        type=_seconds,
        default=None,
        metavar="SECONDS",
        help="while another build of the same dataset runs, wait at most this long, then "
        "give up (0: refuse at once; default: wait until it has finished)",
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
    rep.add_argument(
        "--jobs",
        type=_positive_int,
        default=1,
        help="notebooks executed side by side, the longest first (default 1: one after the "
        "other, in order); the outputs are the same",
    )
    rep.set_defaults(func=_reproduce)

    sw = sub.add_parser(
        "sweep",
        help="fused rates over ε × space × rule × camera set × rule base × condition, on Dask",
    )
    sw.add_argument("--quick", action="store_true", help="the quick grid on balls_quick")
    where = sw.add_mutually_exclusive_group()
    where.add_argument(
        "--workers",
        type=_processes,
        default=None,
        help="processes of the local Dask cluster (default: one per core; 1: in this process)",
    )
    where.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run on an existing Dask cluster at this address (tcp://HOST:PORT)",
    )
    sw.add_argument(
        "--out",
        type=Path,
        required=True,
        help="directory for sweep.parquet, sweep_summary.csv and sweep_heatmap.png/.svg",
    )
    axes = sw.add_argument_group(
        "grid", "each axis given replaces that axis of the full (or --quick) grid"
    )
    axes.add_argument(
        "--eps", type=_eps_values, help="thresholds: 0.1,0.25,0.4 or START:STOP:STEP (0:0.5:0.05)"
    )
    axes.add_argument("--spaces", type=_names, help="colour spaces: hsv,lab")
    axes.add_argument("--rules", type=_names, help="combination rules, e.g. dempster,yager,pcr6")
    axes.add_argument(
        "--camera-sets", type=_camera_sets, help="fused sets, e.g. nao+ip,nao+ip+webcam"
    )
    axes.add_argument("--rule-bases", type=_names, help="rule bases, e.g. shipped,balls")
    axes.add_argument("--conditions", type=_names, help="all and/or lighting, distance_m")
    axes.add_argument("--n-boot", type=_count, help="bootstrap resamples of every interval")
    sw.set_defaults(func=_sweep)

    bench = sub.add_parser("bench", help="run benchmarks/ and print ratios against peers")
    bench.add_argument("--quick", action="store_true")
    bench.add_argument(
        "--save", action="store_true", help="write benchmarks/results/ and README's block"
    )
    bench.add_argument("names", nargs="*")
    bench.set_defaults(func=_bench)

    demo = sub.add_parser("demo", help="run a demonstration")
    demo_sub = demo.add_subparsers(dest="demo_command", required=True)
    find = demo_sub.add_parser(
        "find-ball",
        help="thesis Appendix B: hear a command, search the room, fuse, answer",
    )
    source = find.add_mutually_exclusive_group()
    source.add_argument("--colour", default=None, help="the colour asked for (one of the nine)")
    source.add_argument(
        "--speech",
        type=Path,
        action="append",
        default=None,
        metavar="WAV",
        help="a WAV file of the spoken command; repeat for successive attempts (the robot "
        "asks again while the command is below the confidence threshold)",
    )
    find.add_argument("--seed", type=int, default=0, help="the room (default 0)")
    find.add_argument("--quick", action="store_true", help="the far row of the search only")
    find.add_argument("--out", type=Path, required=True, help="directory for the outputs")
    find.set_defaults(func=_demo)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
