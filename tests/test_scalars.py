"""One notion of "a number" across the layers (nao_fusion.core.scalars).

Where an argument takes a count or a threshold, numpy's scalars are taken as Python's are (a
count computed with numpy is an ``np.int64``), and a bool is refused with a message that names
the argument, instead of being read as 0 or 1.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from nao_fusion.core import belief
from nao_fusion.core.scalars import is_real_number, is_whole_number
from nao_fusion.data import engine, registry
from nao_fusion.evaluation import calibration, rates, statistics
from nao_fusion.sim import scenes
from nao_fusion.sim.lighting import LIGHTINGS
from nao_fusion.studies import find_ball
from nao_fusion.studies.object_features import RecognitionConfig
from nao_fusion.vision import white_balance


@pytest.mark.parametrize(
    "value",
    [
        0,
        -3,
        2.5,
        float("nan"),
        np.int8(1),
        np.uint64(7),
        np.float16(0.5),
        np.float64(1),
        Fraction(1, 3),
    ],
)
def test_real_numbers(value):
    assert is_real_number(value)


@pytest.mark.parametrize("value", [True, False, np.True_, 1j, np.complex128(1), "1", None, [1]])
def test_not_real_numbers(value):
    assert not is_real_number(value)


@pytest.mark.parametrize("value", [0, -3, np.int32(4), np.uint8(255)])
def test_whole_numbers(value):
    assert is_whole_number(value)


@pytest.mark.parametrize("value", [True, np.False_, 3.0, np.float64(3), Fraction(3, 1), "3"])
def test_not_whole_numbers(value):
    assert not is_whole_number(value)


def _scene(distance_m):
    return scenes.ball_scene(np.random.default_rng(0), ["red"], LIGHTINGS["daylight"], distance_m)


# (a call with a numpy scalar, a call with a bool, the argument the error names): each of these
# refused the numpy scalar or took the bool as 0 or 1 before nao_fusion.core.scalars
ARGUMENTS = {
    "engine workers": (
        lambda: engine.check_workers(np.int64(2)),
        lambda: engine.check_workers(True),
        "workers",
    ),
    "png compression": (
        lambda: registry.encode_png(np.zeros((8, 8), np.uint8), np.int64(3)),
        lambda: registry.encode_png(np.zeros((8, 8), np.uint8), True),
        "compression",
    ),
    "set outcomes n_labels": (
        lambda: rates.set_outcomes(np.array([1], np.uint64), np.array([0]), np.int64(2)),
        lambda: rates.set_outcomes(np.array([1], np.uint64), np.array([0]), True),
        "n_labels",
    ),
    "verdict margin": (
        lambda: statistics.verdict(0.1, 0.2, np.float32(0.05)),
        lambda: statistics.verdict(0.1, 0.2, True),
        "margin",
    ),
    "selective risk coverage": (
        lambda: calibration.selective_risk([0.9, 0.1], [True, False], np.int64(1)),
        lambda: calibration.selective_risk([0.9, 0.1], [True, False], True),
        "coverage",
    ),
    "scene distance": (lambda: _scene(np.float32(2.0)), lambda: _scene(True), "distance"),
    "episode seed": (
        lambda: find_ball.episode_setup(np.int64(3), "red"),
        lambda: find_ball.episode_setup(True, "red"),
        "seed",
    ),
    "bottom strip fraction": (
        lambda: white_balance.bottom_strip((48, 64), np.float32(0.25)),
        lambda: white_balance.bottom_strip((48, 64), True),
        "fraction",
    ),
    "recognition config": (
        lambda: RecognitionConfig(max_features_2d=np.int64(300), vote_prior_weight=np.float32(2)),
        lambda: RecognitionConfig(max_features_2d=True),
        "max_features_2d",
    ),
    "florea x": (
        lambda: belief.florea_weights(0.5, "log", x=np.float32(0.9)),
        lambda: belief.florea_weights(0.5, "log", x=True),
        "florea_x",
    ),
}


@pytest.mark.parametrize("name", ARGUMENTS)
def test_numpy_scalars_are_numbers_and_bools_are_named(name):
    accepts, refuses, argument = ARGUMENTS[name]
    accepts()
    with pytest.raises((TypeError, ValueError), match=argument):
        refuses()


@pytest.mark.parametrize("shape", [np.int64(3), (np.int64(2), 3)])
def test_a_batch_shape_of_numpy_counts_is_a_shape(shape):
    frame = belief.Frame(["a", "b"])
    expected = (3,) if np.ndim(shape) == 0 else (2, 3)
    assert frame.vacuous(shape).batch_shape == expected
    assert frame.categorical("a", shape).batch_shape == expected


@pytest.mark.parametrize(
    ("shape", "error"), [(-1, ValueError), ("ab", TypeError), (2.0, TypeError), (True, TypeError)]
)
def test_a_batch_shape_that_is_not_counts_is_named(shape, error):
    with pytest.raises(error, match="batch_shape"):
        belief.Frame(["a", "b"]).vacuous(shape)
