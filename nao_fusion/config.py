"""Project-wide locations and switches (where data and figures go, quick mode).

Everything is read from the environment at call time, so a notebook, a test and the command
line all see the same rules:

``NAO_FUSION_DATA``
    directory of built datasets (default: ``data/`` at the repository root).
``NAO_FUSION_SIM_CACHE``
    directory of the simulator's generated meshes and textures (default: the per-user cache
    directory, ``~/.cache/nao-fusion/sim`` on Linux; read by
    :func:`nao_fusion.sim.scenes.cache_dir`, docs/design.md §4.24).
``NAO_FUSION_FIGURES``
    directory where :func:`nao_fusion.plotting.style.save_figure` and ``save_table`` write; unset
    means "do not write" (tests and quick runs must never overwrite the committed figures).
``NAO_FUSION_QUICK``
    ``1`` selects small sample sizes (used by ``make test``).
``NAO_FUSION_BATCH``
    ``1`` when notebooks run without a person at a front end (``nao-fusion reproduce``,
    ``make notebooks``): interactive widgets are then drawn once, statically.
``TQDM_DISABLE``
    ``1``: no progress bars, even where a function is asked for one (``nao-fusion reproduce``
    sets it for its kernels, so that no bar lands in a committed notebook).
``NAO_FUSION_CACHE``
    directory for caches that can be rebuilt at any time (the exact colour tables of
    :mod:`nao_fusion.core.colour_table`); default: the user's cache directory.
"""

from __future__ import annotations

import os
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent
MANIFEST_DIR = REPO_ROOT / "data_manifests"


def _flag(name: str) -> bool:
    return os.environ.get(name, "0").strip().lower() in {"1", "true", "yes", "on"}


def quick_mode() -> bool:
    """True when ``NAO_FUSION_QUICK`` asks for small sample sizes."""
    return _flag("NAO_FUSION_QUICK")


def progress_enabled() -> bool:
    """False when ``TQDM_DISABLE`` asks for no progress bars.

    tqdm reads ``TQDM_DISABLE`` itself, but its Jupyter widget bar (``tqdm.auto`` in a kernel)
    overrides it, so the package's bars ask here first.
    """
    return not _flag("TQDM_DISABLE")


def batch_run() -> bool:
    """True when ``NAO_FUSION_BATCH`` says no one is at a notebook front end.

    Notebooks then draw a widget's view once instead of creating the widget: nbclient can
    deadlock on an ``ipywidgets.interact`` cell (its output widget), which stalled two full
    reproductions here, and a batch run has no one to move the slider anyway.
    """
    return _flag("NAO_FUSION_BATCH")


def data_dir() -> Path:
    """Directory holding built datasets (``$NAO_FUSION_DATA`` or ``<repo>/data``)."""
    return Path(os.environ.get("NAO_FUSION_DATA", REPO_ROOT / "data"))


def figures_dir() -> Path | None:
    """Directory for reproduction outputs, or None when outputs must not be written."""
    value = os.environ.get("NAO_FUSION_FIGURES")
    return Path(value) if value else None


def display_path(path: Path | str) -> str:
    """``path`` as messages print it: relative to the repository root when it lies inside it.

    Messages end up in executed notebooks, which are committed; a repository-relative path
    keeps them identical from one clone to another. A path outside the repository (e.g. a
    ``NAO_FUSION_DATA`` elsewhere) is printed as given.
    """
    path = Path(path)
    try:
        return path.relative_to(REPO_ROOT).as_posix()
    except ValueError:
        return str(path)


def cache_dir(*parts: str) -> Path:
    """A directory for rebuildable caches, private to the user, created on first use.

    ``$NAO_FUSION_CACHE`` if set, else the platform's per-user cache directory for
    "nao-fusion" (``platformdirs.user_cache_dir``: ``$XDG_CACHE_HOME/nao-fusion`` or
    ``~/.cache/nao-fusion`` on Linux), joined with ``parts``. Never a fixed path under the
    shared temporary directory, where another user could plant a file in advance. Our choice
    (docs/design.md §4.31): every cached file is checked against a checksum before use and
    rebuilt when it does not match.

    Raises
    ------
    PermissionError
        The directory belongs to another user or others may write into it.
    """
    value = os.environ.get("NAO_FUSION_CACHE")
    if value:
        base = Path(value).expanduser()
    else:
        import platformdirs

        base = Path(platformdirs.user_cache_dir("nao-fusion", appauthor=False))
    return private_dir(base.joinpath(*parts), what="the cache directory", env="NAO_FUSION_CACHE")


def private_dir(path: Path, *, what: str, env: str) -> Path:
    """``path``, created (mode 0700) if missing, once it is checked to be the user's own.

    Parameters
    ----------
    path : Path
        The directory.
    what : str
        How error messages name it ("the simulator cache").
    env : str
        The environment variable that chooses another directory (named in the messages).

    Raises
    ------
    PermissionError
        The directory belongs to another user, or others may write into it (and so plant
        files); the message says how to fix it.
    """
    import stat

    path = Path(path)
    path.mkdir(mode=0o700, parents=True, exist_ok=True)
    info = path.stat()
    if hasattr(os, "getuid") and info.st_uid != os.getuid():
        raise PermissionError(
            f"{path}: {what} belongs to another user (uid {info.st_uid}); set "
            f"{env} to a directory of your own"
        )
    if info.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        raise PermissionError(
            f"{path}: {what} is writable by other users (mode "
            f"{stat.S_IMODE(info.st_mode):o}), who could plant files in it; `chmod go-w` it or "
            f"set {env} to a private directory"
        )
    return path
