import json

import numpy as np
import pytest

from handoverkit.core.camera import CameraIntrinsics, RGBDFrame
from handoverkit.core.errors import SensorError
from handoverkit.core.geometry import Pose
from handoverkit.sensors.base import CameraSource
from handoverkit.sensors.recorded import RecordedFolderSource, frame_paths, read_recorded_frame, write_recorded_frame

K = CameraIntrinsics(width_px=32, height_px=24, fx_px=30.0, fy_px=30.0, cx_px=15.5, cy_px=11.5)


def _frame(seed=0, t=0.0):
    rng = np.random.default_rng(seed)
    rgb = rng.integers(0, 256, (24, 32, 3), dtype=np.uint8)
    depth = rng.uniform(0.3, 3.0, (24, 32)).astype(np.float32)
    depth[0, :5] = 0.0
    return RGBDFrame(rgb=rgb, depth_m=depth, intrinsics=K, camera_name="front", timestamp_s=t,
                     T_world_camera=Pose(position_m=(0.1, -0.2, 1.4), quat_wxyz=(0.5, 0.5, -0.5, 0.5)))


def test_round_trip_keeps_colour_depth_to_a_millimetre_and_calibration(tmp_path):
    frames = [_frame(0, 0.0), _frame(1, 0.033)]
    for i, f in enumerate(frames):
        write_recorded_frame(tmp_path, f, i * 5)  # gaps in the numbering are allowed
    src = RecordedFolderSource(tmp_path)
    assert isinstance(src, CameraSource) and len(src) == 2 and src.indices == [0, 5]
    for f in frames:
        g = src.read()
        assert np.array_equal(g.rgb, f.rgb)
        assert np.max(np.abs(g.depth_m - f.depth_m)) <= 0.0005 + 1e-6
        assert np.all(g.depth_m[0, :5] == 0)
        assert g.intrinsics == K and g.camera_name == "front" and g.timestamp_s == pytest.approx(f.timestamp_s)
        np.testing.assert_allclose(g.T_world_camera.matrix, f.T_world_camera.matrix, atol=1e-12)
    with pytest.raises(SensorError, match="no more frames"):
        src.read()
    looping = RecordedFolderSource(tmp_path, loop=True)
    assert [looping.read().timestamp_s for _ in range(3)] == pytest.approx([0.0, 0.033, 0.0])
    src.close()
    with pytest.raises(SensorError, match="closed"):
        src.read()


def _break(tmp_path, how):
    write_recorded_frame(tmp_path, _frame(), 0)
    color, depth, meta = frame_paths(tmp_path, 0)
    import cv2
    if how == "missing-depth":
        depth.unlink()
    elif how == "corrupt-colour":
        color.write_bytes(color.read_bytes()[:40])
    elif how == "size-mismatch":
        cv2.imwrite(str(depth), np.zeros((12, 16), np.uint16))
    elif how == "intrinsics-mismatch":
        d = json.loads(meta.read_text())
        d["intrinsics"].update(width_px=64, cx_px=31.5)
        meta.write_text(json.dumps(d))
    elif how == "8-bit-depth":
        cv2.imwrite(str(depth), np.zeros((24, 32), np.uint8))
    elif how == "bad-json":
        meta.write_text("{not json")
    elif how == "no-intrinsics":
        d = json.loads(meta.read_text())
        del d["intrinsics"]["fx_px"]
        meta.write_text(json.dumps(d))


@pytest.mark.parametrize("how, match", [
    ("missing-depth", "missing image"), ("corrupt-colour", "corrupt"), ("size-mismatch", "colour is 32x24 but depth is 16x12"),
    ("intrinsics-mismatch", "intrinsics .* are for 64x24"), ("8-bit-depth", "16-bit"), ("bad-json", "not valid JSON"),
    ("no-intrinsics", "fx_px"),
])
def test_bad_recordings_raise_sensor_error(tmp_path, how, match):
    _break(tmp_path, how)
    with pytest.raises(SensorError, match=match):
        read_recorded_frame(tmp_path, 0)


def test_missing_or_empty_folder(tmp_path):
    with pytest.raises(SensorError, match="does not exist"):
        RecordedFolderSource(tmp_path / "nope")
    with pytest.raises(SensorError, match="no recorded frames"):
        RecordedFolderSource(tmp_path)


def _set_scale(tmp_path, index, scale):
    path = frame_paths(tmp_path, index)[2]
    meta = json.loads(path.read_text())
    meta["depth_scale_m"] = scale
    path.write_text(json.dumps(meta))


@pytest.mark.parametrize("scale, fits", [(1.0, "0.001"), (0.0000001, "0.001")])
def test_a_depth_scale_that_puts_the_scene_kilometres_away_is_refused_with_the_scale_that_fits(tmp_path, scale, fits):
    write_recorded_frame(tmp_path, _frame(), 0)
    _set_scale(tmp_path, 0, scale)
    with pytest.raises(SensorError, match=rf"depth_scale_m {scale}.*median depth.*depth_scale_m {fits} would put it"):
        read_recorded_frame(tmp_path, 0)


def test_a_frame_without_depth_is_read_and_left_to_perception(tmp_path):
    f = _frame()
    write_recorded_frame(tmp_path, RGBDFrame(rgb=f.rgb, depth_m=np.zeros_like(f.depth_m), intrinsics=K,
                                             T_world_camera=f.T_world_camera), 0)
    assert not read_recorded_frame(tmp_path, 0).depth_m.any()


def test_each_kind_of_missing_frame_says_which_it_is(tmp_path):
    with pytest.raises(SensorError, match="does not exist"):
        read_recorded_frame(tmp_path / "nowhere", 0)
    (tmp_path / "empty").mkdir()
    with pytest.raises(SensorError, match="holds no recorded frames"):
        read_recorded_frame(tmp_path / "empty", 0)
    for i in (5, 6):
        write_recorded_frame(tmp_path / "gaps", _frame(i), i)
    with pytest.raises(SensorError, match=r"frame 3 is not in .*holds frames 5, 6 \(2 frames\)"):
        read_recorded_frame(tmp_path / "gaps", 3)
    assert read_recorded_frame(tmp_path / "gaps").metadata["index"] == 5  # no index: the first frame present
