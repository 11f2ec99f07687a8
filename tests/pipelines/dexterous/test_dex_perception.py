"""The dexterous perception (perception.py): the region of interest around the offer, and the hand
searched per region of interest."""
import numpy as np

from handoverkit.core.camera import CameraIntrinsics, RGBDFrame
from handoverkit.core.geometry import Pose
from handoverkit.pipelines.dexterous import DexterousAhgConfig
from handoverkit.pipelines.dexterous.perception import roi_columns


def test_the_region_of_interest_is_half_the_image_around_the_offer():
    k = CameraIntrinsics(width_px=640, height_px=480, fx_px=500.0, fy_px=500.0, cx_px=319.5, cy_px=239.5)
    frame = RGBDFrame(rgb=np.zeros((480, 640, 3), np.uint8), depth_m=np.ones((480, 640), np.float32), intrinsics=k,
                      T_world_camera=Pose(position_m=(0.0, 0.0, 0.0), quat_wxyz=(1.0, 0.0, 0.0, 0.0)),
                      camera_name="low", timestamp_s=0.0)
    assert roi_columns(frame, np.array([0.0, 0.0, 1.0]), 0.5) == (160, 480)  # centred on the optical axis
    assert roi_columns(frame, np.array([0.5, 0.0, 1.0]), 0.5) == (320, 640)  # kept inside the image
    assert roi_columns(frame, np.array([-0.5, 0.0, 1.0]), 0.5) == (0, 320)


def test_a_hand_missed_in_the_whole_crop_is_looked_for_in_windows_per_region():
    """The low camera's stream goes through perception/hand_search.py, one memory per region of
    interest: a hand the detector misses at the crop's scale is found in a zoomed window."""
    from handoverkit.perception.hand_detectors import HandDetectors
    from handoverkit.perception.hands_mediapipe import HandDetection
    from handoverkit.pipelines.dexterous.perception import DexPerception

    calls = []

    def small_crops_only(rgb):
        calls.append(rgb.shape[:2])
        if rgb.shape[1] > 320:
            return []
        kp = np.tile([[20.0, 30.0]], (21, 1))
        return [HandDetection(keypoints_px=kp, keypoints_norm_z=np.zeros(21), handedness="Right", score=0.9)]

    seen = DexPerception.__new__(DexPerception)  # no segmenter needed: only the hand searches
    seen.config, seen.searches = DexterousAhgConfig(), {}
    seen.detectors = HandDetectors(tracking=False)
    seen.detectors.single = type("D", (), {"detect": staticmethod(small_crops_only)})()
    crop = np.zeros((576, 320 + 1, 3), np.uint8)
    found = seen.detect(crop, (0, 321))
    assert found and calls[0] == (576, 321) and len(calls) >= 2  # the whole crop, then a window
    assert seen.detect(crop, (300, 621)) and set(seen.searches) == {(0, 321), (300, 621)}
