"""Built datasets for tests: a private copy of one, one real three-camera frame of it, and the
manifest of the tiniest objects dataset (one object, one view to learn and one to test)."""

import shutil
from pathlib import Path

from nao_fusion.data import registry

#: The manifest of a one-object dataset, small enough to render in a test.
TINY_OBJECTS_MANIFEST = """name = "tiny"
description = "test"
generator = "objects"
generator_version = 3
seed = 4

[parameters]
n_learn_yaws = 1
n_test_per_object = 1
objects = ["duck_stars"]

[split]
method = "learn / test"
"""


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


def first_test_frame(name: str = "balls_quick"):
    """The three cameras' images of ball 0 in the first test scene of ``name``.

    Returns
    -------
    images : dict of str to ndarray
        Camera -> (H, W, 3) uint8 RGB image.
    near : dict of str to (float, float)
        Camera -> the ball's true image position (x, y), px.
    rows : pandas.DataFrame
        The observation rows of that ball, indexed by camera.
    """
    table = registry.load_table(name)
    rows = table[(table["split"] == "test") & (table["ball"] == 0)]
    rows = rows[rows["scene_id"] == rows["scene_id"].iloc[0]].set_index("camera")
    images = {c: registry.load_image(name, rows.loc[c, "image"]) for c in rows.index}
    near = {c: (rows.loc[c, "true_x"], rows.loc[c, "true_y"]) for c in rows.index}
    return images, near, rows
