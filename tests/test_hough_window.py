"""vision.hough_window.find_ball_near: the whole image's nearest circle, from a window."""

import cv2
import numpy as np
import pytest

from nao_fusion.data import registry as datasets
from nao_fusion.vision import balls as vb
from nao_fusion.vision import hough_window as hw


def _nearest(image, hint, **params):
    """The reference: the whole image's find_balls, the circle nearest to the hint."""
    found = vb.find_balls(image, **params)
    if not len(found):
        return None
    return found[int(np.argmin(np.sum((found.centres - np.asarray(hint)) ** 2, axis=1)))]


def test_every_ball_of_the_quick_set_is_the_whole_image_s():
    table = datasets.load_table("balls_quick")
    rng = np.random.default_rng(0)
    used = total = 0
    for name, rows in table.groupby("image", sort=True):
        image = datasets.load_image("balls_quick", name)
        found = vb.find_balls(image)
        for x, y in rows[["true_x", "true_y"]].to_numpy(float):
            for hint in ((x, y), (x + rng.normal(0, 6), y + rng.normal(0, 6))):
                result = hw.find_ball_near(image, hint)
                k = int(np.argmin(np.sum((found.centres - np.asarray(hint)) ** 2, axis=1)))
                assert result.ball == found[k], (name, hint)
                used += result.window is not None
                total += 1
    assert used >= 0.8 * total  # the window is the rule, the whole image the exception


def _scene(rng, shape=(480, 640)):
    """A grey room with saturated discs, saturated bars (long edges) and noise."""
    h, w = shape
    img = np.full((h, w, 3), 120, np.uint8)
    img[: rng.integers(60, 200)] = (150, 148, 140)  # a wall above a floor
    for _ in range(rng.integers(0, 4)):  # long saturated bars crossing the frame
        x = int(rng.integers(0, w))
        cv2.line(img, (x, 0), (int(rng.integers(0, w)), h - 1), (40, 200, 60), 3)
    for _ in range(rng.integers(1, 10)):
        colour = tuple(int(c) for c in rng.integers(0, 256, 3))
        centre = (int(rng.integers(0, w)), int(rng.integers(0, h)))
        cv2.circle(img, centre, int(rng.integers(5, 60)), colour, -1)
    noise = rng.normal(0, 4, img.shape)
    return np.clip(img + noise, 0, 255).astype(np.uint8)


@pytest.mark.parametrize("seed", range(12))
def test_random_scenes_and_hints_give_the_whole_image_s_circle(seed):
    rng = np.random.default_rng(seed)
    image = _scene(rng)
    found = vb.find_balls(image)
    hints = [(rng.uniform(-50, 690), rng.uniform(-50, 530)) for _ in range(4)]
    hints += [tuple(c + rng.normal(0, 3, 2)) for c in found.centres[:4]]
    for hint in hints:
        assert hw.find_ball_near(image, hint).ball == _nearest(image, hint), hint


def test_other_hough_parameters_and_orders():
    rng = np.random.default_rng(5)
    image = _scene(rng)
    bgr = np.ascontiguousarray(image[..., ::-1])
    params = {"param2": 0.75, "max_radius": 60, "min_dist": 12.0}
    found = vb.find_balls(image, **params)
    for c in found.centres[:3]:
        hint = tuple(c + 2.0)
        near = hw.find_ball_near(image, hint, **params)
        assert near.ball == _nearest(image, hint, **params)
        assert hw.find_ball_near(bgr, hint, order="bgr", **params).ball == near.ball


def test_the_window_is_used_on_a_ball_and_the_whole_image_otherwise():
    img = np.full((480, 640, 3), 128, np.uint8)
    cv2.circle(img, (320, 240), 20, (200, 30, 30), -1)
    result = hw.find_ball_near(img, (322, 238))
    assert result.window is not None and [round(v) for v in result.ball] == [320, 240, 20]
    x0, y0, x1, y1 = result.window
    assert (x1 - x0) * (y1 - y0) < 0.5 * 640 * 480
    # no ball near the hint: the whole image is searched (and gives its nearest circle)
    far = hw.find_ball_near(img, (20, 20))
    assert far.window is None and far.ball == result.ball
    # dp ≠ 1, and an image smaller than the window: the whole image
    assert hw.find_ball_near(img, (320, 240), dp=2.0).window is None
    small = np.ascontiguousarray(img[200:290, 270:370])
    assert hw.find_ball_near(small, (50, 40)).window is None
    assert hw.find_ball_near(np.zeros_like(img), (5, 5)).ball is None


def test_the_frame_s_edges_are_those_the_hough_transform_uses():
    """A crop holding every edge with room to spare gives the same circles, shifted."""
    image = datasets.load_image("balls_quick", datasets.load_table("balls_quick")["image"][0])
    p = vb.check_hough_params({})
    chan = vb.hough_input(image, p)
    edges = hw.canny_edges(chan, p["param1"])
    ys, xs = np.nonzero(edges)
    m = int(hw.influence_radius(p)) + 4
    x0, y0 = max(xs.min() - m, 0), max(ys.min() - m, 0)
    x1, y1 = min(xs.max() + m + 1, chan.shape[1]), min(ys.max() + m + 1, chan.shape[0])
    part = np.ascontiguousarray(chan[y0:y1, x0:x1])
    np.testing.assert_array_equal(
        hw.canny_edges(part, p["param1"])[2:-2, 2:-2], edges[y0:y1, x0:x1][2:-2, 2:-2]
    )
    a, b = vb.hough_circles(chan, p), vb.hough_circles(part, p, offset=(x0, y0))
    np.testing.assert_array_equal(a.centres, b.centres)
    np.testing.assert_array_equal(a.radii, b.radii)


def test_influence_radius_grows_with_the_circle_and_is_bounded():
    p = vb.check_hough_params({})
    small, big = hw.influence_radius(p, 10), hw.influence_radius(p, 60)
    assert small < hw.influence_radius(p, hw.WINDOW_RADIUS_PX) < big <= hw.influence_radius(p)
    assert hw.influence_radius(p, 500) == hw.influence_radius(p)
    assert hw.influence_radius(p) > p["max_radius"] + hw.MERGE_HOPS * 0.2 * p["max_radius"]


@pytest.mark.parametrize(
    ("near", "error"),
    [((1.0,), ValueError), ((np.nan, 2.0), ValueError), ("centre", TypeError), (None, ValueError)],
)
def test_a_bad_hint_raises_a_typed_error_naming_it(near, error):
    with pytest.raises(error, match="near"):
        hw.find_ball_near(np.zeros((50, 50, 3), np.uint8), near)


def test_a_bad_image_or_parameter_raises_like_find_balls():
    with pytest.raises(ValueError, match="image"):
        hw.find_ball_near(np.zeros((50, 50), np.uint8), (1, 1))
    with pytest.raises(ValueError, match="param2"):
        hw.find_ball_near(np.zeros((50, 50, 3), np.uint8), (1, 1), param2=2.0)
