import math

import mujoco
import numpy as np
import pytest

from handoverkit.core.errors import ConfigError
from handoverkit.sim.laser import LaserScan, LaserScannerConfig, SimLaserScanner, points_to_world, scan_to_points
from handoverkit.sim.receiver import ReceiverConfig, add_receiver

LEG_R = 0.06


def _world(*, receiver: bool = False):
    spec = mujoco.MjSpec()
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[20, 20, 0.1])
    if receiver:
        add_receiver(spec, ReceiverConfig(position_m=(1.5, 0.0)))
    else:
        spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[LEG_R, 0.45, 0],
                                pos=[1.5, 0.0, 0.45])
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


@pytest.mark.sim
def test_cylinder_range_and_empty_space():
    model, data = _world()
    scanner = SimLaserScanner(model, LaserScannerConfig(noise_sigma_m=0.0))
    scan = scanner.scan(data, None)
    assert scan.ranges_m.shape == scan.angles_rad.shape == (541,)
    assert scan.angles_rad[0] == pytest.approx(-math.radians(135))
    assert scan.angles_rad[-1] == pytest.approx(math.radians(135))
    toward = np.abs(scan.angles_rad) < math.atan2(LEG_R, 1.5)
    assert toward.any()
    assert np.min(scan.ranges_m[toward]) == pytest.approx(1.5 - LEG_R, abs=0.03)
    away = np.abs(scan.angles_rad) > math.radians(10)
    assert np.all(np.isinf(scan.ranges_m[away]))  # the floor plane is parallel to the beams
    assert scan.T_world_scanner.position_m == (0.0, 0.0, 0.3)


@pytest.mark.sim
def test_receiver_legs_seen_within_3cm():
    model, data = _world(receiver=True)
    scan = SimLaserScanner(model, LaserScannerConfig()).scan(data, np.random.default_rng(1))
    pts = scan_to_points(scan)
    assert len(pts) >= 4
    for g in ("receiver/leg_left", "receiver/leg_right"):
        c = data.geom_xpos[model.geom(g).id, :2]
        r = model.geom_size[model.geom(g).id, 0]
        near = pts[np.linalg.norm(pts - c, axis=1) < r + 0.05]
        assert len(near) >= 2
        assert np.min(np.linalg.norm(near, axis=1)) == pytest.approx(np.linalg.norm(c) - r, abs=0.03)


@pytest.mark.sim
def test_scanner_pose_and_points_to_world():
    model, data = _world()
    cfg = LaserScannerConfig(position_m=(3.0, 0.0), yaw_rad=math.pi, noise_sigma_m=0.0)
    scan = SimLaserScanner(model, cfg).scan(data, None)
    hits = points_to_world(scan, scan_to_points(scan))
    assert len(hits) > 0
    assert np.all(np.abs(np.linalg.norm(hits[:, :2] - [1.5, 0.0], axis=1) - LEG_R) < 1e-3)
    np.testing.assert_allclose(hits[:, 2], 0.3)


@pytest.mark.sim
def test_seeded_noise_is_deterministic():
    model, data = _world()
    scanner = SimLaserScanner(model, LaserScannerConfig())
    a = scanner.scan(data, np.random.default_rng(7)).ranges_m
    b = scanner.scan(data, np.random.default_rng(7)).ranges_m
    c = scanner.scan(data, np.random.default_rng(8)).ranges_m
    np.testing.assert_array_equal(a, b)
    assert np.isfinite(a).sum() > 0 and not np.array_equal(a[np.isfinite(a)], c[np.isfinite(c)])


@pytest.mark.sim
def test_exclude_body_and_range_limits():
    spec = mujoco.MjSpec()
    body = spec.worldbody.add_body(name="post", pos=[1.0, 0.0, 0.3])
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.1, 0, 0])
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    cfg = LaserScannerConfig(noise_sigma_m=0.0)
    assert np.isfinite(SimLaserScanner(model, cfg).scan(data).ranges_m).any()
    excluded = SimLaserScanner(model, cfg, exclude_body=model.body("post").id).scan(data)
    assert np.all(np.isinf(excluded.ranges_m))
    short = SimLaserScanner(model, LaserScannerConfig(noise_sigma_m=0.0, range_max_m=0.5)).scan(data)
    assert np.all(np.isinf(short.ranges_m))
    blind = SimLaserScanner(model, LaserScannerConfig(noise_sigma_m=0.0, range_min_m=1.0)).scan(data)
    assert np.all(np.isinf(blind.ranges_m))


def test_scan_to_points_polar_to_cartesian():
    scan = LaserScan(angles_rad=np.array([0.0, math.pi / 2, math.pi]), ranges_m=np.array([1.0, np.inf, 2.0]),
                     T_world_scanner=LaserScannerConfig().T_world_scanner)
    np.testing.assert_allclose(scan_to_points(scan), [[1.0, 0.0], [-2.0, 0.0]], atol=1e-12)


@pytest.mark.parametrize("kwargs, field", [
    (dict(fov_deg=0.0), "fov_deg"),
    (dict(n_beams=1), "n_beams"),
    (dict(range_min_m=20.0), "range_min_m"),
    (dict(range_max_m=float("inf")), "range_max_m"),
    (dict(noise_sigma_m=-0.1), "noise_sigma_m"),
    (dict(height_m=0.0), "height_m"),
    (dict(position_m=(1.0, 2.0, 3.0)), "position_m"),
    (dict(geomgroup=(1, 1)), "geomgroup"),
])
def test_bad_config_raises(kwargs, field):
    with pytest.raises(ConfigError, match=field):
        LaserScannerConfig(**kwargs)


def test_full_circle_has_no_duplicate_beam():
    a = LaserScannerConfig(fov_deg=360.0, n_beams=360).angles_rad
    assert a[-1] - a[0] == pytest.approx(math.radians(359))
