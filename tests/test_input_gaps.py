"""Inputs that used to crash deep inside numpy or OpenCV, or were accepted and misread.

Each now gives a typed error naming the argument and what was expected: an empty image and
bad Hough values in find_balls, a string or bool reliability, ε = True, y outside the
colour scale, rule-base TOML values of the wrong type, normals that are not unit vectors.
"""

from __future__ import annotations

import numpy as np
import pytest

from nao_fusion.core import belief, masses, rulebases, threshold
from nao_fusion.vision import balls as vb
from nao_fusion.vision.shot import shot352

IMAGE = np.full((60, 80, 3), 128, np.uint8)


@pytest.mark.parametrize(
    ("image", "params", "exc", "match"),
    [
        (np.zeros((0, 0, 3), np.uint8), {}, ValueError, "image: expected at least one pixel"),
        (np.zeros((0, 5, 3), np.uint8), {}, ValueError, "image: expected at least one pixel"),
        (IMAGE, {"dp": 0}, ValueError, r"dp: expected a finite number in \(0"),
        (IMAGE, {"param1": -1.0}, ValueError, "param1"),
        (IMAGE, {"param2": 2.0}, ValueError, "param2"),
        (IMAGE, {"param2": 1.0}, ValueError, "param2"),
        (IMAGE, {"min_dist": 0}, ValueError, "min_dist"),
        (IMAGE, {"blur": float("nan")}, ValueError, "blur: expected a finite number"),
        (IMAGE, {"blur": -1.0}, ValueError, "blur"),
        (IMAGE, {"min_radius": 50, "max_radius": 10}, ValueError, "min_radius ≤ max_radius"),
        (IMAGE, {"max_radius": 10**12}, ValueError, "max_radius: expected pixels"),
        (IMAGE, {"max_radius": 1e12}, ValueError, "max_radius: expected pixels"),
        (IMAGE, {"max_radius": 7.5}, TypeError, "max_radius: expected a whole number"),
        (IMAGE, {"min_radius": True}, TypeError, "min_radius"),
        (IMAGE, {"dp": "1"}, TypeError, "dp: expected a number"),
        (IMAGE, {"channel": 3}, ValueError, "channel: expected one of"),
        (IMAGE, {"radius": 3}, ValueError, "unknown Hough parameter"),
    ],
)
def test_find_balls_names_the_bad_argument(image, params, exc, match):
    with pytest.raises(exc, match=match):
        vb.find_balls(image, **params)


def test_find_balls_still_accepts_integral_floats_and_tiny_images():
    assert len(vb.find_balls(IMAGE, min_radius=4.0, max_radius=80.0)) == 0
    assert len(vb.find_balls(np.zeros((1, 1, 3), np.uint8))) == 0


def test_discount_refuses_a_string_or_bool_reliability():
    m = masses.from_fuzzy_output(4.2, 0.3)
    for bad in ("0.5", b"0.5", True, [0.5, "x"], None):
        with pytest.raises(TypeError, match="reliability: expected a number"):
            belief.discount(m, bad)
    assert belief.discount(m, np.float32(0.5)).allclose(belief.discount(m, 0.5))


def test_eps_must_be_a_number_not_a_bool():
    for bad in (True, False, "0.3", None):
        with pytest.raises(TypeError, match="eps: expected a number"):
            masses.from_fuzzy_output(4.2, bad)
        with pytest.raises(TypeError, match="eps: expected a number"):
            threshold.decide(4.2, bad)


@pytest.mark.parametrize("y", [42.0, -3.0, 0.49, 9.51, [4.0, 42.0]])
def test_y_outside_the_colour_scale_is_refused_not_wrapped(y):
    for func in (masses.from_fuzzy_output, threshold.decide):
        with pytest.raises(ValueError, match=r"y: expected Sugeno outputs in \[0.5, 9.5\]"):
            func(y, 0.3)
    with pytest.raises(ValueError, match="y: expected Sugeno outputs"):
        masses.output_memberships(y)


def test_y_of_the_wrong_type_is_a_type_error():
    for bad in ("4.2", [True], np.array(["a"]), [[1.0], [2.0, 3.0]]):
        with pytest.raises(TypeError, match="y: expected"):
            threshold.decide(bad, 0.3)
    *_, certain = threshold.decide([0.5, 9.5, np.nan], 0.5)  # the ends are valid
    assert certain.tolist() == [True, True, False]


RULE_BASE = """
[system]
name = "tiny"
space = "hsv"

[[variables]]
name = "H"
unit = "degree"
range = [0, 360]
circular = true
period = 360
terms.red = ["circular_trapezoid", 330, 345, 5, 15]
terms.green = ["circular_trapezoid", 65, 80, 150, 168]

[[variables]]
name = "S"
range = [0, 1]
terms.high = ["trapezoid", 0.4, 0.6, 1, 1]

[rules]
lines = ["H is red and S is high -> red", "H is green and S is high -> green"]
"""


@pytest.mark.parametrize(
    ("old", "new", "match"),
    [
        ("period = 360", "period = 0", r"variable 'H': period: expected a finite number > 0"),
        ("period = 360", 'period = "360"', "period: expected a finite number > 0"),
        ("range = [0, 360]", 'range = "0-360"', r"variable 'H': range: expected \[low, high\]"),
        ("range = [0, 360]", "range = [360, 0]", "range: expected"),
        ("range = [0, 1]", "range = [0]", r"variable 'S': range"),
        ("circular = true", 'circular = "false"', "circular: expected true or false"),
        ('unit = "degree"', "unit = 3", "unit: expected a string"),
        ('name = "S"', 'name = ""', "name: expected a non-empty string"),
        ('name = "S"', 'name = "S"\nrnage = [0, 1]', r"unknown keys \['rnage'\]"),
        ("0.4, 0.6, 1, 1]", '"0.4", 0.6, 1, 1]', "breakpoints \\(numbers\\)"),
        ('space = "hsv"', "space = 1", r"\[system\] space: expected a string"),
        ('space = "hsv"', 'space = "hsv"\nperiod = 0', r"\[system\] period"),
    ],
)
def test_rule_base_values_of_the_wrong_type_name_the_file_and_key(old, new, match):
    assert old in RULE_BASE
    with pytest.raises(ValueError, match=match) as err:
        rulebases.loads(RULE_BASE.replace(old, new, 1), source="tiny.toml")
    assert "tiny.toml" in str(err.value)
    assert rulebases.loads(RULE_BASE, source="tiny.toml").variable("H").circular is True


@pytest.mark.parametrize(("scale", "match"), [(0.0, "length 0"), (1000.0, "length 1000")])
def test_shot352_refuses_normals_that_are_not_unit(scale, match):
    rng = np.random.default_rng(0)
    points = rng.random((30, 3))
    normals = np.tile([0.0, 0.0, 1.0], (30, 1))
    normals[7] *= scale
    with pytest.raises(ValueError, match=f"normals must be unit vectors.*row 7 has {match}"):
        shot352(points, normals, [0], 0.5)
    # (a row of NaN still means "no normal": tests/test_shot.py, test_nan_normals_are_skipped)
