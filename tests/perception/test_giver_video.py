"""The offer from a hand's path (no MediaPipe, no MuJoCo): the pinhole solve and the phase detection."""
import numpy as np
import pytest

from handoverkit.core.camera import CameraIntrinsics
from handoverkit.core.errors import ConfigError, PerceptionError
from handoverkit.perception.giver_video import (
    GiverVideoConfig,
    HandPath,
    hand_centre_in_camera,
    intrinsics_from_fov,
    motion_from_path,
)
from handoverkit.perception.hands_mediapipe import HandDetection

K = CameraIntrinsics(width_px=640, height_px=480, fx_px=600.0, fy_px=600.0, cx_px=320.0, cy_px=240.0)


def _hand_shape(seed=0):
    return np.random.default_rng(seed).normal(scale=0.03, size=(21, 3))


def test_the_solve_recovers_the_hand_centre_exactly():
    shape = _hand_shape()
    for centre in ([0.05, -0.1, 0.6], [-0.2, 0.1, 1.3]):
        px = K.project(shape + centre)
        det = HandDetection(keypoints_px=px, keypoints_norm_z=np.zeros(21), handedness="Right", score=1.0,
                            keypoints_world_m=shape)
        np.testing.assert_allclose(hand_centre_in_camera(det, K, 1.0), centre, atol=1e-9)
        # a hand twice the size seen the same is twice as far
        np.testing.assert_allclose(hand_centre_in_camera(det, K, 2.0), np.multiply(centre, 2.0), atol=1e-9)


def test_without_metric_landmarks_the_solve_refuses():
    det = HandDetection(keypoints_px=np.zeros((21, 2)), keypoints_norm_z=np.zeros(21), handedness="Right", score=1.0)
    with pytest.raises(PerceptionError, match="no metric"):
        hand_centre_in_camera(det, K, 1.0)


def test_intrinsics_from_the_field_of_view():
    k = intrinsics_from_fov(640, 480, 90.0)
    assert k.fx_px == pytest.approx(320.0) and (k.cx_px, k.cy_px) == (320.0, 240.0)


def _offer_path(fps=30.0, rest_s=1.0, reach_s=1.0, hold_s=1.5, reach_m=0.3, gaps=()):
    """A level camera 0.5 m in front of the hold: the hand rests 0.8 m away and 0.1 m lower, reaches
    in, holds."""
    t = np.arange(0.0, rest_s + reach_s + hold_s, 1 / fps)
    s = np.clip((t - rest_s) / reach_s, 0, 1)
    s = s * s * (3 - 2 * s)
    z = 0.5 + reach_m * (1 - s)  # away from the camera
    y = 0.1 * (1 - s)  # image y is down: the hand starts low
    x = np.full_like(t, 0.02)
    c = np.column_stack([x, y, z])
    for a, b in gaps:
        c[a:b] = np.nan
    return HandPath(times_s=t, centres_camera_m=c, hand_scale=1.0), rest_s, rest_s + reach_s


def test_the_phases_and_the_motion_of_an_offer():
    path, approach_s, hold_s = _offer_path()
    r = motion_from_path(path, GiverVideoConfig(max_travel_m=0.5), source="offer.mp4")
    m = r.motion
    assert r.clip_start_s + m.approach_start_s == pytest.approx(approach_s, abs=0.15)
    assert r.clip_start_s + m.hold_start_s == pytest.approx(hold_s, abs=0.25)
    # forward is towards the camera; the hand started behind and below its hold
    start = np.asarray(m.offsets_m[0])
    np.testing.assert_allclose(start, [-0.3, 0.0, -0.1], atol=0.01)
    np.testing.assert_allclose(m.offsets_m[-1], [0.0, 0.0, 0.0], atol=0.005)
    assert m.source == "offer.mp4" and r.frames == r.frames_with_hand == len(path.times_s)


def test_a_long_approach_is_cut_to_its_last_part():
    path, _, _ = _offer_path(reach_m=0.45)
    m = motion_from_path(path, GiverVideoConfig(max_travel_m=0.2)).motion
    assert np.linalg.norm(m.offsets_m[0]) <= 0.2 + 1e-9
    assert max(np.linalg.norm(p) for p in m.offsets_m) <= 0.2 + 1e-9


def test_short_gaps_are_filled_and_the_mirror_flips_left():
    path, _, _ = _offer_path(gaps=[(40, 46)])
    r = motion_from_path(path, GiverVideoConfig(max_travel_m=0.5))
    assert r.frames_with_hand == r.frames - 6 and np.all(np.isfinite(r.motion.offsets_m))
    plain = motion_from_path(_offer_path()[0], GiverVideoConfig(max_travel_m=0.5)).path_giver_m
    mirrored = motion_from_path(_offer_path()[0], GiverVideoConfig(max_travel_m=0.5, mirrored=True)).path_giver_m
    np.testing.assert_allclose(mirrored[:, 1], -plain[:, 1], atol=1e-12)


def test_a_pitched_camera_is_levelled():
    """The same offer seen by a camera looking 30 degrees down gives the same motion."""
    path, _, _ = _offer_path()
    a = np.radians(30.0)
    c = path.centres_camera_m
    # a point's coordinates in a camera pitched down by a: the inverse of the levelling
    pitched = np.column_stack([c[:, 0], c[:, 1] * np.cos(a) - c[:, 2] * np.sin(a), c[:, 1] * np.sin(a) + c[:, 2] * np.cos(a)])
    level = motion_from_path(path, GiverVideoConfig(max_travel_m=0.5)).motion
    tilted = motion_from_path(HandPath(times_s=path.times_s, centres_camera_m=pitched, hand_scale=1.0),
                              GiverVideoConfig(max_travel_m=0.5, camera_pitch_deg=30.0)).motion
    np.testing.assert_allclose(tilted.offsets_m, level.offsets_m, atol=1e-9)


def test_a_hand_that_never_holds_still_is_no_offer():
    t = np.arange(0, 3, 1 / 30)
    c = np.column_stack([0.2 * np.sin(3 * t), np.zeros_like(t), 0.6 + 0.1 * np.cos(3 * t)])
    with pytest.raises(PerceptionError, match="never holds still"):
        motion_from_path(HandPath(times_s=t, centres_camera_m=c, hand_scale=1.0), GiverVideoConfig())


def test_a_hand_seen_in_too_few_frames_is_refused():
    path, _, _ = _offer_path()
    c = np.full_like(path.centres_camera_m, np.nan)
    c[:2] = path.centres_camera_m[:2]
    with pytest.raises(PerceptionError, match="2 of"):
        motion_from_path(HandPath(times_s=path.times_s, centres_camera_m=c, hand_scale=1.0), GiverVideoConfig())


@pytest.mark.parametrize("field, value", [("hand_length_m", 0.0), ("hfov_deg", 5.0), ("camera_pitch_deg", 90.0),
                                          ("max_travel_m", -1.0), ("smoothing_s", float("nan"))])
def test_bad_settings_are_refused(field, value):
    with pytest.raises(ConfigError, match=field):
        GiverVideoConfig(**{field: value})
