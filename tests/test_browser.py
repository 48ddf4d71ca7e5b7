"""The notebooks as a user opens them: JupyterLab from .venv, in a real headless Chromium.

docs/design.md §4.37. The server is the venv's JupyterLab with the venv's lab config (the one
``make venv`` writes), serving a copy of the notebooks, so that saving a notebook can never touch
the committed ones. The browser is Debian's ``chromium`` (``make system-deps`` installs it),
driven by Playwright's Python library through ``executable_path``: no browser build is
downloaded. Screenshots go to ``build/browser/`` (git-ignored).

The test skips, saying why, only where Chromium is not installed.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import nbformat
import pytest

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("[0-9][0-9]_*.ipynb"))
SCREENSHOTS = ROOT / "build" / "browser"
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
KERNEL_DISPLAY = "Python 3 (nao-fusion)"
# No network beyond 127.0.0.1, no first-run or update machinery: the test must not download.
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",  # CI runs as root, where Chromium's sandbox refuses to start
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
# Timeouts in ms; generous because the other half of `make test` may be loading both cores.
SERVER_START_S = 120
KERNEL_START_MS = 90_000
EXPLORER_MS = 180_000

pytestmark = [
    pytest.mark.slow,
    pytest.mark.xdist_group("browser"),  # one worker, one server, one browser (design §4.54)
    pytest.mark.skipif(
        CHROMIUM is None,
        reason="Chromium is not installed (Debian package `chromium`; `make system-deps` "
        "installs it when run as root)",
    ),
]

# What a user has settled once and for all, kept out of the page: no autosave (the test must
# not write), every cell rendered (JupyterLab's windowing would leave off-screen figures out),
# a notebook's kernel shut down when its tab closes (the next notebook's test starts with none
# running), no news or update toast over the page.
LAB_SETTINGS = {
    "@jupyterlab/docmanager-extension/plugin": {"autosave": False},
    "@jupyterlab/notebook-extension/tracker": {"windowingMode": "none", "kernelShutdown": True},
    "@jupyterlab/apputils-extension/notification": {
        "fetchNews": "false",
        "checkForUpdates": False,
    },
}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    """A JupyterLab server from .venv on 127.0.0.1, serving a copy of the notebooks."""
    home = tmp_path_factory.mktemp("lab")
    served = home / "root" / "notebooks"
    served.mkdir(parents=True)
    for notebook in NOTEBOOKS:
        shutil.copyfile(notebook, served / notebook.name)
    for plugin, values in LAB_SETTINGS.items():
        path = home / "settings" / f"{plugin}.jupyterlab-settings"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(values))
    figures = home / "figures"
    figures.mkdir()
    token = os.urandom(16).hex()
    port = _free_port()
    env = dict(
        os.environ,
        NAO_FUSION_QUICK="1",  # the explorer on the quick balls
        NAO_FUSION_FIGURES=str(figures),  # a notebook run here never writes committed outputs
        JUPYTER_DATA_DIR=str(home / "data"),  # the notebook-signing secret stays out of ~
        JUPYTER_RUNTIME_DIR=str(home / "runtime"),
    )
    env.pop("NAO_FUSION_BATCH", None)  # the explorer must be live
    jupyter = Path(sys.executable).with_name("jupyter")
    command = [
        str(jupyter),
        "lab",
        "--no-browser",
        "--ip=127.0.0.1",
        f"--port={port}",
        f"--ServerApp.root_dir={home / 'root'}",
        f"--IdentityProvider.token={token}",
        f"--LabApp.user_settings_dir={home / 'settings'}",
        f"--LabApp.workspaces_dir={home / 'workspaces'}",
        "--MappingKernelManager.default_kernel_name=nao-fusion",
    ]
    if os.geteuid() == 0:
        command.append("--allow-root")
    log = (home / "server.log").open("w")
    server = subprocess.Popen(command, env=env, stdout=log, stderr=subprocess.STDOUT)
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + SERVER_START_S
    while True:
        try:
            urllib.request.urlopen(f"{url}/api/status?token={token}", timeout=5)
            break
        except OSError:
            if server.poll() is not None or time.monotonic() > deadline:
                server.kill()
                log.close()
                pytest.fail(
                    f"JupyterLab did not start within {SERVER_START_S} s:\n"
                    + (home / "server.log").read_text()[-3000:]
                )
            time.sleep(0.25)
    try:
        yield {"url": url, "token": token, "served": served, "log": home / "server.log"}
    finally:
        server.terminate()
        try:
            server.wait(timeout=30)
        except subprocess.TimeoutExpired:
            server.kill()
        log.close()


@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        chromium = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_FLAGS)
        try:
            yield chromium
        finally:
            chromium.close()


def _open(page, name: str) -> None:
    """Open notebook ``name`` from the file browser of ``page`` (double-click, as a user does)
    and wait until its kernel is idle."""
    assert page.locator(".jp-NotebookPanel").count() == 0, "a notebook was left open"
    page.locator(".jp-DirListing-item", has_text=name).dblclick()
    page.locator(".jp-NotebookPanel .jp-Cell").first.wait_for(timeout=KERNEL_START_MS)
    # The status bar reads "<kernel display name> | Idle" once the kernel has started.
    page.get_by_text(f"{KERNEL_DISPLAY} | Idle").wait_for(timeout=KERNEL_START_MS)


def _reset(page, lab) -> None:
    """Load JupyterLab in ``page`` on the notebooks' folder, with a fresh workspace."""
    page.goto(f"{lab['url']}/lab/tree/notebooks?reset&token={lab['token']}")
    page.locator(".jp-DirListing-item").first.wait_for(timeout=KERNEL_START_MS)


@pytest.fixture(scope="module")
def workspace(browser, lab):
    """One page of JupyterLab for every test: each opens its notebook from the file browser and
    closes its tabs after, as a user goes from one notebook to the next. Loading the app once
    instead of once per notebook saves about 6 s a notebook. Page errors are collected."""
    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    page.errors = []
    page.on("pageerror", lambda error: page.errors.append(str(error)))
    _reset(page, lab)
    try:
        yield page
    finally:
        page.close()


def _close_all(page, lab) -> None:
    """Close every tab, discarding unsaved changes (a notebook's kernel shuts down with it,
    LAB_SETTINGS); if that does not leave the page without a notebook or console within 10 s
    (a failed test may have left something else up), reload it."""
    page.keyboard.press("Escape")
    _palette(page, "Close All Tabs")
    tabs = page.locator(".jp-NotebookPanel, .jp-ConsolePanel")
    discard = page.locator(".jp-Dialog").get_by_role("button", name="Discard")
    deadline = time.monotonic() + 10
    while tabs.count():
        if time.monotonic() > deadline:
            _reset(page, lab)
            return
        if discard.count():
            discard.click()
        time.sleep(0.1)


def _image_outputs(notebook: Path) -> int:
    nb = nbformat.read(notebook, as_version=4)
    return sum(
        any(key.startswith("image/") for key in output.get("data", {}))
        for cell in nb.cells
        if cell.cell_type == "code"
        for output in cell.outputs
    )


def _run_in_console(page, code: str) -> str:
    """Open a console on the notebook's kernel (as a user does), run ``code``, return its output."""
    page.keyboard.press("Control+Shift+C")  # the command palette
    page.keyboard.type("New Console for Notebook")
    page.keyboard.press("Enter")
    console = page.locator(".jp-CodeConsole >> visible=true")
    prompt = console.locator(".jp-CodeConsole-promptCell .cm-content")
    prompt.wait_for(timeout=KERNEL_START_MS)
    prompt.click()
    page.keyboard.type(code)
    page.keyboard.press("Shift+Enter")
    output = console.locator(".jp-OutputArea-output").first
    output.wait_for(timeout=KERNEL_START_MS)
    return output.inner_text()


@pytest.mark.parametrize("notebook", NOTEBOOKS, ids=[n.stem for n in NOTEBOOKS])
def test_a_notebook_opens_on_the_project_kernel_and_shows_its_committed_outputs(
    workspace, lab, notebook
):
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    page = workspace
    page.errors.clear()
    try:
        _open(page, notebook.name)
        page.wait_for_timeout(1000)  # a dialog (kernel choice, lab build) would be up by now
        dialogs = page.locator(".jp-Dialog")
        assert dialogs.count() == 0, f"{notebook.name}: a dialog blocks the page: " + (
            dialogs.first.inner_text()
        )
        errors = page.locator(
            '.jp-OutputArea-output[data-mime-type="application/vnd.jupyter.stderr"]'
        )
        assert errors.count() == 0, (
            f"{notebook.name} shows error output: {errors.first.inner_text()}"
        )

        expected = _image_outputs(notebook)
        sizes = page.evaluate(
            "() => Array.from(document.querySelectorAll('.jp-OutputArea-output img'))"
            ".map(img => [img.complete, img.naturalWidth])"
        )
        assert len(sizes) == expected, (
            f"{notebook.name}: {len(sizes)} images shown, {expected} saved"
        )
        assert all(done and width > 0 for done, width in sizes), f"{notebook.name}: {sizes}"
        page.screenshot(path=SCREENSHOTS / f"{notebook.stem}.png")

        # Saved without changes, the notebook is byte for byte the committed one.
        served = lab["served"] / notebook.name
        before = served.stat().st_mtime_ns
        page.locator(".jp-NotebookPanel .jp-Cell").first.click()
        page.keyboard.press("Escape")
        page.keyboard.press("Control+S")
        deadline = time.monotonic() + 30
        while served.stat().st_mtime_ns == before:
            assert time.monotonic() < deadline, f"{notebook.name} was not saved within 30 s"
            time.sleep(0.1)
        committed = notebook.read_bytes()
        while (saved := served.read_bytes()) != committed and time.monotonic() < deadline:
            time.sleep(0.2)  # the server may still be writing the file
        assert saved == committed, f"saving changed {notebook.name}"
        assert not page.errors, f"{notebook.name}: errors in the page: {page.errors}"
    finally:
        _close_all(page, lab)


def test_the_project_kernel_imports_the_package_from_the_venv(workspace, lab):
    """Once, not per notebook: every notebook declares the same kernel (checked above by name)."""
    notebook = NOTEBOOKS[0].name
    page = workspace
    page.errors.clear()
    try:
        _open(page, notebook)
        said = _run_in_console(
            page,
            "import nao_fusion, sys; print(nao_fusion.__name__, sys.prefix == sys.base_prefix)",
        )
        assert said.strip() == "nao_fusion False", f"{notebook}: the console said {said!r}"
        assert not page.errors, f"{notebook}: errors in the page: {page.errors}"
    finally:
        _close_all(page, lab)


def _palette(page, command: str) -> None:
    """Run a JupyterLab command by its label, through the command palette."""
    page.keyboard.press("Control+Shift+C")
    page.keyboard.type(command)
    page.keyboard.press("Enter")


def test_the_explorer_runs_live_and_a_control_changes_its_output(workspace, lab):
    """Quick mode: notebook 10's explorer cell run live, then its colour space switched to Lab."""
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    notebook = "10_explorer.ipynb"
    source = nbformat.read(ROOT / "notebooks" / notebook, as_version=4)
    index = next(i for i, c in enumerate(source.cells) if "explorer(data, START" in c.source)
    page = workspace
    page.errors.clear()
    try:
        _open(page, notebook)
        cell = page.locator(".jp-NotebookPanel .jp-Notebook .jp-Cell").nth(index)
        cell.locator(".jp-InputPrompt").click()  # select it, in command mode
        _palette(page, "Run All Above Selected Cell")
        cell.locator(".jp-InputPrompt").click()
        page.keyboard.press("Control+Enter")  # run the selected cell, as a user does
        status = cell.get_by_text("updated in")
        status.wait_for(timeout=EXPLORER_MS)
        figure = cell.locator(".jp-OutputArea-output img").first
        figure.wait_for(timeout=EXPLORER_MS)
        first = figure.get_attribute("src")
        assert first.startswith("data:image/png"), first[:40]
        assert "error:" not in cell.inner_text()
        page.screenshot(path=SCREENSHOTS / "10_explorer_live_hsv.png")

        lab_button = cell.get_by_role("button", name="Lab", exact=True)
        lab_button.click()
        deadline = time.monotonic() + EXPLORER_MS / 1000
        while True:
            now = cell.locator(".jp-OutputArea-output img")
            if now.count() and now.first.get_attribute("src") not in (None, first):
                break
            assert time.monotonic() < deadline, "the explorer did not redraw after Lab was chosen"
            time.sleep(0.2)
        assert "Lab" in cell.locator(".widget-toggle-button.mod-active").all_inner_texts()
        assert "error:" not in cell.inner_text()
        page.screenshot(path=SCREENSHOTS / "10_explorer_live_lab.png")
        assert not page.errors, f"errors in the page: {page.errors}"
    finally:
        _close_all(page, lab)
