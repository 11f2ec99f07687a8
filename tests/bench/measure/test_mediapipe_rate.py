import importlib.util
from pathlib import Path

import numpy as np
import pytest

from handoverkit.bench.measure.mediapipe_rate import (
    FrameResult,
    contact_sheet,
    hidden_keypoints,
    match,
    measure_detection_rate,
    pick_tiles,
    rate,
    sample_poses,
    tilt_direction,
)
from handoverkit.core.camera import CameraIntrinsics, RGBDFrame, project_world_points
from handoverkit.core.geometry import Pose
from handoverkit.perception.hands_mediapipe import HandDetection
from handoverkit.sim.config import HoldType
from handoverkit.sim.world import ENTITIES

SCRIPT = Path(__file__).resolve().parents[3] / "scripts" / "mediapipe_detection_rate.py"


def load_script():
    spec = importlib.util.spec_from_file_location("mediapipe_detection_rate_script", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("mediapipe")
    return measure_detection_rate(frames=3, seed=0, out=out, sheet_tiles=2, progress=False), out


@pytest.mark.sim
def test_the_sweep_measures_every_pose(sweep):
    r, out = sweep
    assert len(r.results) + len(r.skipped) == 3
    assert sorted(x.spec.index for x in r.results + r.skipped) == [0, 1, 2]
    for x in r.results:
        assert 0 <= x.n_hidden <= 21 and x.diag_px > 0 and x.visible == (x.n_hidden <= 7)
        if x.err_rel is None:
            assert not x.detected and x.pck02 is None and x.handedness is None
        else:
            assert 0 <= x.pck01 <= x.pck02 <= 1 and x.err_rel >= 0 and x.handedness in ("Left", "Right")
            assert x.detected == (x.err_rel < 0.2)
    detected = [x.detected for x in r.results]
    visible = [x.detected for x in r.results if x.visible]
    assert r.overall_rate == pytest.approx(100 * sum(detected) / len(detected))
    assert visible and r.visible_rate == pytest.approx(100 * sum(visible) / len(visible))
    assert r.visible_rate == 100.0  # seed 0: both hand-visible poses found (within 0.2 of the hand's size)
    assert len(r.mp_times_s) == len(r.render_times_s) == len(r.results) and r.total_s > 0
    assert r.sheet_path == out / "mediapipe_contact_sheet_seed0.png" and r.sheet_path.is_file()
    assert 1 <= r.sheet_frames <= 2


@pytest.mark.sim
def test_summary_and_failures(sweep):
    r, _ = sweep
    lines = r.summary_lines()
    n = len(r.results)
    assert lines[0] == ("MediaPipe hands (model_complexity=1, static images, detection threshold 0.3, presence threshold "
                        f"0.3) on the simulated giver hand, {n} frames at 640x480 (realsense-d435), seed 0")
    assert any(line.startswith("detection rate over ALL frames:                 ") and line.endswith(f"/{n})")
               for line in lines)
    assert lines[-1].startswith(f"contact sheet ({r.sheet_frames} frames, misses first;")
    assert r.failures() == [] and r.failures(min_rate=0.0, min_visible_rate=0.0) == []
    fails = r.failures(min_rate=101.0, min_visible_rate=101.0)
    assert len(fails) == 2 and all(f.startswith("FAIL: detection rate over ") for f in fails)


def test_sampled_poses_cycle_holds_objects_and_sides():
    poses = sample_poses(12, np.random.default_rng(0))
    assert poses == sample_poses(12, np.random.default_rng(0))
    assert [p.hold for p in poses[:3]] == list(HoldType)
    assert [p.side for p in poses] == ["palm"] * 6 + ["back"] * 6
    assert {p.obj for p in poses if p.hold is HoldType.PINCH} == {"marker", "banana"}
    for p in poses:
        assert 0.5 <= p.distance_m <= 0.9 and 0 <= p.tilt_deg <= 30
        assert 0.3 <= np.hypot(*p.object_position_m[:2]) <= 0.8


def test_tilt_direction_is_a_unit_vector_at_the_tilt():
    n = np.array([0.0, 2.0, 0.0])
    for tilt, az in ((0.0, 1.0), (20.0, 0.3), (30.0, 4.0)):
        d = tilt_direction(n, tilt, az)
        assert np.linalg.norm(d) == pytest.approx(1.0)
        assert np.degrees(np.arccos(d @ n / 2)) == pytest.approx(tilt, abs=1e-6)


def _frame(depth, seg_shape=(48, 64)):
    k = CameraIntrinsics(width_px=64, height_px=48, fx_px=50.0, fy_px=50.0, cx_px=32.0, cy_px=24.0)
    return RGBDFrame(rgb=np.zeros((*seg_shape, 3), np.uint8), depth_m=depth, intrinsics=k,
                     T_world_camera=Pose(position_m=(0.0, 0.0, 0.0)))


def test_hidden_keypoints():
    # An identity camera pose: world = optical frame. Four points at 1 m: on the axis with nothing in
    # front, behind a nearer object, behind a nearer part of the hand, and off the image.
    points = np.array([[0.0, 0.0, 1.0], [0.2, 0.0, 1.0], [-0.2, 0.0, 1.0], [5.0, 0.0, 1.0]])
    depth = np.full((48, 64), 2.0, np.float32)
    seg = np.full((48, 64), -1, np.int32)
    lut = np.array([ENTITIES.index("object"), ENTITIES.index("giver")])
    frame = _frame(depth)
    px = project_world_points(frame.intrinsics, frame.T_world_camera, points)
    np.testing.assert_allclose(px[:3], [[32, 24], [42, 24], [22, 24]])
    depth[24, 42], seg[24, 42] = 0.5, 0  # the object, 50 cm nearer than the keypoint
    depth[24, 22], seg[24, 22] = 0.5, 1  # the hand itself
    assert hidden_keypoints(frame, seg, lut, points, px).tolist() == [False, True, False, True]
    depth[24, 42] = 0.995  # an object surface within the 1 cm margin does not hide the keypoint
    assert hidden_keypoints(frame, seg, lut, points, px).tolist() == [False, False, False, True]


def test_match_takes_the_nearest_detection():
    gt = np.array([[0.0, 0.0], [10.0, 0.0], [0.0, 20.0]])
    near = HandDetection(keypoints_px=gt + 1.0, keypoints_norm_z=np.zeros(3), handedness="Left", score=0.9)
    far = HandDetection(keypoints_px=gt + 5.0, keypoints_norm_z=np.zeros(3), handedness="Right", score=0.9)
    det, err, diag = match([far, near], gt)
    assert det is near and diag == pytest.approx(np.hypot(10, 20))
    np.testing.assert_allclose(err, np.sqrt(2) * np.ones(3))
    assert match([], gt)[:2] == (None, None)


def test_rate_and_contact_sheet_tiles():
    assert rate([]) == "   -   (0 frames)"
    spec = sample_poses(1, np.random.default_rng(0))[0]
    rows = [FrameResult(spec=spec, detected=d, any=d, err_rel=None, pck02=None, pck01=None, handedness=None,
                        diag_px=100.0, n_hidden=0, visible=True) for d in (True, False, True)]
    assert rate(rows) == " 66.7 % (2/3)"
    tile = np.zeros((20, 40, 3), np.uint8)
    tiles = {(False, HoldType.PINCH, "palm"): [tile + 1], (True, HoldType.PINCH, "palm"): [tile + 2, tile + 3]}
    picked = pick_tiles(tiles, 2)
    assert [int(t[0, 0, 0]) for t in picked] == [1, 2]  # misses first
    assert contact_sheet(picked, cols=4).shape == (10, 80, 3)  # half size, a row padded to 4 tiles


@pytest.mark.sim
def test_the_script_passes_its_flags_and_fails_below_the_rate(sweep, monkeypatch, capsys, tmp_path):
    r, _ = sweep
    script = load_script()
    calls = []
    monkeypatch.setattr(script, "measure_detection_rate", lambda *a, **kw: calls.append((a, kw)) or r)
    assert script.main(["--frames", "480", "--out", str(tmp_path), "--save-frames", "--min-rate", "101"]) == 1
    assert calls == [((480, 0), dict(presence=0.3, detection=0.3, out=tmp_path, save_frames=True, sheet_tiles=16))]
    out = capsys.readouterr().out
    assert out == "\n".join(r.summary_lines() + r.failures(101.0)) + "\n"
    assert script.main([]) == 0
