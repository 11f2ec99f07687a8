import math

import numpy as np
import pytest

from handoverkit.core.errors import ConfigError, PerceptionError
from handoverkit.core.geometry import Pose
from handoverkit.perception.receiver import estimate_receiver
from handoverkit.perception.receiver_laser import (
    ReceiverFilterConfig,
    ReceiverRegion,
    estimate_receiver_nearest,
    giver_frame,
)
from handoverkit.sim.laser import LaserScan, LaserScannerConfig


def _scan(ranges, angles, pose=Pose(position_m=(0.45, 0.0, 0.3))):
    return LaserScan(angles_rad=np.asarray(angles, float), ranges_m=np.asarray(ranges, float), T_world_scanner=pose)


def _legs_scan(centres, radius=0.056, wall_m=None):
    """A noiseless scan of round legs (circles) at scanner-frame centres, and optionally a wall."""
    angles = LaserScannerConfig().angles_rad
    ranges = np.full(len(angles), np.inf)
    d = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    for c in centres:
        b = d @ c
        disc = b ** 2 - (c @ c - radius ** 2)
        hit = (disc >= 0) & (b > 0)
        ranges = np.where(hit, np.minimum(ranges, b - np.sqrt(np.clip(disc, 0, None))), ranges)
    if wall_m is not None:
        wall = np.where(np.cos(angles) > 0.05, wall_m / np.cos(angles), np.inf)
        ranges = np.minimum(ranges, wall)
    return _scan(ranges, angles)


NEAREST = ReceiverFilterConfig(method="nearest")
ROBUST = ReceiverFilterConfig(method="robust")


def test_two_legs_give_the_midpoint_and_a_wall_is_ignored():
    legs = [np.array([0.6, 0.19]), np.array([0.6, 0.01])]
    est = estimate_receiver(_legs_scan(legs, wall_m=2.2), NEAREST)
    assert est.n_legs == 2
    # The seed's rule: the scanner sees the legs' near surfaces, so the mean sits up to a leg radius short.
    np.testing.assert_allclose(est.position_m, [0.45 + 0.6 - 0.04, 0.1], atol=0.02)
    corrected = estimate_receiver(_legs_scan(legs, wall_m=2.2), ReceiverFilterConfig(method="nearest", leg_radius_m=0.045))
    np.testing.assert_allclose(corrected.position_m, [1.05, 0.1], atol=0.01)
    assert est.bearing_rad == pytest.approx(math.atan2(0.1, 0.56), abs=0.02) and est.range_m == pytest.approx(0.57, abs=0.02)
    # The robust default corrects for the near-side view itself.
    robust = estimate_receiver(_legs_scan(legs, wall_m=2.2))
    assert robust.n_legs == 2 and robust.confidence >= 0.8
    np.testing.assert_allclose(robust.position_m, [1.05, 0.1], atol=0.015)


def test_pass_through_window_and_no_receiver():
    behind = _legs_scan([np.array([-0.6, 0.0])])  # behind the scanner: outside the +-60 deg window
    with pytest.raises(PerceptionError, match="no leg-sized cluster"):
        estimate_receiver(behind, NEAREST)
    with pytest.raises(PerceptionError, match="no person"):
        estimate_receiver(behind)
    far = _legs_scan([np.array([3.5, 0.0])])  # beyond range_max_m
    with pytest.raises(PerceptionError):
        estimate_receiver(far)
    with pytest.raises(ConfigError):
        ReceiverFilterConfig(range_min_m=3.0, range_max_m=2.0)


def test_giver_frame_faces_the_receiver_and_midpoint():
    g = giver_frame(np.array([1.0, 1.0]), Pose(position_m=(0.0, 0.0, 0.75)))
    np.testing.assert_allclose(g.T_world_giver.rotation[:, 0], [math.sqrt(0.5), math.sqrt(0.5), 0], atol=1e-12)
    np.testing.assert_allclose(g.T_world_giver.rotation[:, 2], [0, 0, 1], atol=1e-12)
    assert g.distance_m == pytest.approx(math.sqrt(2))
    np.testing.assert_allclose(g.handover_location_m(1.0), [0.5, 0.5, 1.0])
    with pytest.raises(PerceptionError):
        giver_frame(np.array([0.0, 0.0]), Pose(position_m=(0.0, 0.0, 0.75)))


@pytest.mark.sim
def test_simulated_receiver_from_the_scene_laser():
    import handoverkit  # noqa: F401
    from handoverkit.sim.scene import ROBOT_BASE_M, build_scene
    from handoverkit.sim.scenes import SCENES
    from handoverkit.sim.world import SimWorld

    config = SCENES.get("robot-to-human-hammer")
    world = SimWorld(build_scene(config), seed=0)
    try:
        scan = world.laser_scan()
    finally:
        world.close()
    truth = np.array(config.receiver.position_m)
    est = estimate_receiver(scan, NEAREST)
    assert est.n_legs == 2 and np.linalg.norm(est.position_m - truth) < 0.06
    est = estimate_receiver(scan, ReceiverFilterConfig(method="nearest", leg_radius_m=0.05))
    assert np.linalg.norm(est.position_m - truth) < 0.02
    est = estimate_receiver(scan)
    assert est.n_legs == 2 and np.linalg.norm(est.position_m - truth) < 0.03
    g = giver_frame(est.position_m, Pose(position_m=ROBOT_BASE_M))
    bearing = math.atan2(truth[1], truth[0])
    x = g.T_world_giver.rotation[:, 0]
    assert abs(math.atan2(x[1], x[0]) - bearing) < math.radians(2.0)


# ---- cluttered scans -------------------------------------------------------------------------

def _cast(circles=(), segments=(), angles=None):
    """Noiseless ranges (scanner frame) to circles (centre, radius) and line segments (a, b)."""
    angles = LaserScannerConfig().angles_rad if angles is None else angles
    d = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    ranges = np.full(len(angles), np.inf)
    for c, rad in circles:
        c = np.asarray(c, float)
        b = d @ c
        disc = b ** 2 - (c @ c - rad ** 2)
        t = b - np.sqrt(np.clip(disc, 0, None))
        ranges = np.where((disc >= 0) & (t > 0), np.minimum(ranges, t), ranges)
    for a, e in segments:
        a, e = np.asarray(a, float), np.asarray(e, float)
        u = e - a
        den = d[:, 0] * u[1] - d[:, 1] * u[0]  # solve t d = a + s u
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (a[0] * u[1] - a[1] * u[0]) / den
            sv = (a[0] * d[:, 1] - a[1] * d[:, 0]) / den
        ok = (np.abs(den) > 1e-12) & (t > 0) & (sv >= 0) & (sv <= 1)
        ranges = np.where(ok, np.minimum(ranges, np.where(ok, t, np.inf)), ranges)
    return angles, ranges


def _square(c, w):
    x, y, h = c[0], c[1], w / 2
    p = [(x - h, y - h), (x + h, y - h), (x + h, y + h), (x - h, y + h)]
    return [(p[k], p[(k + 1) % 4]) for k in range(4)]


def _noisy(angles, ranges, seed=0, sigma=0.01):
    rng = np.random.default_rng(seed)
    return _scan(np.where(np.isfinite(ranges), ranges + rng.normal(0, sigma, ranges.shape), ranges), angles)


def _person(x, y, r=0.055, half=0.09):
    return [((x, y + half), r), ((x, y - half), r)]


def _room(receiver_xy=(1.0, 0.1)):
    """Scanner frame: the receiver, a table nearer to the side, chair legs in front, a wall, a door
    frame and a second person farther away."""
    circles = _person(*receiver_xy) + _person(1.7, -0.5)
    circles += [((0.55 + dx, 0.55 + dy), 0.012) for dx in (0, 0.4) for dy in (0, 0.4)]  # a chair
    segs = [((2.4, -3.0), (2.4, 3.0))]  # a wall behind everyone
    for cx, cy in ((0.65, -0.55), (0.65, -1.3), (1.35, -0.55), (1.35, -1.3)):  # a table, 5 cm legs
        segs += _square((cx, cy), 0.05)
    for cy in (0.55, -0.4):  # a free-standing door frame, 8 cm posts 0.95 m apart
        segs += _square((1.9, cy + 0.4), 0.08)
    return _cast(circles, segs)


def test_receiver_found_among_table_chair_wall_door_and_a_farther_person():
    angles, ranges = _room()
    scan = _noisy(angles, ranges)
    est = estimate_receiver(scan)
    np.testing.assert_allclose(est.position_m, [0.45 + 1.0, 0.1], atol=0.04)
    assert est.n_legs == 2 and est.n_persons >= 2
    # The seed's rule takes the nearest leg-sized cluster: furniture, nowhere near the receiver.
    old = estimate_receiver(scan, NEAREST)
    assert np.linalg.norm(old.position_m - [1.45, 0.1]) > 0.3
    assert estimate_receiver_nearest(scan).position_m == pytest.approx(old.position_m)


def test_expected_region_picks_the_other_person_and_rivals_lower_confidence():
    angles, ranges = _cast(_person(0.9, 0.4) + _person(1.05, -0.5))
    scan = _noisy(angles, ranges, seed=3)
    est = estimate_receiver(scan)
    np.testing.assert_allclose(est.position_m, [1.35, 0.4], atol=0.04)
    assert est.confidence < 0.6  # two people at similar ranges: the laser cannot know which one
    hinted = estimate_receiver(scan, expected_region=ReceiverRegion(center_m=(1.5, -0.45), radius_m=0.4))
    np.testing.assert_allclose(hinted.position_m, [1.5, -0.5], atol=0.04)
    away = estimate_receiver(scan, expected_region=ReceiverRegion(center_m=(3.0, 2.0), radius_m=0.3))
    assert away.confidence < est.confidence or away.confidence <= 0.45
    with pytest.raises(ConfigError, match="radius_m"):
        ReceiverRegion(center_m=(1.0, 0.0), radius_m=0.0)


def test_one_leg_hidden_by_a_bin():
    # The right leg (y = -0.09) hides behind a bin; the left one is in view.
    circles = _person(0.9, 0.0) + [((0.45, -0.09 * 0.5 - 0.05), 0.13)]
    angles, ranges = _cast(circles)
    scan = _noisy(angles, ranges, seed=1)
    est = estimate_receiver(scan)
    assert est.n_legs == 1 and est.confidence < 0.9
    assert np.linalg.norm(est.position_m - [0.45 + 0.9, 0.0]) < 0.15
    # The seed's rule takes the nearest leg-sized cluster, the visible part of the bin.
    old = estimate_receiver(scan, NEAREST)
    assert np.linalg.norm(old.position_m - [1.35, 0.0]) > 0.3


@pytest.mark.parametrize("ranges, angles, match", [
    (np.full(541, np.inf), LaserScannerConfig().angles_rad, "no person"),
    (np.full(541, np.nan), LaserScannerConfig().angles_rad, "no person"),
    (np.array([]), np.array([]), "at least one"),
    (np.ones(5), np.zeros(4), "as many ranges as angles"),
])
def test_bad_scans_raise_perception_error(ranges, angles, match):
    for cfg in (ReceiverFilterConfig(), NEAREST):
        with pytest.raises(PerceptionError, match=match if cfg.method == "robust" or "person" not in match else "leg"):
            estimate_receiver(_scan(ranges, angles), cfg)


def test_nan_returns_count_as_no_return_and_method_is_validated():
    angles, ranges = _cast(_person(0.8, 0.0))
    ranges[::7] = np.nan
    est = estimate_receiver(_scan(ranges, angles))
    assert np.linalg.norm(est.position_m - [1.25, 0.0]) < 0.05
    with pytest.raises(ConfigError, match="method"):
        ReceiverFilterConfig(method="closest")


@pytest.mark.sim
def test_rendered_cluttered_room():
    import dataclasses

    import mujoco

    from handoverkit.sim.laser import SimLaserScanner
    from handoverkit.sim.receiver import ReceiverConfig
    from handoverkit.sim.rooms import KINDS, random_room
    from handoverkit.sim.scene import build_scene
    from handoverkit.sim.scenes import SCENES
    from handoverkit.sim.world import LASER_POSITION_M

    rng = np.random.default_rng(11)
    receiver = ReceiverConfig(position_m=(1.05, -0.25), height_m=1.7)
    room = random_room(rng, receiver, KINDS)
    assert set(room.kinds) >= {"table", "wall", "person"}
    base = dataclasses.replace(SCENES.get("robot-to-human-hammer"), cameras=())
    built = build_scene(dataclasses.replace(base, receiver=receiver, room=room))
    data = mujoco.MjData(built.model)
    mujoco.mj_forward(built.model, data)
    scan = SimLaserScanner(built.model, LaserScannerConfig(position_m=LASER_POSITION_M)).scan(data, rng)
    # The "robust" rule's case: a bin hides the receiver's right leg. The learned default pairs the bin
    # (a wide arc at 0.2 m) with the visible leg here, 0.22 m off (docs/receiver_laser.md, limits).
    est = estimate_receiver(scan, ROBUST)
    assert np.linalg.norm(est.position_m - receiver.position_m) < 0.1
