"""``nao-fusion reproduce`` leaves no trace: stripped run metadata, byte-identical reruns, quick
runs away from the committed outputs, no pybullet banners."""

import copy
import hashlib
import json
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import nbformat
import pytest
from _kernels import kernel_that_dies_at_start, one_cell_notebook

from nao_fusion import cli, config, reproduce

TIMESTAMP = re.compile(r"\d{4}-\d\d-\d\dT\d\d:\d\d")


def _hashes(*folders: Path) -> dict[str, str]:
    return {
        p.relative_to(folder.parent).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
        for folder in folders
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


def _executed_notebook() -> nbformat.NotebookNode:
    """A notebook with the metadata papermill and nbclient write during a run."""
    nb = nbformat.v4.new_notebook()
    nb.metadata["papermill"] = {
        "default_parameters": {},
        "parameters": {},
        "duration": 6.3,
        "start_time": "2026-12-14T01:39:24.844429+00:00",
        "end_time": "2026-12-14T01:39:31.161446+00:00",
        "environment_variables": {},
        "exception": None,
        "input_path": "/somewhere/notebooks/04.ipynb",
        "output_path": "/somewhere/notebooks/04.ipynb",
        "version": "2.7.0",
    }
    nb.metadata["execution"] = {"timeout": 600}  # nbmake's setting, not run metadata
    cell = nbformat.v4.new_code_cell("1 + 1", execution_count=1)
    cell.metadata["execution"] = {"iopub.execute_input": "2026-12-14T02:23:07.448479Z"}
    cell.metadata["papermill"] = {
        "duration": 0.01,
        "start_time": "2026-12-14T02:23:07.444263+00:00",
        "end_time": "2026-12-14T02:23:07.457522+00:00",
        "exception": False,
        "status": "completed",
    }
    cell.metadata["tags"] = ["parameters"]
    nb.cells.append(cell)
    return nb


def test_strip_run_metadata_removes_timestamps_and_paths_and_is_idempotent():
    nb = reproduce.strip_run_metadata(_executed_notebook())
    text = nbformat.writes(nb)
    assert not TIMESTAMP.search(text) and "/somewhere" not in text
    assert nb.metadata.papermill == {
        "default_parameters": {},
        "parameters": {},
        "exception": None,
        "version": "2.7.0",
    }
    assert nb.metadata.execution == {"timeout": 600}
    assert nb.cells[0].metadata == {
        "papermill": {"exception": False, "status": "completed"},
        "tags": ["parameters"],
    }
    assert nb.cells[0].execution_count == 1
    again = reproduce.strip_run_metadata(copy.deepcopy(nb))
    assert nbformat.writes(again) == text


def _split_prints(path: Path) -> tuple[nbformat.NotebookNode, int]:
    """A committed notebook with every multi-line print cut in two at its first line break, as
    a flush under load cuts it; and how many prints were cut."""
    nb = nbformat.read(path, as_version=4)
    cut = 0
    for cell in nb.cells:
        outputs = []
        for output in cell.get("outputs", []):
            text = output.get("text", "")
            if output.get("output_type") == "stream" and "\n" in text.rstrip("\n"):
                head, tail = text.split("\n", 1)
                outputs.append(nbformat.v4.new_output("stream", name=output.name, text=head + "\n"))
                outputs.append(nbformat.v4.new_output("stream", name=output.name, text=tail))
                cut += 1
            else:
                outputs.append(output)
        if "outputs" in cell:
            cell.outputs = outputs
    return nb, cut


@pytest.mark.parametrize(
    "name", ["01_colour_spaces.ipynb", "07_heterogeneous_object_recognition.ipynb"]
)
def test_prints_cut_by_the_kernels_timing_are_joined_again(name):
    from nbconvert.preprocessors import CoalesceStreamsPreprocessor  # the oracle

    path = config.REPO_ROOT / "notebooks" / name
    nb, cut = _split_prints(path)
    assert cut >= 1
    oracle, _ = CoalesceStreamsPreprocessor().preprocess(copy.deepcopy(nb), {})
    joined = reproduce.strip_run_metadata(nb)
    assert nbformat.writes(joined) == nbformat.writes(oracle)
    committed = reproduce.strip_run_metadata(nbformat.read(path, as_version=4))
    assert [c.get("outputs") for c in joined.cells] == [c.get("outputs") for c in committed.cells]
    # a print on each side of a figure stays on its side
    cell = nbformat.v4.new_code_cell("print(1); display(fig); print(2)")
    cell.outputs = [
        nbformat.v4.new_output("stream", name="stdout", text="1\n"),
        nbformat.v4.new_output("display_data", data={"text/plain": "<Figure>"}),
        nbformat.v4.new_output("stream", name="stdout", text="2\n"),
        nbformat.v4.new_output("stream", name="stderr", text="warning\n"),
    ]
    lone = nbformat.v4.new_notebook(cells=[cell])
    assert len(reproduce.strip_run_metadata(lone).cells[0].outputs) == 4


def _notebook_with_widgets(slider: str, layout: str, stale: str) -> nbformat.NotebookNode:
    """An executed notebook showing one slider (with its layout), plus a stale model."""
    nb = nbformat.v4.new_notebook()
    view = {"model_id": slider, "version_major": 2, "version_minor": 0}
    cell = nbformat.v4.new_code_cell("interact(f)", execution_count=1, id="slider")
    cell.outputs.append(
        nbformat.v4.new_output(
            "display_data", data={reproduce.WIDGET_VIEW: view, "text/plain": "FloatSlider()"}
        )
    )
    nb.cells.append(cell)
    state = {
        slider: {"model_name": "FloatSliderModel", "state": {"layout": f"IPY_MODEL_{layout}"}},
        layout: {"model_name": "LayoutModel", "state": {}},
        stale: {"model_name": "FloatProgressModel", "state": {}},
    }
    nb.metadata["widgets"] = {reproduce.WIDGET_STATE: {"state": state, "version_major": 2}}
    return nb


def test_widget_ids_are_renamed_in_order_of_appearance_and_stale_models_dropped():
    runs = [
        reproduce.strip_run_metadata(_notebook_with_widgets(*ids))
        for ids in (("9f" * 16, "3c" * 16, "01" * 16), ("a1" * 16, "b2" * 16, "c3" * 16))
    ]
    assert nbformat.writes(runs[0]) == nbformat.writes(runs[1])
    state = runs[0].metadata.widgets[reproduce.WIDGET_STATE]["state"]
    slider, layout = f"{0:032x}", f"{1:032x}"
    assert sorted(state) == [slider, layout]
    assert state[slider]["state"]["layout"] == f"IPY_MODEL_{layout}"
    assert runs[0].cells[0].outputs[0].data[reproduce.WIDGET_VIEW]["model_id"] == slider
    again = reproduce.strip_run_metadata(copy.deepcopy(runs[0]))
    assert nbformat.writes(again) == nbformat.writes(runs[0])
    no_views = _notebook_with_widgets("9f" * 16, "3c" * 16, "01" * 16)
    no_views.cells[0].outputs = []
    assert "widgets" not in reproduce.strip_run_metadata(no_views).metadata


def test_strip_run_metadata_on_a_committed_notebook():
    path = config.REPO_ROOT / "notebooks" / "04_belief_functions_primer.ipynb"
    nb = reproduce.strip_run_metadata(nbformat.read(path, as_version=4))
    metadata = nbformat.writes(nbformat.v4.new_notebook(metadata=nb.metadata)) + "".join(
        str(cell.metadata) for cell in nb.cells
    )
    assert not TIMESTAMP.search(metadata) and "_path" not in metadata


def test_only_matching_no_notebook_is_an_error(capsys):
    assert cli.main(["reproduce", "--quick", "--only", "no_such_notebook"]) == 1
    err = capsys.readouterr().err
    assert "matches no notebook" in err and "04_belief_functions_primer.ipynb" in err
    assert "Traceback" not in err
    # a key that matches nothing beside one that does is a typo too, and so is an empty key
    for only in (["04", "no_such_notebook"], [""], []):
        assert cli.main(["reproduce", "--quick", "--only", *only]) == 1
        err = capsys.readouterr().err
        assert "--only:" in err and "Traceback" not in err
    assert "['no_such_notebook'] matches no notebook" in _only_error(["04", "no_such_notebook"])
    assert [p.name[:2] for p in reproduce.select_notebooks(["04", "07"])] == ["04", "07"]


def _only_error(only) -> str:
    with pytest.raises(reproduce.ReproduceError) as err:
        reproduce.select_notebooks(only)
    return str(err.value)


def test_notebooks_in_order():
    names = [p.name for p in reproduce.notebook_paths()]
    assert names == sorted(names) and names[0] == "00_overview.ipynb"
    assert names[1].startswith("01_")


def test_side_by_side_the_longest_notebooks_start_first():
    paths = reproduce.notebook_paths()
    chapters = [p for p in paths if not p.name.startswith(reproduce.OVERVIEW_PREFIX)]
    order = [p.name[:2] for p in reproduce.start_order(chapters)]
    assert sorted(order) == sorted(p.name[:2] for p in chapters)
    assert order[:2] == ["08", "07"]
    # every chapter has its measured time, so none starts last by accident of being new
    assert all(any(p.name.startswith(k) for k in reproduce.FULL_RUN_SECONDS) for p in chapters)
    assert [p.name for p in reproduce.start_order([Path("b.ipynb"), Path("a.ipynb")])] == [
        "a.ipynb",
        "b.ipynb",
    ]


def test_jobs_must_be_a_positive_whole_number(capsys):
    for jobs in ("0", "-1", "two"):
        with pytest.raises(SystemExit):
            cli.main(["reproduce", "--quick", "--only", "04", "--jobs", jobs])
        assert "--jobs" in capsys.readouterr().err
    with pytest.raises(ValueError, match="jobs: expected a positive number"):
        reproduce.reproduce(quick=True, only=["04"], jobs=0)


def _tiny_notebook(path: Path, source: str) -> Path:
    nb = nbformat.v4.new_notebook()
    nb.cells.append(nbformat.v4.new_code_cell(source))
    nb.metadata["kernelspec"] = dict(reproduce.KERNELSPEC)
    nbformat.write(nb, path)
    return path


@pytest.mark.slow
def test_side_by_side_a_failure_lets_the_running_notebook_end_and_starts_no_other(tmp_path, capsys):
    import papermill

    ran = _tiny_notebook(tmp_path / "a_runs.ipynb", "import time\ntime.sleep(6)\nprint('done')")
    fails = _tiny_notebook(tmp_path / "b_fails.ipynb", "1 / 0")
    waits = _tiny_notebook(tmp_path / "c_waits.ipynb", "print('started')")
    out = tmp_path / "out"
    out.mkdir()
    with pytest.raises(papermill.PapermillExecutionError) as raised:
        reproduce._run_side_by_side(
            [waits, fails, ran], reproduce._Outputs(out, out), width=15, jobs=2
        )
    assert raised.value.ename == "ZeroDivisionError"
    finished = nbformat.read(out / ran.name, as_version=4)
    assert finished.cells[0].outputs[0]["text"] == "done\n"  # not cut off by the failure
    assert not (out / waits.name).exists()  # never started
    assert TIMESTAMP.search((out / fails.name).read_text(encoding="utf-8")) is None
    printed = capsys.readouterr().out
    assert "3 notebooks, 2 at a time" in printed
    assert re.search(r"b_fails\.ipynb +failed after", printed)
    assert re.search(r"a_runs\.ipynb +\d+\.\d s", printed)


def test_datasets_needed_follow_the_notebooks_and_the_mode():
    by_name = {p.name[:2]: p for p in reproduce.notebook_paths()}
    assert reproduce.datasets_needed([by_name["04"]], quick=True) == []
    assert reproduce.datasets_needed([by_name["03"]], quick=True) == ["balls_quick"]
    assert reproduce.datasets_needed([by_name["03"]], quick=False) == ["balls"]
    assert reproduce.datasets_needed([by_name["07"]], quick=False) == ["objects"]
    assert reproduce.datasets_needed(list(by_name.values()), quick=False) == ["balls", "objects"]


@pytest.mark.parametrize("path", reproduce.notebook_paths(), ids=lambda p: p.name)
def test_parameters_cell_reads_quick_mode_through_config(path):
    nb = nbformat.read(path, as_version=4)
    (cell,) = [c for c in nb.cells if "parameters" in c.metadata.get("tags", [])]
    assert "QUICK = config.quick_mode()" in cell.source and "environ" not in cell.source


@pytest.mark.slow
def test_quick_reproduce_is_byte_identical_and_leaves_committed_files_alone(
    tmp_path, monkeypatch, capsys
):
    committed = _hashes(config.REPO_ROOT / "notebooks", config.REPO_ROOT / "figures")
    environment = dict(os.environ)
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # where the default --out goes

    assert cli.main(["reproduce", "--quick", "--only", "04"]) == 0
    out = capsys.readouterr().out
    first = Path(re.search(r"outputs in (\S+) \(notebooks/, figures/\)", out).group(1))
    assert first.parent == tmp_path and "04_belief_functions_primer.ipynb" in out
    second = tmp_path / "second"
    assert cli.main(["reproduce", "--quick", "--only", "04", "--out", str(second)]) == 0

    runs = [_hashes(run / "notebooks", run / "figures") for run in (first, second)]
    assert runs[0] == runs[1]
    assert "notebooks/04_belief_functions_primer.ipynb" in runs[0] and len(runs[0]) > 1
    assert _hashes(config.REPO_ROOT / "notebooks", config.REPO_ROOT / "figures") == committed
    assert dict(os.environ) == environment  # the kernels' settings do not leak
    executed = first / "notebooks" / "04_belief_functions_primer.ipynb"
    text = executed.read_text(encoding="utf-8")
    assert not TIMESTAMP.search(text) and str(tmp_path) not in text
    assert nbformat.reads(text, as_version=4).metadata.papermill.parameters == {}
    assert nbformat.reads(text, as_version=4).metadata.kernelspec == reproduce.KERNELSPEC


def _run(code: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=300
    )


@pytest.mark.slow
def test_pybullet_banners_are_silenced_at_the_file_descriptor_level():
    done = _run(
        "from nao_fusion.sim import cameras, lighting, scenes\n"
        "scene = scenes.Scene(balls=(scenes.Ball('red', (1.5, 0.0)),),"
        " lighting=lighting.LIGHTINGS['daylight'])\n"
        "scenes.raster(scene, cameras.NAO_TOP)\n"
        "print('rendered')\n"
    )
    assert done.stdout == "rendered\n"
    assert "pybullet build time" not in done.stderr and "argv[0]" not in done.stderr


def test_pybullet_filter_passes_other_native_output_on():
    done = _run(
        "import os\n"
        "from nao_fusion.sim import scenes\n"
        "print('before', flush=True)\n"
        "with scenes._pybullet_banners_filtered():\n"
        "    os.write(1, b'argv[0]=\\n')\n"
        "    os.write(1, b'a real message\\n')\n"
        "print('after')\n"
    )
    assert done.stdout == "before\nafter\n"
    assert done.stderr == "a real message\n"


def test_only_the_dash_comm_warning_is_filtered():
    import logging

    def record(message: str) -> logging.LogRecord:
        return logging.LogRecord("papermill", logging.WARNING, __file__, 1, message, (), None)

    no_dash = reproduce._NoDashComm()
    assert not no_dash.filter(record("No handler found for comm target 'dash'"))
    assert no_dash.filter(record("No handler found for comm target 'other'"))
    assert no_dash.filter(record("Kernel died"))


@pytest.mark.parametrize("path", reproduce.notebook_paths(), ids=lambda p: p.name)
def test_notebook_declares_the_project_kernel_and_saves_byte_identical(path):
    """JupyterLab writes a notebook through nbformat: unchanged, it must stay byte-identical."""
    raw = path.read_text(encoding="utf-8")
    nb = nbformat.reads(raw, as_version=nbformat.NO_CONVERT)
    assert nb.metadata.kernelspec == reproduce.KERNELSPEC
    assert nbformat.writes(nb) + "\n" == raw


def test_the_project_kernel_is_registered_with_the_declared_display_name():
    from jupyter_client.kernelspec import KernelSpecManager

    reproduce.check_kernel()  # make venv registers it
    spec = KernelSpecManager().get_kernel_spec(reproduce.KERNEL_NAME)
    assert spec.display_name == reproduce.KERNELSPEC["display_name"]
    assert Path(spec.argv[0]).parent == Path(sys.executable).parent  # this venv's Python
    with pytest.raises(reproduce.ReproduceError, match="not registered"):
        reproduce.check_kernel("no-such-kernel-here")


def test_batch_runs_draw_widgets_statically(monkeypatch):
    """Interactive cells check config.batch_run(); reproduce and make notebooks set it."""
    from nao_fusion import config

    monkeypatch.delenv("NAO_FUSION_BATCH", raising=False)
    assert config.batch_run() is False
    monkeypatch.setenv("NAO_FUSION_BATCH", "1")
    assert config.batch_run() is True
    import json

    for path in sorted((config.REPO_ROOT / "notebooks").glob("*.ipynb")):
        for cell in json.loads(path.read_text())["cells"]:
            source = "".join(cell["source"])
            if cell["cell_type"] == "code" and "interact(" in source:
                assert "config.batch_run()" in source, f"{path.name}: interact without batch check"


# --- the figures gallery (figures/README.md) ---------------------------------------------

FIGURES = config.REPO_ROOT / "figures"
#: Digits that name something rather than measure it (a caption holds no numbers).
NAMES_WITH_DIGITS = re.compile(r"CIEDE2000|ΔE76|PCR6|SHOT352|\b[23]D\b|chapters? \d(–\d)?")


def test_every_figure_has_a_caption_and_every_caption_a_figure():
    missing, stale = reproduce.caption_coverage(FIGURES)
    assert not missing, f"figures without a caption in nao_fusion/figure_captions.toml: {missing}"
    assert not stale, f"captions in nao_fusion/figure_captions.toml without a figure: {stale}"


def test_captions_are_complete_and_carry_no_numbers():
    captions = reproduce.load_captions()
    for stem, entry in captions["figures"].items():
        assert set(entry) == {"caption", "thesis"}, stem
        assert entry["caption"].strip() and entry["thesis"].strip(), stem
        words = NAMES_WITH_DIGITS.sub("", entry["caption"])
        assert not re.search(r"\d", words), f"{stem}: numbers belong to the tables"
        thesis = entry["thesis"]
        assert thesis == "ours (not in the thesis)" or re.match(
            r"(Figs?\.|Tables?) \d\.\d+", thesis
        ), f"{stem}: {thesis!r}"
    for name in captions["tables"]:
        assert (FIGURES / name).exists(), f"caption of a missing table: {name}"


def test_thesis_correspondences_are_in_the_caption_list():
    """Every figure or table number a caption claims appears in docs/thesis.md."""
    thesis = (config.REPO_ROOT / "docs" / "thesis.md").read_text(encoding="utf-8")
    for stem, entry in reproduce.load_captions()["figures"].items():
        for number in re.findall(r"\d\.\d+", entry["thesis"]):
            assert re.search(rf"\b{re.escape(number)}\b", thesis), f"{stem}: {number}"


def test_only_in_place_writes_the_gallery_and_elsewhere_not(monkeypatch, tmp_path):
    """``--only`` in place rewrites figures/README.md, so that a table one notebook adds is
    listed at once; a run into another folder leaves the gallery alone (no notebook is
    executed here)."""
    written = []
    monkeypatch.setattr(reproduce, "_run_one", lambda path, outputs, width, progress: None)
    monkeypatch.setattr(
        reproduce, "write_gallery", lambda figures, captions=None: written.append(figures)
    )
    reproduce.reproduce(only=["04"])
    assert written == [config.REPO_ROOT / "figures"]
    written.clear()
    reproduce.reproduce(quick=True, only=["04"], out=tmp_path)
    assert written == []


def test_committed_gallery_holds_every_caption():
    text = (FIGURES / "README.md").read_text(encoding="utf-8")
    captions = reproduce.load_captions()
    for stem, entry in captions["figures"].items():
        assert f"### {stem}" in text and f"![{stem}]({stem}.png)" in text, stem
        assert " ".join(entry["caption"].split()) in text, stem
        assert entry["thesis"] in text, stem
    for name, caption in captions["tables"].items():
        assert f"[{name}]({name})" in text and " ".join(caption.split()) in text, name


def test_gallery_from_a_folder(tmp_path, caplog):
    (tmp_path / "04_demo.png").write_bytes(b"png")
    (tmp_path / "04_demo.svg").write_bytes(b"svg")
    (tmp_path / "07_new.png").write_bytes(b"png")  # no caption: listed, warned, not fatal
    (tmp_path / "claims.csv").write_text("a,b\n1,2\n3,4\n")
    (tmp_path / "04_demo.csv").write_text("x\n1\n")
    captions = {
        "figures": {"04_demo": {"caption": "A demo figure.", "thesis": "Fig. 2.17 analogue"}},
        "tables": {"claims.csv": "every claim."},
    }
    out = reproduce.write_gallery(tmp_path, captions)
    text = out.read_text(encoding="utf-8")
    assert "![04_demo](04_demo.png)" in text and "[SVG](04_demo.svg)" in text
    assert "**Thesis:** Fig. 2.17 analogue." in text and "A demo figure." in text
    assert "### 07_new" in text and "No caption yet" in text
    assert "07_new" in caplog.text
    assert "[claims.csv](claims.csv) — 2 rows — every claim." in text
    assert "- [04_demo.csv](04_demo.csv) — 1 rows" in text
    assert text.index("## Notebook 04") < text.index("## Notebook 07") < text.index("## Tables")
    assert "\n\n\n" not in text
    first = out.read_bytes()
    assert reproduce.write_gallery(tmp_path, captions).read_bytes() == first  # deterministic
    assert reproduce.caption_coverage(tmp_path, captions) == (["07_new"], [])


#: An absolute path of some machine in an output: a run would leave a trace of where it ran.
_MACHINE_PATH = re.compile(r"(?<![\w.~-])/(?:work|tmp|root|home|usr|opt|var|mnt)/")


def _output_texts(cell: dict):
    for output in cell.get("outputs", []):
        yield output.get("text", "")
        for mime, value in output.get("data", {}).items():
            if mime.startswith("text/") or mime.endswith("json"):
                yield value if isinstance(value, str) else json.dumps(value)


def test_no_committed_notebook_output_holds_a_machine_path():
    """What a cell prints or returns (a saved table's Path, a traceback) must not say where the
    reproduction ran: the same command on another clone gives the same bytes."""
    found = []
    for notebook in sorted((config.REPO_ROOT / "notebooks").glob("*.ipynb")):
        cells = json.loads(notebook.read_text(encoding="utf-8"))["cells"]
        for i, cell in enumerate(cells):
            for text in _output_texts(cell):
                text = "".join(text) if isinstance(text, list) else text
                found += [
                    f"{notebook.name} cell {i}: {m.group()}" for m in _MACHINE_PATH.finditer(text)
                ]
    assert not found, "machine paths in committed outputs:\n" + "\n".join(found)
    assert _MACHINE_PATH.search("PosixPath('/tmp/clone/figures/x.csv')")
    assert not _MACHINE_PATH.search("figures/x.csv, 2.5 km/h, docs/design.md")


def test_every_committed_table_has_a_caption():
    captions = reproduce.load_captions()["tables"]
    missing = sorted(p.name for p in FIGURES.glob("*.csv") if p.name not in captions)
    assert not missing, f"tables without a caption in nao_fusion/figure_captions.toml: {missing}"


def test_every_notebook_is_in_the_readme_map_and_the_overview():
    """README's table and notebook 00's map list the notebooks of notebooks/, in the same words."""
    names = sorted(p.stem for p in (config.REPO_ROOT / "notebooks").glob("[0-9][0-9]_*.ipynb"))
    readme = (config.REPO_ROOT / "README.md").read_text(encoding="utf-8")
    overview = json.loads(
        (config.REPO_ROOT / "notebooks" / "00_overview.ipynb").read_text(encoding="utf-8")
    )
    overview_text = "".join("".join(c["source"]) for c in overview["cells"])

    def rows(text: str) -> dict[str, str]:
        return {
            line.split("|")[1].strip(" `"): line
            for line in text.splitlines()
            if line.startswith("| `") and line[3:5].isdigit()
        }

    in_readme, in_overview = rows(readme), rows(overview_text)
    for name in names:
        assert name in in_readme, f"README's notebook table misses {name}"
        if name == "00_overview":
            continue
        assert name in in_overview, f"notebook 00's map misses {name}"
        assert in_overview[name] == in_readme[name], f"{name}: notebook 00 and README differ"


def test_pytest_reruns_only_the_failure_reproduce_starts_a_kernel_again_for():
    """pyproject.toml's only_rerun spells out reproduce.KERNEL_DIED_AT_START (pytest reads
    it from there); the two must not drift apart."""
    import tomllib

    root = Path(__file__).resolve().parents[1]
    options = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["pytest"]
    assert options["ini_options"]["only_rerun"] == [reproduce.KERNEL_DIED_AT_START]


@pytest.mark.slow
def test_a_kernel_that_dies_at_start_is_started_again_and_a_failing_cell_is_not_run_again(
    tmp_path, monkeypatch
):
    starts, cells = tmp_path / "starts.txt", tmp_path / "cells.txt"
    count_start = f"open({str(starts)!r}, 'a').write('x')"
    monkeypatch.setenv("JUPYTER_PATH", kernel_that_dies_at_start(tmp_path, count_start))
    one_cell_notebook(tmp_path / "dies.ipynb", "1 + 1", "dies-at-start")
    monkeypatch.setattr(reproduce, "KERNEL_NAME", "dies-at-start")
    with pytest.raises(RuntimeError, match=reproduce.KERNEL_DIED_AT_START):
        reproduce.execute_notebook(tmp_path / "dies.ipynb", tmp_path / "out_dies.ipynb")
    assert reproduce.KERNEL_START_RETRIES >= 1
    assert starts.read_text() == "x" * (1 + reproduce.KERNEL_START_RETRIES)

    import papermill

    monkeypatch.setattr(reproduce, "KERNEL_NAME", "nao-fusion")
    raises = f"open({str(cells)!r}, 'a').write('x'); raise ValueError('a real error')"
    one_cell_notebook(tmp_path / "raises.ipynb", raises, "nao-fusion")
    with pytest.raises(papermill.PapermillExecutionError, match="a real error"):
        reproduce.execute_notebook(tmp_path / "raises.ipynb", tmp_path / "out_raises.ipynb")
    assert cells.read_text() == "x"  # one run, not three


def test_the_report_names_the_slowest_cells():
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell("x") for _ in range(5)]
    for cell, duration in zip(nb.cells, (0.4, 12.0, None, 3.5, 40.2), strict=True):
        cell.metadata["papermill"] = {"duration": duration}
    assert reproduce.slowest_cells(nb) == [(4, 40.2), (1, 12.0), (3, 3.5)]
    assert reproduce.slowest_cells(nb, n=1) == [(4, 40.2)]
    assert reproduce._timing_text(61.04, [(4, 40.2), (1, 12.0)]) == (
        "  61.0 s (slowest cells: 4 40 s, 1 12 s)"
    )
    assert reproduce._timing_text(0.5, []) == "   0.5 s"
    stripped = reproduce.strip_run_metadata(nb)
    assert reproduce.slowest_cells(stripped) == []  # nothing of the run stays committed


@pytest.mark.slow
def test_a_progress_bar_over_the_cells_changes_no_output(tmp_path, monkeypatch, capfd):
    """With ``progress`` a bar named after the notebook goes to stderr, even with the
    kernels' TQDM_DISABLE in the environment; the executed notebook is the same bytes."""
    monkeypatch.setenv("TQDM_DISABLE", "1")
    one_cell_notebook(tmp_path / "small.ipynb", "print(6 * 7)", "nao-fusion")
    reproduce.execute_notebook(tmp_path / "small.ipynb", tmp_path / "plain.ipynb")
    assert "small.ipynb" not in capfd.readouterr().err
    reproduce.execute_notebook(tmp_path / "small.ipynb", tmp_path / "bar.ipynb", progress=True)
    assert "small.ipynb" in capfd.readouterr().err
    assert (tmp_path / "bar.ipynb").read_bytes() == (tmp_path / "plain.ipynb").read_bytes()
    assert "42" in (tmp_path / "bar.ipynb").read_text()
