"""Computer vision: ball finding (Hough), mean colour, 2D features, point clouds, SHOT352.

The names below are imported lazily, so that a missing optional piece (e.g. Open3D's system
library) only fails when that piece is used.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "find_balls": "nao_fusion.vision.balls",
    "mean_colour": "nao_fusion.vision.balls",
    "shot352": "nao_fusion.vision.shot",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'nao_fusion.vision' has no attribute {name!r}")
