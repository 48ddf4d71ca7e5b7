"""Compare the window's Hough circle with the whole image's on every ball of a balls dataset.

For every image and every ball in it, two hints — the ball's true centre, and the same moved
by a seeded normal offset of σ = 6 px — are given to
:func:`nao_fusion.vision.hough_window.find_ball_near` and compared with the circle of
:func:`nao_fusion.vision.balls.find_balls` nearest to the hint (docs/design.md §4.40).
Prints the number of hints, how many the window answered (the others searched the whole
image) and how many differ. ``tests/test_hough_window.py`` does the same on ``balls_quick``.
Usage: ``.venv/bin/python tools/check_hough_window.py [balls]``.
"""

from __future__ import annotations

import sys

import numpy as np

from nao_fusion.data import registry
from nao_fusion.vision import balls as vb
from nao_fusion.vision.hough_window import find_ball_near


def check(name: str, seed: int = 0) -> dict:
    """Counts of the comparison on the dataset ``name``."""
    table = registry.load_table(name)
    rng = np.random.default_rng(seed)
    hints = window = differ = 0
    for image_name, rows in table.groupby("image", sort=True):
        image = registry.load_image(name, image_name)
        found = vb.find_balls(image)
        for x, y in rows[["true_x", "true_y"]].to_numpy(float):
            if not np.isfinite([x, y]).all():  # a ball outside this camera's view
                continue
            for hint in ((x, y), (x + rng.normal(0, 6), y + rng.normal(0, 6))):
                result = find_ball_near(image, hint)
                ref = None
                if len(found):
                    k = int(np.argmin(np.sum((found.centres - np.asarray(hint)) ** 2, axis=1)))
                    ref = found[k]
                hints += 1
                window += result.window is not None
                differ += result.ball != ref
    return {"dataset": name, "hints": hints, "window": window, "differ": differ}


if __name__ == "__main__":
    for dataset in sys.argv[1:] or ["balls"]:
        print(check(dataset))
