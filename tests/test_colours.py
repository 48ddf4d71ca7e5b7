"""Tests of nao_fusion.core.colours: units, batches, dtype traps, round trips, references."""

import colorsys

import cv2
import numpy as np
import pytest
from skimage import color as skcolor

from nao_fusion.core import colours


def test_scale_is_list_order_with_blue_one():
    assert colours.COLOURS[0] == "blue" and colours.SCALE["blue"] == 1  # thesis Table 2.3
    assert [colours.SCALE[c] for c in colours.COLOURS] == list(range(1, 10))
    assert colours.colour_index("cyan") == 8


def test_colour_index_rejects_unknown():
    with pytest.raises(ValueError, match="expected one of"):
        colours.colour_index("magenta")


def test_circular_distance_wraps_cyan_to_blue():
    assert colours.circular_scale_distance(9.0, 1.0) == pytest.approx(1.0)
    assert colours.circular_scale_distance(0.6, 9.4) == pytest.approx(0.2)
    assert colours.circular_scale_distance(4.0, 5.5) == pytest.approx(1.5)


def test_hsv_units_against_colorsys():
    rng = np.random.default_rng(0)
    rgb = rng.random((200, 3))
    hsv = colours.to_hsv(rgb)
    ref = np.array([colorsys.rgb_to_hsv(*px) for px in rgb])
    ref[:, 0] *= 360.0
    np.testing.assert_allclose(hsv, ref, atol=1e-9)
    assert hsv[:, 0].min() >= 0 and hsv[:, 0].max() < 360


def _skimage_hsv_degrees(rgb):
    hsv = skcolor.rgb2hsv(np.asarray(rgb, dtype=np.float64).reshape(-1, 1, 3)).reshape(-1, 3)
    hsv[:, 0] = np.mod(hsv[:, 0] * 360.0, 360.0)
    return hsv


def test_hsv_is_scikit_image_bit_for_bit():
    """to_hsv does scikit-image's arithmetic without its boolean indexing: the same bits."""
    rng = np.random.default_rng(3)
    levels = np.arange(256, dtype=np.uint8)
    sub = np.stack(np.meshgrid(levels[::5], levels, levels[::3], indexing="ij"), -1)
    for rgb8 in (sub.reshape(-1, 3), rng.integers(0, 256, (100_000, 3), dtype=np.uint8)):
        np.testing.assert_array_equal(colours.to_hsv(rgb8), _skimage_hsv_degrees(rgb8 / 255.0))
    rgb = rng.random((20_000, 3))
    rgb[::3, 1] = rgb[::3, 0]  # ties between channels: blue over green over red
    rgb[::5, 2] = rgb[::5, 1]
    rgb[::7] = 0.25  # greys
    np.testing.assert_array_equal(colours.to_hsv(rgb), _skimage_hsv_degrees(rgb))


def test_hsv_agrees_with_opencv_float_and_uint8_full_hue():
    rng = np.random.default_rng(1)
    rgb8 = rng.integers(0, 256, (50, 3), dtype=np.uint8)
    ours = colours.to_hsv(rgb8)
    cv_float = cv2.cvtColor((rgb8 / 255.0).astype(np.float32)[None], cv2.COLOR_RGB2HSV)[0]
    np.testing.assert_allclose(ours, cv_float, atol=1e-3)
    # OpenCV's uint8 HSV halves hue: the trap our degrees avoid.
    cv_half = cv2.cvtColor(rgb8[None], cv2.COLOR_RGB2HSV)[0][:, 0].astype(float)
    hue_diff = np.abs(((ours[:, 0] - 2 * cv_half) + 180) % 360 - 180)
    assert np.all(hue_diff[ours[:, 1] > 0.2] <= 2.5)


def test_lab_against_scikit_image_and_white_point():
    rng = np.random.default_rng(2)
    rgb = rng.random((4, 5, 3))
    np.testing.assert_allclose(colours.to_lab(rgb), skcolor.rgb2lab(rgb), atol=1e-9)
    white = colours.to_lab(np.ones(3))
    np.testing.assert_allclose(white, [100.0, 0.0, 0.0], atol=1e-2)  # sRGB matrix vs D65 rounding


@pytest.mark.parametrize("shape", [(3,), (7, 3), (2, 3, 3), (0, 3)])
def test_any_batch_shape(shape):
    rgb = np.full(shape, 0.5)
    assert colours.to_hsv(rgb).shape == shape
    assert colours.to_lab(rgb).shape == shape


def test_bgr_order():
    bgr = np.array([[0, 0, 255]], dtype=np.uint8)  # pure red in OpenCV order
    np.testing.assert_allclose(colours.to_hsv(bgr, order="bgr"), [[0.0, 1.0, 1.0]])


def test_round_trips():
    rng = np.random.default_rng(3)
    rgb = rng.random((100, 3))
    np.testing.assert_allclose(colours.from_hsv(colours.to_hsv(rgb)), rgb, atol=1e-9)
    np.testing.assert_allclose(colours.from_lab(colours.to_lab(rgb)), rgb, atol=1e-6)


def test_float_0_255_is_refused_not_clipped():
    with pytest.raises(ValueError, match=r"looks like 0–255"):
        colours.to_lab(np.array([[200.0, 10.0, 10.0]]))


@pytest.mark.parametrize(
    ("image", "message"),
    [
        (np.zeros((4, 4)), r"shape \(\.\.\., 3\)"),
        (np.zeros((2, 3), dtype=np.uint16), "dtype uint8"),
        (np.array([[np.nan, 0, 0]]), "NaN"),
        (np.array([[-0.5, 0, 0]]), r"\[0, 1\]"),
    ],
)
def test_bad_input_is_named(image, message):
    with pytest.raises(ValueError, match=message):
        colours.to_hsv(image)


def test_opencv8_units():
    np.testing.assert_allclose(colours.lab_to_opencv8([50.0, 0.0, -10.0]), [127.5, 128.0, 118.0])


def test_circular_median_hue_across_zero():
    # hues around red: the plain median of [350, 355, 5, 10, 20] would be 20°
    assert colours.circular_median_hue([350.0, 355.0, 5.0, 10.0, 20.0]) == pytest.approx(5.0)
    assert colours.circular_median_hue([100.0, 110.0, 120.0]) == pytest.approx(110.0)
    with pytest.raises(ValueError, match="at least one finite hue"):
        colours.circular_median_hue([])


def test_circular_mean_and_std_of_hue_across_zero():
    assert colours.circular_mean_hue([350.0, 10.0]) == pytest.approx(0.0, abs=1e-9)
    assert colours.circular_mean_hue([80.0, 100.0]) == pytest.approx(90.0)
    assert colours.circular_std_hue([42.0, 42.0, 42.0]) == 0.0
    # a circular spread, not a linear one: 350° and 10° are 20° apart, not 340°
    assert colours.circular_std_hue([350.0, 10.0]) == pytest.approx(
        colours.circular_std_hue([80.0, 100.0])
    )
    # small spreads agree with the linear standard deviation
    h = np.random.default_rng(0).normal(200.0, 3.0, 500)
    assert colours.circular_std_hue(h) == pytest.approx(np.std(h), rel=0.01)
    with pytest.raises(ValueError, match="h_deg"):
        colours.circular_std_hue([np.nan])
