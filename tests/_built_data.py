"""A private copy of a dataset built in the default data directory, for tests that need one."""

import shutil
from pathlib import Path

from nao_fusion.data import registry


def copy_of_built_dataset(name: str, data_root: Path) -> Path:
    """``data_root / name``: a copy of dataset ``name`` as built in the default data directory.

    The dataset there is checked against its manifest first, and built (which checks the
    recorded hashes) when it is missing or does not verify. ``make unit`` builds the quick sets
    before the tests, so the tests that need a private copy copy them rather than each
    rendering the same scenes again; building itself is tested by the tests that build.
    """
    if registry.verify(name):
        registry.build(name)
    problems = registry.verify(name)
    assert problems == [], problems
    return Path(shutil.copytree(registry.dataset_dir(name), Path(data_root) / name))
