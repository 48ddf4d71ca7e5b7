"""Scenes and rendering: determinism, ground truth from segmentation, depth, lights, meshes."""

import hashlib

import numpy as np
import pytest

from nao_fusion.sim import cameras, lighting, scenes
from nao_fusion.sim.scenes import Ball, Box, MeshObject, Scene


def _hash(a: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()


SCENE = Scene(
    balls=(Ball("blue", (1.5, 0.3)), Ball("red", (1.6, 0.0)), Ball("yellow", (1.4, -0.3))),
    lighting=lighting.LIGHTINGS["daylight"],
    distractors=(Box((3.0, -0.8)),),
)


@pytest.fixture(scope="module")
def rig_frames():
    return scenes.render_rig(SCENE, cameras.rig_chapter3(), 7)


def test_rendering_is_deterministic(rig_frames):
    again = scenes.render_rig(SCENE, cameras.rig_chapter3(), 7)
    for name, frame in rig_frames.items():
        assert _hash(frame.image) == _hash(again[name].image)
        assert _hash(frame.true_depth_m) == _hash(again[name].true_depth_m)
    other = scenes.render(SCENE, cameras.NAO_TOP, 8)
    assert _hash(other.image) != _hash(scenes.render(SCENE, cameras.NAO_TOP, 7).image)


def test_rig_seeds_do_not_depend_on_later_cameras(rig_frames):
    two = cameras.Rig("two", cameras.rig_chapter3().cameras[:2])
    frames = scenes.render_rig(SCENE, two, 7)
    assert _hash(frames["ip"].image) == _hash(rig_frames["ip"].image)


def test_all_cameras_see_every_ball(rig_frames):
    for frame in rig_frames.values():
        assert frame.image.shape == (480, 640, 3) and frame.image.dtype == np.uint8
        assert frame.truth["visible"].all()
        assert list(frame.truth["colour"]) == ["blue", "red", "yellow"]


def test_truth_centre_and_radius_agree_with_segmentation(rig_frames):
    for frame in rig_frames.values():
        for row in frame.truth.itertuples():
            ys, xs = np.nonzero(frame.ball_mask(row.ball))
            assert abs(xs.mean() - row.centre_x) < 0.5 and abs(ys.mean() - row.centre_y) < 0.5
            assert row.visible_px == xs.size
            assert 0.9 < row.visible_fraction < 1.15  # smooth round silhouette


def test_depth_in_metres_matches_geometry(rig_frames):
    frame = rig_frames["nao"]
    cam = frame.camera
    for row in frame.truth.itertuples():
        z = frame.true_depth_m[round(row.centre_y), round(row.centre_x)]
        # the ray through the centre hits the sphere at distance d − R along the ray
        expected = (row.distance_m - row.radius_m) * row.z_m / row.distance_m
        assert z == pytest.approx(expected, abs=0.01)
    # a floor pixel: ray–plane intersection
    v, u = 470, 320
    k = cam.intrinsics
    ray_cam = np.array([(u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0])
    ray_world = cam.pose.rotation().T @ ray_cam
    t = -cam.pose.position[2] / ray_world[2]
    assert frame.true_depth_m[v, u] == pytest.approx(t, rel=0.01)
    assert frame.depth_m is None


def test_xtion_frame_has_sensor_depth():
    frame = scenes.render(SCENE, cameras.rig_chapter4((1.5, 0.0, 0.05))["xtion"], 0)
    valid = frame.depth_m > 0
    assert 0.5 < valid.mean() < 1.0
    err = frame.depth_m[valid] - frame.true_depth_m[valid]
    assert np.median(np.abs(err)) < 0.02


def test_tungsten_makes_the_scene_warmer():
    warm = Scene(balls=SCENE.balls, lighting=lighting.LIGHTINGS["tungsten"])
    cool = Scene(balls=SCENE.balls, lighting=lighting.LIGHTINGS["daylight"])
    rw = scenes.raster(warm, cameras.NAO_TOP).radiance.reshape(-1, 3).mean(0)
    rc = scenes.raster(cool, cameras.NAO_TOP).radiance.reshape(-1, 3).mean(0)
    assert rw[0] / rw[2] > 3 * rc[0] / rc[2]


def test_light_colour_from_colour_science():
    import colour

    for t in (2700.0, 4000.0, 6500.0):
        rgb = lighting.light_rgb(t)
        xyz = colour.RGB_to_XYZ(rgb, colour.RGB_COLOURSPACES["sRGB"], apply_cctf_decoding=False)
        assert xyz[1] == pytest.approx(1.0, abs=1e-3)
        cct = colour.temperature.xy_to_CCT(colour.XYZ_to_xy(xyz), method="Hernandez 1999")
        assert cct == pytest.approx(t, rel=0.03)
    assert np.allclose(lighting.light_rgb(6500.0), 1.0, atol=0.05)
    with pytest.raises(ValueError, match="temperature_k: expected kelvin"):
        lighting.light_rgb(900)
    with pytest.raises(ValueError, match="strength: expected a positive"):
        lighting.Lighting(strength=0)


def test_sphere_mesh_is_smooth():
    text = scenes.sphere_obj().read_text()
    assert text.count("\nf ") + text.startswith("f ") >= 3000
    assert text.count("\nvn ") > 1000


def test_textures_are_deterministic_pngs():
    a = scenes.procedural_texture("parquet", (0.3, 0.25, 0.2), 3)
    b = scenes.procedural_texture("parquet", (0.3, 0.25, 0.2), 3)
    assert np.array_equal(a, b) and a.shape == (512, 512, 3)
    assert not np.array_equal(a, scenes.procedural_texture("parquet", (0.3, 0.25, 0.2), 4))
    assert scenes.texture_png("tiles", (0.3, 0.3, 0.3), 1).read_bytes()[:4] == b"\x89PNG"


def test_textured_mesh_from_pybullet_data_appears_in_segmentation():
    duck = MeshObject("duck_vhacd.urdf", position=(1.2, 0.0, 0.0), scale=1.0, label="duck")
    scene = Scene(objects=(duck,), lighting=lighting.LIGHTINGS["daylight"])
    frame = scenes.render(scene, cameras.NAO_TOP.looking_at((1.2, 0.0, 0.05)), 0)
    ids = [b for b, (kind, _) in frame.bodies.items() if kind == "object"]
    assert len(ids) == 1 and (frame.segmentation == ids[0]).sum() > 200


def test_scene_validation_names_the_argument():
    with pytest.raises(ValueError, match="colour: expected one of"):
        Ball("magenta", (1, 0))
    with pytest.raises(ValueError, match="position: expected 2 finite numbers"):
        Ball("red", (1, 0, 0))
    with pytest.raises(TypeError, match="balls: expected Ball items"):
        Scene(balls=("red",))
    with pytest.raises(ValueError, match=r"path: expected a \.urdf or \.obj"):
        MeshObject("duck.dae")
    with pytest.raises(TypeError, match="seed: expected an int"):
        scenes.render(SCENE, cameras.NAO_TOP, "0")
    rng, light = np.random.default_rng(0), lighting.Lighting()
    for kwargs, match in (
        ({"n_distractors": -1}, "n_distractors: expected a count"),
        ({"jitter_m": -0.1}, "jitter_m: expected metres"),
        ({"spacing_m": float("nan")}, "spacing_m: expected metres"),
    ):
        with pytest.raises(ValueError, match=match):
            scenes.ball_scene(rng, ("red",), light, 1.5, **kwargs)
    with pytest.raises(ValueError, match="distance_m: expected metres"):
        scenes.ball_scene(rng, ("red",), light, "far")


def test_head_look_at_names_a_point_that_is_not_one():
    from nao_fusion.sim.robot import NaoHead

    head = NaoHead()
    try:
        with pytest.raises(ValueError, match="point: expected"):
            head.look_at("ball")
    finally:
        head.close()


def test_ball_albedos_lie_in_their_published_hue_bands():
    from nao_fusion.core import colours

    # Amante & Fonseca (2012) trapezoid feet, docs/design.md §9 (D9)
    bands = {
        "red": (335, 20),
        "brown": (10, 35),
        "orange": (30, 50),
        "yellow": (44, 100),
        "green": (70, 160),
        "cyan": (140, 220),
        "blue": (200, 290),
        "purple": (260, 320),
        "pink": (310, 350),
    }
    for name, (lo, hi) in bands.items():
        h, s, _ = colours.to_hsv(np.array(scenes.BALL_ALBEDO_SRGB[name]))
        inside = lo <= h <= hi if lo < hi else (h >= lo or h <= hi)
        assert inside and s > 0.5, (name, h)
