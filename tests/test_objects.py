"""Tests of nao_fusion.sim.objects: object set, prints, meshes, rendered views, view plan."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from nao_fusion.sim import objects as ob
from nao_fusion.studies.object_features import RecognitionConfig, features_2d


def _view(obj: str, yaw: float = 30.0, seed: int = 5, lighting: str = "daylight") -> ob.ObjectView:
    return ob.ObjectView("t", "test", obj, yaw, 0.7, lighting, seed)


@pytest.fixture(scope="module")
def renders():
    names = ("cube_letters", "cube_dots", "ball_letters", "cube_plain", "duck_plain")
    return {n: ob.render_view(_view(n)) for n in names}


def test_object_set_is_two_shape_by_print_grids_and_a_plain_pair():
    tab = ob.object_table()
    assert len(tab) == 10 and tab.object.is_unique
    assert tab.object.tolist() == [o.name for o in ob.OBJECTS]
    assert tab.group.value_counts().to_dict() == {"grid 1": 4, "grid 2": 4, "plain pair": 2}
    plain = tab[tab.surface == "plain"]
    assert plain.object.tolist() == ["cube_plain", "duck_plain"] and (plain.print == ob.PLAIN).all()
    assert (tab[tab.surface == "textured"].print != ob.PLAIN).all()
    by_name = tab.set_index("object")
    for row in tab.itertuples():
        same_shape = row.same_shape.split(", ")
        same_print = row.same_print.split(", ")
        assert len(same_print) == 1  # one same-print (or same-paint) partner each
        assert len(same_shape) == (2 if row.shape in ob.PLAIN_PAIR[0] else 1)
        for partner in same_shape:
            assert by_name.loc[partner, "shape"] == row.shape
            assert by_name.loc[partner, "print"] != row.print
        assert by_name.loc[same_print[0], "print"] == row.print
        assert by_name.loc[same_print[0], "shape"] != row.shape


def test_print_texture_is_deterministic_and_tileable():
    a = ob.print_texture("letters")
    np.testing.assert_array_equal(a, ob.print_texture("letters"))
    assert a.shape == (512, 512, 3) and a.dtype == np.uint8
    # motifs never cross the tile border: left/right and top/bottom edges are background
    for edge in (a[:, :2], a[:, -2:], a[:2], a[-2:]):
        assert edge.std(axis=(0, 1)).max() < 12
    assert not np.array_equal(a, ob.print_texture("dots"))
    with pytest.raises(ValueError, match="name: expected one of"):
        ob.print_texture("plaid")


def test_plain_paint_is_one_colour():
    p = ob.print_texture(ob.PLAIN)
    assert p.shape == (512, 512, 3) and p.dtype == np.uint8
    assert (p == p[0, 0]).all()  # no motif, no grain
    assert ob.print_png(ob.PLAIN).exists()


@pytest.mark.parametrize("shape", sorted(ob.SHAPES))
def test_object_mesh_has_the_stated_size_and_stands_on_the_floor(shape):
    text = ob.object_mesh(shape).read_text().splitlines()
    v = np.array([[float(x) for x in ln.split()[1:4]] for ln in text if ln.startswith("v ")])
    np.testing.assert_allclose(v.max(0) - v.min(0), ob.SHAPES[shape].size_m, atol=1e-5)
    assert abs(v[:, 2].min()) < 1e-6
    np.testing.assert_allclose(v[:, :2].max(0) + v[:, :2].min(0), 0, atol=1e-5)
    assert any(ln.startswith("vt ") for ln in text)


def test_render_is_deterministic(renders):
    again = ob.render_view(_view("cube_letters"))
    first = renders["cube_letters"]
    for cam in ("nao", "ip", "xtion"):
        for key in first[cam]:
            h1 = hashlib.sha256(first[cam][key].tobytes()).hexdigest()
            assert h1 == hashlib.sha256(again[cam][key].tobytes()).hexdigest(), (cam, key)
    assert "depth_mm" in first["xtion"] and "depth_mm" not in first["nao"]
    for cam in ("nao", "ip", "xtion"):
        assert first[cam]["mask"].sum() > 1500  # the object is well in view


def test_same_shape_pair_is_confusable_in_3d_not_in_2d(renders):
    a, b = renders["cube_letters"], renders["cube_dots"]
    # identical geometry: same mask, depth equal up to the sensor noise (a few mm at 0.9 m;
    # the noise draws differ because the RGB pipeline consumes the generator differently)
    np.testing.assert_array_equal(a["xtion"]["mask"], b["xtion"]["mask"])
    da, db = a["xtion"]["depth_mm"].astype(int), b["xtion"]["depth_mm"].astype(int)
    m = a["xtion"]["mask"] & (da > 0) & (db > 0)
    assert np.median(np.abs(da - db)[m]) <= 3
    dc = renders["ball_letters"]["xtion"]["depth_mm"].astype(int)
    m2 = m & renders["ball_letters"]["xtion"]["mask"] & (dc > 0)
    assert np.mean(np.abs(da - dc)[m2]) > 3 * np.mean(np.abs(da - db)[m2])
    # different prints: the object's pixels differ strongly
    mask = a["nao"]["mask"]
    diff = np.abs(a["nao"]["rgb"].astype(int) - b["nao"]["rgb"].astype(int))[mask].mean()
    assert diff > 20


def test_same_print_pair_is_confusable_in_2d_not_in_3d(renders):
    a, b = renders["cube_letters"], renders["ball_letters"]

    # same print: the colour histograms of the object's pixels agree
    def hist(r):
        px = r["nao"]["rgb"][r["nao"]["mask"]] // 32
        h = np.bincount((px[:, 0] * 64 + px[:, 1] * 8 + px[:, 2]).astype(int), minlength=512)
        return h / h.sum()

    same = np.minimum(hist(a), hist(b)).sum()
    other = np.minimum(hist(b), hist(ob.render_view(_view("ball_dots")))).sum()
    assert same > 0.4 and same > other + 0.1
    # different shapes: the depth silhouettes differ
    ma, mb = a["xtion"]["mask"], b["xtion"]["mask"]
    iou = (ma & mb).sum() / (ma | mb).sum()
    assert iou < 0.8


def test_plain_pair_gives_2d_nothing_to_match_and_3d_two_shapes(renders):
    cfg = RecognitionConfig()
    printed, plain = renders["cube_letters"], renders["cube_plain"]
    for cam in ("nao", "ip"):
        n_printed = len(features_2d(printed[cam]["rgb"], printed[cam]["mask"], cfg))
        n_plain = len(features_2d(plain[cam]["rgb"], plain[cam]["mask"], cfg))
        assert n_printed > 40 and n_plain <= 10 and n_plain < n_printed / 5, (cam, n_plain)
    # the same geometry as the printed cube (only the surface differs) ...
    np.testing.assert_array_equal(printed["xtion"]["mask"], plain["xtion"]["mask"])
    # ... the same paint as the plain duck: the object's pixels share one colour
    duck = renders["duck_plain"]
    med = [np.median(r["nao"]["rgb"][r["nao"]["mask"]], axis=0) for r in (plain, duck)]
    assert np.abs(med[0] - med[1]).max() < 25
    # ... and a different shape from it in depth
    ma, mb = plain["xtion"]["mask"], duck["xtion"]["mask"]
    assert (ma & mb).sum() / (ma | mb).sum() < 0.8


def test_view_plan_turns_test_objects_away_from_learned_yaws():
    plan = ob.view_plan(n_learn_yaws=4, n_test_per_object=5, min_yaw_gap_deg=15, seed=3)
    assert (plan.split == "learn").sum() == 40 and (plan.split == "test").sum() == 50
    test = plan[plan.split == "test"]
    assert (test.yaw_gap_deg >= 15).all()
    assert test.distance_m.between(0.6, 0.85).all()
    assert plan.view_id.is_unique and plan.seed.is_unique
    again = ob.view_plan(n_learn_yaws=4, n_test_per_object=5, min_yaw_gap_deg=15, seed=3)
    assert plan.equals(again)
    assert not plan.equals(ob.view_plan(n_learn_yaws=4, n_test_per_object=5, seed=4))


def test_view_plan_draws_blur_for_test_views_only_without_moving_other_draws():
    kw = dict(n_learn_yaws=4, n_test_per_object=40, seed=3)
    sharp = ob.view_plan(**kw)
    blurred = ob.view_plan(test_blur_px=(0.0, 4.0, 8.0), **kw)
    assert (sharp.blur_px == 0).all()
    assert (blurred[blurred.split == "learn"].blur_px == 0).all()
    test = blurred[blurred.split == "test"]
    assert set(test.blur_px) == {0.0, 4.0, 8.0}
    # the blurs come from their own stream: yaws, distances, lightings, seeds unchanged
    assert sharp.drop(columns="blur_px").equals(blurred.drop(columns="blur_px"))


def test_motion_blur_spreads_an_edge_and_keeps_the_light():
    from nao_fusion.sim.scenes import motion_blur

    img = np.zeros((3, 21, 3), np.float32)
    img[:, 10] = 1.0
    out = motion_blur(img, 5.0)
    np.testing.assert_allclose(out.sum(axis=1), img.sum(axis=1), rtol=1e-6)
    assert (out[1, :, 0] > 0).sum() == 5 and out[1, 10, 0] == pytest.approx(0.2)
    half = motion_blur(img, 4.0)  # four pixels: two whole, two halves at the ends
    assert (half[1, :, 0] > 0).sum() == 5 and half[1, 8, 0] == pytest.approx(0.125)
    assert motion_blur(img, 1.0) is not None and np.array_equal(motion_blur(img, 0.0), img)
    with pytest.raises(ValueError, match="length_px: expected a finite length"):
        motion_blur(img, -1.0)


def test_view_plan_errors():
    with pytest.raises(ValueError, match="test_blur_px: expected a non-empty list"):
        ob.view_plan(test_blur_px=(-1.0,))
    with pytest.raises(ValueError, match="min_yaw_gap_deg"):
        ob.view_plan(n_learn_yaws=6, min_yaw_gap_deg=40)
    with pytest.raises(ValueError, match="test_lightings: unknown lighting"):
        ob.view_plan(test_lightings=("moonlight",))
    with pytest.raises(ValueError, match="object: expected one of"):
        ob.view_plan(objects=("teapot",))
    with pytest.raises(ValueError, match="test_distance_m"):
        ob.view_plan(test_distance_m=(0.1, 0.5))
    with pytest.raises(ValueError, match="lighting: expected one of"):
        ob.object_scene(_view("cube_dots", lighting="candle"))
