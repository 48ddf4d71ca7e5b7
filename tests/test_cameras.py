"""Camera models: geometry against pybullet, sensor noise statistics, white balance, depth."""

import dataclasses

import numpy as np
import pybullet as p
import pytest

from nao_fusion.sim import cameras, lighting
from nao_fusion.sim.cameras import (
    NAO_TOP,
    XTION,
    DepthSensor,
    Intrinsics,
    Pose,
    Sensor,
    apply_depth_sensor,
    apply_sensor,
)


def test_intrinsics_from_fov_round_trip_and_nao_numbers():
    k = NAO_TOP.intrinsics
    assert (k.width, k.height) == (640, 480)
    assert k.hfov_deg == pytest.approx(60.9) and k.vfov_deg == pytest.approx(47.6)
    assert (k.cx, k.cy) == (319.5, 239.5)
    assert XTION.intrinsics.hfov_deg == pytest.approx(58.0)
    assert XTION.depth is not None


def test_view_and_projection_matrices_match_pybullet():
    cam = NAO_TOP
    ref = p.computeViewMatrix(cam.pose.position, cam.pose.target, cam.pose.up)
    np.testing.assert_allclose(cam.view_matrix(), ref, atol=1e-6)
    # square pixels: our matrix from intrinsics equals pybullet's FOV matrix up to the
    # documented TinyRenderer half-pixel shift in the principal-point terms
    k = Intrinsics(640, 480, 500.0, 500.0, 319.5, 239.5)
    ours = np.asarray(dataclasses.replace(cam, intrinsics=k).projection_matrix())
    vfov = np.degrees(2 * np.arctan(240 / 500.0))
    theirs = np.asarray(p.computeProjectionMatrixFOV(vfov, 640 / 480, cam.near, cam.far))
    keep = np.ones(16, bool)
    keep[[8, 9]] = False
    np.testing.assert_allclose(ours[keep], theirs[keep], rtol=1e-6, atol=1e-6)
    assert ours[8] == pytest.approx(1 / 640) and ours[9] == pytest.approx(1 / 480)


def test_projection_of_target_hits_principal_point():
    uv = NAO_TOP.project(np.array([NAO_TOP.pose.target]))
    np.testing.assert_allclose(uv, [[319.5, 239.5]], atol=1e-9)
    behind = NAO_TOP.project(np.array([[-1.0, 0.0, 0.5]]))
    assert np.isnan(behind).all()


def test_camera_to_world_inverts_world_to_camera():
    pts = np.random.default_rng(0).normal(size=(5, 3))
    pc = NAO_TOP.world_to_camera(pts)
    back = (NAO_TOP.camera_to_world() @ np.c_[pc, np.ones(5)].T).T[:, :3]
    np.testing.assert_allclose(back, pts, atol=1e-12)


def _flat(value, shape=(200, 200)):
    return np.full((*shape, 3), value, dtype=np.float32)


LINEAR = Sensor(full_well=3000.0, read_noise=5.0, awb="none", gamma=1.0, max_exposure=1.0)


def test_poisson_gaussian_noise_statistics():
    sensor = dataclasses.replace(LINEAR, ae_target=0.2)
    img = apply_sensor(_flat(0.2), sensor, np.random.default_rng(1)).astype(float)
    lam = 0.2 * sensor.full_well  # exposure 1, gain 1
    predicted = (lam + sensor.read_noise**2) / sensor.full_well**2 * 255**2 + 1 / 12
    assert img.mean() == pytest.approx(0.2 * 255, rel=0.01)
    assert img.var() == pytest.approx(predicted, rel=0.1)


def test_dim_light_means_gain_and_more_noise():
    bright = apply_sensor(_flat(0.18), NAO_TOP.sensor, np.random.default_rng(2)).astype(float)
    dim = apply_sensor(_flat(0.18 / 8), NAO_TOP.sensor, np.random.default_rng(2)).astype(float)
    assert abs(dim.mean() - bright.mean()) < 0.1 * bright.mean()  # auto exposure compensates
    assert dim.std() > 1.8 * bright.std()


def test_noise_is_seeded():
    a = apply_sensor(_flat(0.3), NAO_TOP.sensor, np.random.default_rng(5))
    b = apply_sensor(_flat(0.3), NAO_TOP.sensor, np.random.default_rng(5))
    c = apply_sensor(_flat(0.3), NAO_TOP.sensor, np.random.default_rng(6))
    assert np.array_equal(a, b) and not np.array_equal(a, c)


def test_nao_white_balance_only_partly_corrects_tungsten():
    grey = _flat(0.3) * lighting.light_rgb(2700.0).astype(np.float32)
    raw_ratio = lighting.light_rgb(2700.0)[0] / lighting.light_rgb(2700.0)[2]
    out = apply_sensor(grey, NAO_TOP.sensor, np.random.default_rng(0)).astype(float)
    r, g, b = out.reshape(-1, 3).mean(0)
    assert r > g > b  # the cast survives (warm)
    lin = cameras._output_lut(None).astype(float)
    r_lin, b_lin = (np.interp(v, lin, np.linspace(0, 1, lin.size)) for v in (r, b))
    assert 1.2 < r_lin / b_lin < raw_ratio / 2  # … but much weaker than the light's own cast
    day = _flat(0.3) * lighting.light_rgb(6500.0).astype(np.float32)
    r6, _, b6 = apply_sensor(day, NAO_TOP.sensor, np.random.default_rng(0)).reshape(-1, 3).mean(0)
    assert abs(r6 - b6) < 6


def test_full_grey_world_neutralises_a_cast():
    sensor = dataclasses.replace(LINEAR, awb="grey_world", awb_strength=1.0)
    grey = _flat(0.2) * np.array([1.6, 0.9, 0.4], dtype=np.float32)
    r, g, b = apply_sensor(grey, sensor, np.random.default_rng(0)).reshape(-1, 3).mean(0)
    assert max(abs(r - g), abs(b - g)) < 1.5


def test_jpeg_changes_the_image_deterministically():
    rng = np.random.default_rng(0)
    radiance = rng.random((64, 64, 3)).astype(np.float32) * 0.4
    plain = dataclasses.replace(LINEAR, read_noise=0.0)
    jpeg = dataclasses.replace(plain, jpeg_quality=40)
    a = apply_sensor(radiance, plain, np.random.default_rng(1))
    b = apply_sensor(radiance, jpeg, np.random.default_rng(1))
    assert not np.array_equal(a, b)
    assert np.array_equal(b, apply_sensor(radiance, jpeg, np.random.default_rng(1)))


def test_depth_noise_grows_with_square_of_distance():
    k = XTION.intrinsics
    ds = dataclasses.replace(XTION.depth, dropout=0.0)
    stds = []
    for z in (1.0, 2.0, 3.0):
        out = apply_depth_sensor(np.full((120, 160), z), ds, k, np.random.default_rng(0))
        assert np.all(out > 0)
        stds.append(out.std())
        assert abs(out.mean() - z) < 3 * cameras.depth_noise_sigma(z, ds, k.fx) + 0.004
    assert stds[0] < stds[1] < stds[2]
    # quadratic growth: σ(3 m) / σ(1 m) ≈ 9 (quantisation makes it approximate)
    assert 5 < stds[2] / stds[0] < 14


def test_depth_invalid_outside_range_and_on_edges():
    z = np.full((60, 80), 2.0)
    z[:, :20] = 4.0  # beyond 3.5 m
    z[:10, 40:] = 0.3  # closer than 0.5 m
    z[30:, 60:] = 1.0  # a foreground step → an edge
    out = apply_depth_sensor(
        z, dataclasses.replace(XTION.depth, dropout=0.0), XTION.intrinsics, np.random.default_rng(0)
    )
    assert np.all(out[:, :19] == 0) and np.all(out[:9, 41:] == 0)
    assert np.all(out[29:31, 62:] == 0)  # the step edge
    assert np.all(out[40:, 65:] > 0) and np.all(out[15:25, 25:35] > 0)
    assert out.dtype == np.float32
    np.testing.assert_allclose(out[out > 0] * 1000, np.round(out[out > 0] * 1000), atol=1e-3)


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="radiance: expected shape"):
        apply_sensor(np.zeros((4, 4)), NAO_TOP.sensor, np.random.default_rng(0))
    with pytest.raises(TypeError, match=r"rng: expected numpy\.random\.Generator"):
        apply_sensor(_flat(0.1), NAO_TOP.sensor, 3)
    with pytest.raises(ValueError, match="awb: expected"):
        Sensor(awb="auto")
    with pytest.raises(ValueError, match="jpeg_quality"):
        Sensor(jpeg_quality=0)
    with pytest.raises(ValueError, match="hfov_deg"):
        Intrinsics.from_fov(640, 480, 190, 40)
    with pytest.raises(ValueError, match="target: must differ"):
        Pose((0, 0, 1), (0, 0, 1))
    with pytest.raises(ValueError, match="min_m, max_m"):
        DepthSensor(min_m=4.0, max_m=3.5)
    with pytest.raises(KeyError, match="camera 'kinect' not in rig"):
        cameras.rig_chapter3()["kinect"]


def test_rigs_aim_every_camera_at_the_target():
    target = (2.0, 0.3, 0.05)
    rig = cameras.rig_chapter3(target)
    assert rig.names == ("nao", "ip", "webcam")
    for cam in rig.cameras:
        np.testing.assert_allclose(
            cam.project(np.array([target]))[0], [cam.intrinsics.cx, cam.intrinsics.cy], atol=1e-9
        )
    assert cameras.rig_chapter4().names == ("nao", "ip", "xtion")
    ys = [c.pose.position[1] for c in cameras.rig_chapter4().cameras]
    assert ys[1] > ys[0] > ys[2]  # IP and Xtion on the two sides of the NAO camera


def test_rig_table_lists_intrinsics_and_poses():
    t = cameras.rig_chapter4().table()
    assert list(t["camera"]) == ["nao", "ip", "xtion"]
    assert t.loc[0, "hfov_deg"] == pytest.approx(60.9) and t.loc[0, "z_m"] == 0.5
    assert t["depth"].tolist() == [False, False, True]


@pytest.mark.parametrize("lam", [3.0, 12.0, 200.0])
def test_poisson_draws_have_poisson_moments(lam):
    draws = cameras._poisson(np.full(200_000, lam, np.float32), np.random.default_rng(0))
    assert draws.mean() == pytest.approx(lam, rel=0.01)
    assert draws.var() == pytest.approx(lam, rel=0.03)
    assert draws.min() >= 0


def test_exposure_once_then_noise_is_apply_sensor_byte_for_byte():
    from nao_fusion.sim.cameras import IP_CAMERA, WEBCAM, apply_sensor_noise, expose

    rng = np.random.default_rng(11)
    radiance = rng.uniform(0.0, 0.6, (48, 64, 3)).astype(np.float32)
    for sensor in (NAO_TOP.sensor, IP_CAMERA.sensor, WEBCAM.sensor):
        exposure = expose(radiance, sensor)  # once, for every frame of a still camera
        for seed in (0, 1):
            whole = apply_sensor(radiance, sensor, np.random.default_rng(seed))
            split = apply_sensor_noise(exposure, sensor, np.random.default_rng(seed))
            assert whole.dtype == split.dtype and np.array_equal(whole, split)
    with pytest.raises(TypeError, match="exposure"):
        apply_sensor_noise(radiance, NAO_TOP.sensor, np.random.default_rng(0))
    with pytest.raises(ValueError, match="radiance"):
        expose(radiance[..., 0], NAO_TOP.sensor)
