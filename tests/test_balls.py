"""Ball finding (Hough on a channel that keeps dark blue balls) and mean colour."""

import cv2
import numpy as np
import pandas as pd
import pytest

from nao_fusion.core import colours
from nao_fusion.sim import cameras, lighting, scenes
from nao_fusion.vision import balls as vb
from nao_fusion.vision import find_balls, mean_colour

BEIGE = (150, 140, 120)
DARK_BLUE = (20, 40, 120)


def _synthetic(noise=4.0, seed=0):
    rng = np.random.default_rng(seed)
    img = np.zeros((240, 320, 3), np.float32) + BEIGE
    img += rng.normal(0, noise, img.shape)
    img = np.clip(img, 0, 255).astype(np.uint8)
    discs = [
        ((80, 120), 25, DARK_BLUE),
        ((170, 90), 18, (200, 30, 30)),
        ((250, 160), 30, (40, 160, 60)),
    ]
    for (x, y), r, rgb in discs:
        cv2.circle(img, (x, y), r, rgb, -1, lineType=cv2.LINE_AA)
    return img, discs


def test_find_balls_finds_every_disc_including_dark_blue():
    img, discs = _synthetic()
    det = find_balls(img)
    assert isinstance(det, vb.Detections) and len(det) == 3
    match = vb.match_detections(det, [d[0] for d in discs], [d[1] for d in discs])
    assert np.all(match >= 0)
    for k, ((x, y), r, _) in enumerate(discs):
        ball = det[match[k]]
        assert abs(ball.x - x) < 1.5 and abs(ball.y - y) < 1.5 and abs(ball.r - r) < 2.0
    assert [tuple(b) for b in det] == [tuple(det[i]) for i in range(len(det))]


def test_grey_hides_dark_blue_but_saturation_does_not():
    # a dark brown floor with the same luma as the dark blue ball (≈ 45 grey levels)
    img = np.full((240, 320, 3), (55, 45, 35), np.uint8)
    (x, y), r = (160, 120), 25
    cv2.circle(img, (x, y), r, DARK_BLUE, -1, lineType=cv2.LINE_AA)
    yy, xx = np.mgrid[: img.shape[0], : img.shape[1]]
    dist = np.hypot(xx - x, yy - y)
    inside, ring = dist < 0.7 * r, (dist > 1.3 * r) & (dist < 1.8 * r)
    contrast = {}
    for ch in ("grey", "saturation"):
        c = vb.detection_channel(img, ch).astype(float)
        contrast[ch] = abs(c[inside].mean() - c[ring].mean())
    assert contrast["saturation"] > 10 * contrast["grey"]
    assert len(find_balls(img, channel="grey")) == 0
    assert len(find_balls(img)) == 1


def test_bgr_order_gives_the_same_circles():
    img, _ = _synthetic()
    a = find_balls(img)
    b = find_balls(np.ascontiguousarray(img[..., ::-1]), order="bgr")
    np.testing.assert_allclose(a.centres, b.centres)


def test_no_ball_is_an_empty_result_not_an_error():
    img = np.full((120, 160, 3), BEIGE, np.uint8)
    det = find_balls(img)
    assert len(det) == 0 and det.centres.shape == (0, 2)


def test_find_balls_on_a_rendered_nao_frame():
    scene = scenes.Scene(
        balls=(
            scenes.Ball("blue", (1.5, 0.3)),
            scenes.Ball("brown", (1.6, 0.0)),
            scenes.Ball("cyan", (1.4, -0.3)),
        ),
        lighting=lighting.LIGHTINGS["daylight"],
    )
    frame = scenes.render(scene, cameras.NAO_TOP.looking_at(scenes.scene_centroid(scene)), 3)
    det = find_balls(frame.image)
    t = frame.truth
    match = vb.match_detections(det, t[["centre_x", "centre_y"]], t["radius_px"])
    assert np.all(match >= 0) and len(det) == 3
    # the mean hue of the blue ball lies in the blue band (220–260°, published partition, docs/design.md §9 (D9))
    h, s, _ = mean_colour(frame.image, det[match[0]], "hsv")
    assert 200 < h < 260 and s > 0.3


def test_mean_hue_is_circular_and_weighted_by_saturation():
    img = np.zeros((60, 60, 3), np.uint8)
    img[:, :30] = (250, 0, 42)  # H ≈ 349.9°
    img[:, 30:] = (250, 42, 0)  # H ≈ 10.1°
    h, s, v = mean_colour(img, (29.5, 29.5, 25), "hsv", highlight_quantile=0)
    assert min(h, 360 - h) < 0.5 and s == pytest.approx(1.0) and v == pytest.approx(250 / 255)
    # grey pixels (S = 0) do not pull the hue
    img[:, 30:] = (120, 120, 120)
    h, _, _ = mean_colour(img, (29.5, 29.5, 25), "hsv", highlight_quantile=0)
    assert h == pytest.approx(colours.to_hsv(np.array([[250, 0, 42]], np.uint8))[0, 0], abs=1e-6)


def test_mean_colour_excludes_highlights_and_rim():
    img = np.full((100, 100, 3), BEIGE, np.uint8)
    cv2.circle(img, (50, 50), 30, (200, 30, 30), -1)
    cv2.circle(img, (42, 42), 5, (255, 250, 250), -1)  # specular highlight
    pure_hsv = colours.to_hsv(np.array([[200, 30, 30]], np.uint8))[0]
    pure_lab = colours.to_lab(np.array([[200, 30, 30]], np.uint8))[0]
    # a circle 10 % too large: the inner 80 % still lies on the ball
    hsv = mean_colour(img, (50, 50, 33), "hsv")
    lab = mean_colour(img, (50, 50, 33), "lab")
    np.testing.assert_allclose(hsv, pure_hsv, atol=1e-6)
    np.testing.assert_allclose(lab, pure_lab, atol=1e-6)
    # without the exclusions the mean is pulled towards white and beige
    raw = mean_colour(img, (50, 50, 33), "hsv", inner=1.0, highlight_quantile=0)
    assert raw[1] < pure_hsv[1] - 0.05


def test_mean_colours_batches_detections():
    img, _ = _synthetic(noise=0)
    det = find_balls(img)
    out = vb.mean_colours(img, det, "lab")
    assert out.shape == (3, 3)
    assert vb.mean_colours(img, [], "hsv").shape == (0, 3)


def test_match_detections_is_one_to_one():
    det = vb.Detections(np.array([[10.0, 10.0], [11.0, 10.0], [50.0, 50.0]]), np.array([5.0, 5, 5]))
    m = vb.match_detections(det, [[10, 10], [10.5, 10], [90, 90]], [5, 5, 5])
    assert m[2] == -1 and sorted(m[:2]) == [0, 1]
    too_big = vb.Detections(np.array([[10.0, 10.0]]), np.array([12.0]))
    assert vb.match_detections(too_big, [[10, 10]], [5])[0] == -1


def test_detection_rates_per_group():
    frames = pd.DataFrame(
        {
            "camera": ["nao", "nao", "ip"],
            "lighting": ["d", "d", "d"],
            "n_visible": [3, 3, 3],
            "n_detections": [3, 4, 0],
            "n_matched": [3, 2, 0],
        }
    )
    r = vb.detection_rates(frames)
    nao = r[r.camera == "nao"].iloc[0]
    assert nao.recall == pytest.approx(5 / 6) and nao.precision == pytest.approx(5 / 7)
    ip = r[r.camera == "ip"].iloc[0]
    assert ip.recall == 0 and np.isnan(ip.precision)
    overall = vb.detection_rates(frames, by=())
    assert overall.recall.iloc[0] == pytest.approx(5 / 9)
    with pytest.raises(ValueError, match="frames: missing column"):
        vb.detection_rates(frames.drop(columns="n_matched"))


def test_bad_input_is_named():
    img, _ = _synthetic()
    with pytest.raises(ValueError, match="image: expected an \\(H, W, 3\\)"):
        find_balls(img[..., 0])
    with pytest.raises(ValueError, match="image: expected dtype uint8"):
        find_balls(img.astype(np.float32))
    with pytest.raises(ValueError, match="unknown Hough parameter"):
        find_balls(img, threshold=3)
    with pytest.raises(ValueError, match="channel: expected one of"):
        find_balls(img, channel="hue")
    with pytest.raises(ValueError, match="space: expected 'hsv' or 'lab'"):
        mean_colour(img, (50, 50, 10), "rgb")
    with pytest.raises(ValueError, match="lies outside"):
        mean_colour(img, (1000, 50, 10))
    with pytest.raises(ValueError, match="ball: expected finite"):
        mean_colour(img, (50, 50, -1))
    # a radius whose square overflows a float (found by tests/test_robustness_properties.py)
    with pytest.raises(ValueError, match="ball: expected \\|x\\|, \\|y\\| and r at most"):
        mean_colour(img[:1, :1], (0.0, 0.0, 1.6759759912428246e154))
    with pytest.raises(TypeError, match="ball: expected"):
        mean_colour(img, "ball")


def test_saturation_channel_is_the_formula_exactly():
    # S·255 = round((max − min)·255 / max), float32 arithmetic, for every pixel
    rng = np.random.default_rng(7)
    img = rng.integers(0, 256, (97, 131, 3), dtype=np.uint8)
    mx, mn = img.max(axis=2), img.min(axis=2)
    expected = np.round((mx - mn).astype(np.float32) * 255.0 / np.maximum(mx, 1).astype(np.float32))
    np.testing.assert_array_equal(
        vb.detection_channel(img, "saturation"), expected.astype(np.uint8)
    )
    np.testing.assert_array_equal(vb.detection_channel(img, "chroma"), mx - mn)
    np.testing.assert_array_equal(vb.detection_channel(img, "value"), mx)
    # and on every (max, min) pair of uint8 values: a (max, min, min) pixel for each
    hi, lo = np.meshgrid(np.arange(256), np.arange(256), indexing="ij")
    keep = lo <= hi
    hi, lo = hi[keep], lo[keep]
    pixels = np.stack([hi, lo, lo], axis=-1).astype(np.uint8)[None]
    got = vb.detection_channel(pixels, "saturation")[0]
    np.testing.assert_array_equal(got, vb._saturation_lut()[hi, hi - lo])
