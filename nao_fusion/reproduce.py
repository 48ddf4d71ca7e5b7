"""``nao-fusion reproduce``: build the datasets, execute the notebooks, leave no trace.

A full run executes every notebook of ``notebooks/`` in place, in order (or ``--jobs N`` side by
side, the longest first; the overview last, alone either way), and writes the figures and tables
into ``figures/``; run on a clean clone it must leave ``git status`` clean. Hence:

* the datasets the chosen notebooks load are built (or verified as already built) first, in
  the terminal, with a progress bar and an estimate of the time left;
* kernels run with ``TQDM_DISABLE=1`` (no progress bar in committed outputs), with CurveZMQ
  transport encryption (no "running over TCP without encryption" warning on the terminal);
* after execution the run metadata — papermill's times, durations, environment, input and
  output paths, and every cell's ``execution`` timestamps — is removed
  (:func:`strip_run_metadata`), widget models get ids in order of appearance instead of
  random UUIDs, and prints split by the kernel's timing are joined; what remains (outputs,
  execution counts, papermill's status and version) is the same run after run;
* the package itself keeps native noise out of the outputs: pybullet's banners
  (:mod:`nao_fusion.sim.scenes`), Open3D's WebVisualizer announcement
  (:mod:`nao_fusion.vision.pointcloud`), and messages print repository-relative paths
  (:func:`nao_fusion.config.display_path`);
* ``--quick`` never writes over committed files: its notebooks and figures go to ``--out``
  (default: a fresh temporary directory, printed at the end).

See ``docs/design.md`` for how this fits the package's layers.
"""

from __future__ import annotations

import ast
import contextlib
import logging
import os
import sys
import tempfile
import time
import tomllib
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

from nao_fusion import config

log = logging.getLogger(__name__)

__all__ = [
    "KERNELSPEC",
    "KERNEL_NAME",
    "ReproduceError",
    "check_kernel",
    "datasets_needed",
    "execute_notebook",
    "notebook_paths",
    "reproduce",
    "select_notebooks",
    "start_order",
    "strip_run_metadata",
]

#: Keys of the notebook's ``metadata.papermill`` that change from run to run (or name this
#: machine's paths); the others (``parameters``, ``default_parameters``, ``exception``,
#: ``version``) are kept.
RUN_METADATA_NOTEBOOK = (
    "start_time",
    "end_time",
    "duration",
    "environment_variables",
    "input_path",
    "output_path",
)
#: Keys of a cell's ``metadata.papermill`` that change from run to run (``status`` and
#: ``exception`` are kept).
RUN_METADATA_CELL = ("start_time", "end_time", "duration")


class ReproduceError(RuntimeError):
    """The reproduction cannot run as asked (the message says why)."""


#: The Jupyter kernel every notebook declares and runs on: the project's ``.venv`` Python,
#: registered inside the venv by ``make venv`` (``ipykernel install --sys-prefix``).
KERNEL_NAME = "nao-fusion"

#: ``metadata.kernelspec`` of every notebook, committed and executed alike, so that opening a
#: notebook in JupyterLab and saving it unchanged leaves it byte-identical.
KERNELSPEC = {"display_name": "Python 3 (nao-fusion)", "language": "python", "name": KERNEL_NAME}


def check_kernel(name: str = KERNEL_NAME) -> None:
    """Raise :class:`ReproduceError` unless the Jupyter kernel ``name`` is registered.

    Papermill would otherwise fail on the first notebook with a bare ``NoSuchKernel``.
    """
    from jupyter_client.kernelspec import KernelSpecManager, NoSuchKernel

    try:
        KernelSpecManager().get_kernel_spec(name)
    except NoSuchKernel:
        raise ReproduceError(
            f"the Jupyter kernel {name!r} the notebooks declare is not registered; "
            "`make venv` registers it in .venv (python -m ipykernel install --sys-prefix "
            f'--name {name} --display-name "{KERNELSPEC["display_name"]}")'
        ) from None


def notebook_paths() -> list[Path]:
    """The notebooks of ``notebooks/``, in the order ``make reproduce`` runs them."""
    return sorted((config.REPO_ROOT / "notebooks").glob("[0-9][0-9]_*.ipynb"))


def select_notebooks(only: Sequence[str] | None) -> list[Path]:
    """The notebooks whose file name contains one of ``only`` (all of them when None).

    Raises
    ------
    ReproduceError
        If ``only`` is given and is empty, holds an empty or non-string key, or a key that
        matches no notebook — a typo must not pass for a run, not even beside a key that
        does match (``--only 01 0x`` would otherwise run 01 and exit 0).
    """
    paths = notebook_paths()
    if only is None:
        return paths
    if isinstance(only, str):
        only = [only]
    only = list(only)
    names = ", ".join(p.name for p in paths)
    bad = [key for key in only if not isinstance(key, str) or not key.strip()]
    if not only or bad:
        raise ReproduceError(
            f"--only: expected one or more non-empty parts of notebook names, got {only} "
            f"(notebooks: {names})"
        )
    unmatched = [key for key in only if not any(key in p.name for p in paths)]
    if unmatched:
        raise ReproduceError(f"--only: {unmatched} matches no notebook (notebooks: {names})")
    return [p for p in paths if any(key in p.name for key in only)]


def _code_cells(path: Path) -> Iterator[str]:
    """The code of every code cell of a notebook, as plain Python (magics translated)."""
    import nbformat
    from IPython.core.inputtransformer2 import TransformerManager

    transformer = TransformerManager()
    for cell in nbformat.read(path, as_version=4).cells:
        if cell.cell_type == "code":
            yield transformer.transform_cell(cell.source)


def datasets_needed(paths: Sequence[Path], quick: bool) -> list[str]:
    """The built datasets that the notebooks ``paths`` load, in quick or in full mode.

    A notebook names the datasets it loads as string literals (e.g. ``DATASET =
    "balls_quick" if QUICK else "balls"``); every literal that is the name of a manifest of
    ``data_manifests/`` counts. Quick mode keeps the ``*_quick`` names, full mode the others;
    datasets derived in memory (``xkcd_names``) are never built.

    Returns
    -------
    list of str
        Manifest names, sorted.
    """
    from nao_fusion.data import registry

    manifests = {p.stem for p in config.MANIFEST_DIR.glob("*.toml")} - set(registry.EXTERNAL)
    found: set[str] = set()
    for path in paths:
        for code in _code_cells(Path(path)):
            for node in ast.walk(ast.parse(code, filename=str(path))):
                if isinstance(node, ast.Constant) and node.value in manifests:
                    found.add(node.value)
    return sorted(name for name in found if name.endswith("_quick") == quick)


WIDGET_STATE = "application/vnd.jupyter.widget-state+json"
WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"
_MODEL_REFERENCE = "IPY_MODEL_"


def _widget_references(value) -> Iterator[str]:
    """Model ids that a widget's state refers to, in a deterministic order."""
    if isinstance(value, str) and value.startswith(_MODEL_REFERENCE):
        yield value.removeprefix(_MODEL_REFERENCE)
    elif isinstance(value, list):
        for item in value:
            yield from _widget_references(item)
    elif isinstance(value, dict):
        for key in sorted(value):
            if key == "model_id" and isinstance(value[key], str):
                yield value[key]
            else:
                yield from _widget_references(value[key])


def _renamed(value, names: dict[str, str]):
    if isinstance(value, str):
        if value.startswith(_MODEL_REFERENCE):
            old = value.removeprefix(_MODEL_REFERENCE)
            return _MODEL_REFERENCE + names.get(old, old)
        return value
    if isinstance(value, list):
        return [_renamed(item, names) for item in value]
    if isinstance(value, dict):
        return {
            key: names.get(item, item)
            if key == "model_id" and isinstance(item, str)
            else _renamed(item, names)
            for key, item in value.items()
        }
    return value


def _canonical_widgets(nb) -> None:
    """Give the widgets shown in the outputs ids in order of appearance; drop the others.

    ipywidgets names every model by a random UUID, so the same notebook executed twice differs
    in every id. The models reachable from a displayed widget view keep their state under ids
    numbered in the order they are met (outputs in cell order, then references depth first);
    models no output shows (e.g. the state of an earlier run's progress bars) are dropped.
    """
    state = nb.metadata.get("widgets", {}).get(WIDGET_STATE, {}).get("state", {})
    views = [
        output["data"][WIDGET_VIEW]
        for cell in nb.cells
        for output in cell.get("outputs", [])
        if WIDGET_VIEW in output.get("data", {})
    ]
    names: dict[str, str] = {}
    pending = [view["model_id"] for view in reversed(views)]
    while pending:
        model = pending.pop()
        if model in names or model not in state:
            continue
        names[model] = f"{len(names):032x}"
        pending.extend(reversed(list(_widget_references(state[model]))))
    for view in views:
        view["model_id"] = names.get(view["model_id"], view["model_id"])
    if not names:
        nb.metadata.pop("widgets", None)
        return
    nb.metadata.widgets[WIDGET_STATE]["state"] = {
        names[model]: _renamed(value, names) for model, value in state.items() if model in names
    }


def _join_consecutive_streams(cell) -> None:
    """Join, in place, each run of consecutive stream outputs of one name into one output.

    How a kernel's prints reach the notebook in messages depends on timing: under load a
    flush falls between two lines of one print block, and the same output is saved as two
    outputs instead of one (seen when notebooks ran side by side). A frontend shows both the
    same; joined, they are saved the same. Outputs of another kind between two prints keep
    them apart, so the order of what a cell shows never changes.
    """
    outputs = cell.get("outputs")
    if not outputs:
        return
    joined = [outputs[0]]
    for output in outputs[1:]:
        last = joined[-1]
        same_stream = (
            output.get("output_type") == "stream"
            and last.get("output_type") == "stream"
            and output.get("name") == last.get("name")
        )
        if same_stream:
            last["text"] += output["text"]
        else:
            joined.append(output)
    cell["outputs"] = joined


def strip_run_metadata(nb):
    """Remove, in place, the metadata that changes from one execution to the next.

    Parameters
    ----------
    nb : nbformat.NotebookNode
        An executed notebook (papermill or nbclient).

    Returns
    -------
    nbformat.NotebookNode
        ``nb`` itself, without papermill's start and end times, durations, environment and
        input/output paths, and without any cell's ``execution`` timestamps; widget models
        renamed in order of appearance (:func:`_canonical_widgets`); consecutive prints to
        one stream joined into one output (:func:`_join_consecutive_streams`). Stripping twice
        changes nothing more.
    """
    _canonical_widgets(nb)
    papermill = nb.metadata.get("papermill")
    if papermill is not None:
        for key in RUN_METADATA_NOTEBOOK:
            papermill.pop(key, None)
    for cell in nb.cells:
        _join_consecutive_streams(cell)
        cell.metadata.pop("execution", None)
        papermill = cell.metadata.get("papermill")
        if papermill is not None:
            for key in RUN_METADATA_CELL:
                papermill.pop(key, None)
    return nb


class _NoDashComm(logging.Filter):
    """Drop nbclient's "No handler found for comm target 'dash'" warning.

    Open3D imports Plotly Dash, whose Jupyter integration opens a comm to the notebook
    frontend as soon as it is imported; an unattended execution has no frontend to answer it
    (and nothing here uses Dash), so the warning says nothing about the run.
    """

    def filter(self, record: logging.LogRecord) -> bool:
        return "No handler found for comm target 'dash'" not in record.getMessage()


@contextlib.contextmanager
def _environment(values: dict[str, str | None]) -> Iterator[None]:
    """Set (or, for None, unset) environment variables for the block; restore them after."""
    saved = {name: os.environ.get(name) for name in values}
    try:
        for name, value in values.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value
        yield
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


#: Longest a single cell may run (s): the slowest full-run cell takes about two minutes; a
#: kernel that hangs (seen once on an interactive-widget cell under load) fails the run
#: instead of stalling it.
CELL_TIMEOUT_S = 900
#: What nbclient raises when a kernel exits before its first reply, the port race of Jupyter's
#: kernel start (docs/design.md §4.55), and how many times such a kernel is started again.
KERNEL_DIED_AT_START = "Kernel died before replying to kernel_info"
KERNEL_START_RETRIES = 2


#: Slowest cells named after each notebook's time (:func:`slowest_cells`).
SLOWEST_SHOWN = 3


def slowest_cells(nb, n: int = SLOWEST_SHOWN) -> list[tuple[int, float]]:
    """``(cell index, seconds)`` of the ``n`` slowest cells of a notebook papermill has just
    executed (its cells' ``metadata.papermill.duration``, before :func:`strip_run_metadata`),
    slowest first; cells under a second are left out."""
    times = [
        (i, float(cell.metadata.get("papermill", {}).get("duration") or 0.0))
        for i, cell in enumerate(nb.cells)
    ]
    times = [t for t in times if t[1] >= 1.0]
    return sorted(times, key=lambda t: (-t[1], t[0]))[:n]


def _timing_text(seconds: float, slowest: Sequence[tuple[int, float]]) -> str:
    """A notebook's time, and where it went: ``" 868.0 s (slowest cells: 21 212 s, …)"``."""
    text = f"{seconds:6.1f} s"
    if slowest:
        text += " (slowest cells: " + ", ".join(f"{i} {t:.0f} s" for i, t in slowest) + ")"
    return text


def execute_notebook(
    path: Path, output: Path, *, progress: bool = False
) -> list[tuple[int, float]]:
    """Execute the notebook ``path`` with papermill into ``output``, without run metadata.

    The kernel starts in ``path``'s folder and inherits this process's environment. The
    output is stripped (:func:`strip_run_metadata`) whether execution succeeds or fails, so a
    failed notebook can be read at ``output``. ``progress``: a bar over the cells on stderr,
    named after the notebook and cleared when it ends (the outputs are the same either way).

    A kernel that dies before it replies (:data:`KERNEL_DIED_AT_START`: it lost the race for
    its ports to another process, docs/design.md §4.55) is started again, at most
    :data:`KERNEL_START_RETRIES` times; no cell has run then, so nothing runs twice.

    Returns
    -------
    list of (int, float)
        Its slowest cells (:func:`slowest_cells`), for the report of a run.

    Raises
    ------
    papermill.PapermillExecutionError
        A cell raised; ``output`` holds the notebook up to and including that cell.
    RuntimeError
        The kernel died at start every time.
    """
    import nbformat
    import papermill
    from traitlets.config import Config

    # CurveZMQ between papermill and the kernel: ipykernel then has no reason to warn that
    # it is "running over TCP without encryption" (the kernelspec declares curve support).
    kernel_config = Config({"KernelManager": {"transport_encryption": "auto"}})
    output = Path(output)
    papermill_log = logging.getLogger("papermill")  # nbclient logs through papermill's logger
    no_dash = _NoDashComm()
    papermill_log.addFilter(no_dash)
    slowest: list[tuple[int, float]] = []
    try:
        for attempt in range(KERNEL_START_RETRIES + 1):
            try:
                papermill.execute_notebook(
                    str(path),
                    str(output),
                    cwd=str(Path(path).parent),
                    # disable=False: the kernels' TQDM_DISABLE is in this process's environment
                    progress_bar=(
                        {"desc": Path(path).name, "leave": False, "disable": False}
                        if progress
                        else False
                    ),
                    kernel_name=KERNEL_NAME,
                    config=kernel_config,
                    execution_timeout=CELL_TIMEOUT_S,
                )
                break
            except RuntimeError as error:
                if KERNEL_DIED_AT_START not in str(error) or attempt == KERNEL_START_RETRIES:
                    raise
    finally:
        papermill_log.removeFilter(no_dash)
        if output.exists():
            nb = nbformat.read(output, as_version=4)
            slowest = slowest_cells(nb)
            nb = strip_run_metadata(nb)
            nb.metadata["kernelspec"] = dict(KERNELSPEC)  # as committed, whatever the kernel said
            # no parameter is injected (quick mode comes through the environment); papermill
            # would otherwise keep whatever an earlier, parameterised run recorded
            nb.metadata.setdefault("papermill", {})["parameters"] = {}
            nbformat.write(nb, output)
    return slowest


@dataclass(frozen=True)
class _Outputs:
    """Where a reproduction writes: executed notebooks and figures/tables."""

    notebooks: Path
    figures: Path


def _outputs(out: Path | None, quick: bool) -> _Outputs:
    if out is None and not quick:
        return _Outputs(config.REPO_ROOT / "notebooks", config.REPO_ROOT / "figures")
    if out is None:
        out = Path(tempfile.mkdtemp(prefix="nao-fusion-quick-"))
    out = Path(out).resolve()
    if out.exists() and not out.is_dir():
        raise ReproduceError(f"--out: {out} exists and is not a directory")
    outputs = _Outputs(out / "notebooks", out / "figures")
    outputs.notebooks.mkdir(parents=True, exist_ok=True)
    outputs.figures.mkdir(parents=True, exist_ok=True)
    return outputs


#: Caption and thesis correspondence of every figure, short captions of the main tables.
CAPTIONS = Path(__file__).with_name("figure_captions.toml")

_GALLERY_HEAD = [
    "# Reproduction outputs",
    "",
    "Written by `make reproduce` (`nao-fusion reproduce`); do not edit by hand. Figures are",
    "named after the notebook that draws them (`NN_…`), tables after the thesis table they",
    "stand for (`table_2_5_hsv.csv` …). The thesis's own numbers are not available: every",
    "value here was measured by this repository on simulated scenes and real colour-naming",
    "data. `claims.csv` says, claim by claim, whether the thesis's claims hold on our data.",
    'Captions come from `nao_fusion/figure_captions.toml`; "Fig. 2.17 analogue" means the',
    "figure plays the part of the thesis figure of that caption",
    "([docs/thesis.md](../docs/thesis.md)), not that it copies it: the thesis's figures are not",
    "available.",
    "",
]


def load_captions(path: Path = CAPTIONS) -> dict[str, dict]:
    """``{"figures": {stem: {"caption", "thesis"}}, "tables": {file name: caption}}``."""
    with Path(path).open("rb") as f:
        data = tomllib.load(f)
    return {"figures": data.get("figures", {}), "tables": data.get("tables", {})}


def caption_coverage(figures: Path, captions: dict | None = None) -> tuple[list[str], list[str]]:
    """(figure stems of ``figures/*.png`` without a caption, captions without a figure), sorted."""
    captions = load_captions() if captions is None else captions
    stems = {p.stem for p in Path(figures).glob("*.png")}
    known = set(captions["figures"])
    return sorted(stems - known), sorted(known - stems)


def _group(name: str) -> str:
    return name[:2] if name[:2].isdigit() and name[2:3] == "_" else "other"


def write_gallery(figures: Path, captions: dict | None = None) -> Path:
    """Write ``figures/README.md``: every figure (PNG, with its SVG) with its caption and the
    thesis figure it stands for, and every table with its row count, both by notebook.

    A figure without a caption is still listed (a reproduction never fails on a caption; the
    test of the captions file does); the output is sorted, hence byte-deterministic.
    """
    figures = Path(figures)
    captions = load_captions() if captions is None else captions
    figure_captions, table_captions = captions["figures"], captions["tables"]
    lines = list(_GALLERY_HEAD)
    groups: dict[str, list[Path]] = {}
    for p in sorted(figures.glob("*.png")):
        groups.setdefault(_group(p.name), []).append(p)
    for key in sorted(groups):
        lines += [f"## Notebook {key}" if key != "other" else "## Other figures", ""]
        for p in groups[key]:
            svg = p.with_suffix(".svg")
            extra = f" ([SVG]({svg.name}))" if svg.exists() else ""
            lines += [f"### {p.stem}{extra}", ""]
            entry = figure_captions.get(p.stem)
            if entry is None:
                log.warning("gallery: figure %s has no caption in %s", p.stem, CAPTIONS.name)
                lines += ["*No caption yet (add one to `nao_fusion/figure_captions.toml`).*", ""]
            else:
                caption = " ".join(str(entry.get("caption", "")).split())
                thesis = " ".join(str(entry.get("thesis", "")).split())
                lines += [f"**Thesis:** {thesis}." if thesis else "", "", caption, ""]
            lines += [f"![{p.stem}]({p.name})", ""]
    tables: dict[str, list[Path]] = {}
    for t in sorted(figures.glob("*.csv")):
        tables.setdefault(_group(t.name), []).append(t)
    if tables:
        lines += ["## Tables", ""]
        for key in sorted(tables):
            lines += [f"### Notebook {key}" if key != "other" else "### Summary and thesis tables"]
            lines.append("")
            for t in tables[key]:
                with t.open(encoding="utf-8") as f:
                    n_rows = sum(1 for _ in f) - 1
                text = f"- [{t.name}]({t.name}) — {n_rows} rows"
                caption = table_captions.get(t.name)
                if caption:
                    text += f" — {' '.join(str(caption).split())}"
                lines.append(text)
            lines.append("")
    lines = [line for i, line in enumerate(lines) if line or (i and lines[i - 1])]
    out = figures / "README.md"
    out.write_text("\n".join(lines), encoding="utf-8", newline="\n")
    return out


#: Notebooks whose name starts with this render the merged claims, so they run last.
OVERVIEW_PREFIX = "00_"


def _run_one(path: Path, outputs, width: int, progress: bool = False) -> None:
    """Execute one notebook into ``outputs.notebooks``, printing its name and time
    (``progress``: with a bar over its cells meanwhile, the line printed when it ends)."""
    name = f"reproduce: {path.name:<{width}} "
    # without a bar the name goes first; a bar would overwrite it, so it comes with the time
    lead = name if progress else ""
    if not progress:
        print(name, end="", flush=True)
    began = time.perf_counter()
    try:
        slowest = execute_notebook(path, outputs.notebooks / path.name, progress=progress)
    except BaseException:
        print(f"{lead}failed after {time.perf_counter() - began:.1f} s", flush=True)
        raise
    print(f"{lead}{_timing_text(time.perf_counter() - began, slowest)}", flush=True)


#: Wall time of a full run of each notebook run alone on the project's two-core machine (s,
#: measured on 2026-12-25 in one `make reproduce` from a fresh clone, rounded), by name
#: prefix. Only the order in which notebooks start side by side (:func:`_run_side_by_side`)
#: reads it: the longest first, so that no long notebook starts last and runs alone at the
#: end. A notebook missing here starts after these.
FULL_RUN_SECONDS = {
    "08_": 423,
    "07_": 115,
    "03_": 41,
    "10_": 24,
    "06_": 20,
    "09_": 18,
    "01_": 14,
    "02_": 9,
    "05_": 8,
    "04_": 6,
}


def start_order(paths: Sequence[Path]) -> list[Path]:
    """``paths`` in the order they start when run side by side: longest full run first
    (:data:`FULL_RUN_SECONDS`), then the others by name."""

    def expected(path: Path) -> float:
        return next((s for key, s in FULL_RUN_SECONDS.items() if path.name.startswith(key)), 0)

    return sorted(paths, key=lambda p: (-expected(p), p.name))


def _execute_in_worker(path: Path, output: Path, results) -> None:
    """:func:`execute_notebook` in a worker process; sends ``(error or None, seconds, slowest
    cells)``."""
    began = time.perf_counter()
    error: BaseException | None = None
    slowest: list[tuple[int, float]] = []
    try:
        slowest = execute_notebook(path, output)
    except BaseException as raised:  # sent to the parent, which raises it
        error = raised
    try:
        results.send((error, time.perf_counter() - began, slowest))
    except Exception:  # an error that does not pickle: its text still reaches the parent
        results.send((ReproduceError(f"{type(error).__name__}: {error}"), 0.0, []))
    results.close()


#: Seconds a worker is given to end by itself after Ctrl-C (the terminal's SIGINT reaches it
#: too) before it is interrupted, and then to shut its kernel down before it is terminated.
_INTERRUPT_GRACE_S = 30


def _run_side_by_side(paths: Sequence[Path], outputs, width: int, jobs: int) -> None:
    """Execute ``paths`` into ``outputs.notebooks``, ``jobs`` at a time, longest first.

    Each notebook runs in a worker process of its own (spawned, so it shares no state with
    this one; its kernel is a process of its own anyway), so the outputs are those of a run
    one at a time: the notebooks share nothing they write but the caches, which are written
    atomically. A line is printed as each notebook ends.

    Raises
    ------
    The first notebook's error, once the notebooks already running have ended (none is cut off
    half-written) and those not started are dropped. ``KeyboardInterrupt``: the workers are
    interrupted, so that papermill shuts their kernels down and keeps what ran.
    """
    import multiprocessing
    import signal
    from multiprocessing.connection import wait

    context = multiprocessing.get_context("spawn")
    waiting = start_order(paths)
    print(f"reproduce: {len(waiting)} notebooks, {jobs} at a time, longest first", flush=True)
    running: dict = {}  # receiving end of a worker's pipe -> (process, notebook)
    failure: BaseException | None = None
    try:
        while waiting or running:
            while waiting and failure is None and len(running) < jobs:
                path = waiting.pop(0)
                receive, send = context.Pipe(duplex=False)
                output = outputs.notebooks / path.name
                worker = context.Process(target=_execute_in_worker, args=(path, output, send))
                worker.start()
                send.close()  # this process only receives, so a dead worker reads as EOF
                running[receive] = (worker, path)
            if failure is not None:
                waiting.clear()
            for receive in wait(list(running)):
                worker, path = running.pop(receive)
                try:
                    error, seconds, slowest = receive.recv()
                except EOFError:
                    error, seconds, slowest = None, None, []
                receive.close()
                worker.join()
                if seconds is None:
                    error = ReproduceError(
                        f"{path.name}: its worker process ended without a result "
                        f"(exit code {worker.exitcode})"
                    )
                label = f"reproduce: {path.name:<{width}} "
                if error is None:
                    print(f"{label}{_timing_text(seconds, slowest)}", flush=True)
                else:
                    ran = f" after {seconds:.1f} s" if seconds else ""
                    print(f"{label}failed{ran}", flush=True)
                    failure = failure or error
    except KeyboardInterrupt:
        workers = [worker for worker, _ in running.values()]
        for step in (None, signal.SIGINT, signal.SIGTERM):
            for worker in workers:
                if step is not None and worker.is_alive():
                    os.kill(worker.pid, step)
            for worker in workers:
                worker.join(_INTERRUPT_GRACE_S)
        raise
    if failure is not None:
        raise failure


def reproduce(
    *,
    quick: bool = False,
    only: Sequence[str] | None = None,
    out: Path | None = None,
    jobs: int | None = 1,
) -> Path:
    """Build the datasets, execute the notebooks, merge the claims.

    The overview (``00_…``) runs last, after the merge, because it renders ``claims.csv``.

    Parameters
    ----------
    quick : bool
        Small sample sizes (``NAO_FUSION_QUICK=1`` in the kernels).
    only : sequence of str, optional
        Run only the notebooks whose name contains one of these; the claims are merged only
        when every notebook runs, the gallery also when the figures go to the repository's
        ``figures/`` (it lists every figure there).
    out : Path, optional
        Directory receiving ``notebooks/`` (the executed notebooks) and ``figures/``. Default:
        the repository itself for a full run, a fresh temporary directory for a quick run (the
        committed outputs are never overwritten by a quick run).
    jobs : int or None
        Notebooks executed side by side, the longest first (:func:`start_order`); 1 (default):
        one after the other, in order; None: one per core. The outputs are the same either
        way. The overview always runs alone, last. On two cores, side by side saves little
        (docs/design.md §4.52): the long notebooks already use both.

    Returns
    -------
    Path
        The directory holding the figures.

    Raises
    ------
    ReproduceError
        ``only`` matches no notebook, ``out`` is not a directory, or the notebooks' kernel
        (:data:`KERNEL_NAME`) is not registered.
    ValueError
        ``jobs`` is not a positive whole number.
    nao_fusion.data.registry.DatasetError
        A dataset cannot be built or does not verify.
    papermill.PapermillExecutionError
        A notebook failed (its executed copy shows the failing cell).
    """
    from nao_fusion.data import registry

    jobs = registry.check_jobs(jobs)
    paths = select_notebooks(only)
    check_kernel()
    outputs = _outputs(out, quick)
    start = time.perf_counter()
    for name in datasets_needed(paths, quick):
        registry.build(name, progress=True)  # a built, verified dataset is left as it is
    kernel_environment = {
        "NAO_FUSION_FIGURES": str(outputs.figures),
        "NAO_FUSION_QUICK": "1" if quick else "0",
        "NAO_FUSION_BATCH": "1",  # widgets drawn statically (config.batch_run)
        "TQDM_DISABLE": "1",  # tqdm ≥ 4.66 reads TQDM_* defaults from the environment
        "MPLBACKEND": None,  # the inline backend, so executed notebooks keep their figures
    }
    width = max(len(p.name) for p in paths)
    # a bar over each notebook's cells where someone watches (asked before the kernels'
    # TQDM_DISABLE enters this process's environment)
    progress = config.progress_enabled() and sys.stderr.isatty()
    # the overview renders the merged claims: it runs after the chapters and the merge
    overview = [p for p in paths if p.name.startswith(OVERVIEW_PREFIX)]
    chapters = [p for p in paths if p not in overview]
    with _environment(kernel_environment):
        if jobs > 1 and len(chapters) > 1:
            _run_side_by_side(chapters, outputs, width, min(jobs, len(chapters)))
        else:
            for path in chapters:
                _run_one(path, outputs, width, progress)
    if only is None:
        from nao_fusion.evaluation import claims

        merged = claims.merge_claims(outputs.figures)
        write_gallery(outputs.figures)
        if merged is not None and outputs.figures == config.REPO_ROOT / "figures":
            claims.update_results_block(config.REPO_ROOT / "README.md", merged)
    elif outputs.figures == config.REPO_ROOT / "figures":
        # in place, the gallery lists every figure and table there, a notebook's new ones too
        write_gallery(outputs.figures)
    with _environment(kernel_environment):
        for path in overview:
            _run_one(path, outputs, width, progress)
    print(f"reproduce: {len(paths)} notebook(s) in {time.perf_counter() - start:.1f} s")
    where = (
        config.display_path(outputs.figures)
        if outputs.notebooks == config.REPO_ROOT / "notebooks"
        else f"{outputs.notebooks.parent} (notebooks/, figures/)"
    )
    print(f"reproduce: outputs in {where}")
    return outputs.figures
