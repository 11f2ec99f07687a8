"""A rendered open-palm scene shared by the perception tests, with ground-truth keypoints projected
to pixels standing in for MediaPipe's output."""
import handoverkit  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)

# isort: split

from dataclasses import dataclass

import numpy as np
import pytest

from handoverkit.perception.hands_mediapipe import HandDetection
from handoverkit.sim.scene import build_scene
from handoverkit.sim.scenes import SCENES
from handoverkit.sim.world import ENTITIES, SimWorld, instance_mask

PALM_HALF_THICKNESS_M = 0.0111  # giver_hand.py: the palm box's half thickness; keypoints sit mid-palm


@dataclass
class View:
    frame: object
    entities: np.ndarray  # H x W index into ENTITIES
    detection: HandDetection
    kp_camera_m: np.ndarray  # ground-truth 21 x 3 keypoints in the camera frame (mid-thickness)
    palm_normal_camera: np.ndarray  # ground-truth palm normal (out of the palm) in the camera frame
    ball_pose: object  # ground-truth object pose in the world

    def mask(self, name):
        return self.entities == ENTITIES.index(name)

    def surface_point(self, px):
        """Where the ray through pixel px meets the ground-truth palm surface."""
        k = self.frame.intrinsics
        ray = np.array([(px[0] - k.cx_px) / k.fx_px, (px[1] - k.cy_px) / k.fy_px, 1.0])
        n = self.palm_normal_camera
        p0 = (self.kp_camera_m[9] + self.kp_camera_m[13]) / 2 + PALM_HALF_THICKNESS_M * n
        return ray * (n @ p0) / (n @ ray)


def _view(world, cam, noise):
    frame, seg = world.render(cam, noise=noise, segmentation=True)
    gt = world.ground_truth()
    T = frame.T_world_camera.matrix
    kp_cam = (gt.hand_keypoints_m - T[:3, 3]) @ T[:3, :3]
    det = HandDetection(keypoints_px=frame.intrinsics.project(kp_cam), keypoints_norm_z=np.zeros(21),
                        handedness="Right", score=0.95)
    normal = T[:3, :3].T @ (-gt.palm_pose.rotation[:, 1])  # palm normal is -y of the giver's palm body
    return View(frame=frame, entities=instance_mask(world, seg), detection=det, kp_camera_m=kp_cam,
                palm_normal_camera=normal, ball_pose=gt.object_pose)


@pytest.fixture(scope="session")
def open_palm():
    """Views of scene 'open-palm-golf-ball' (golf ball on an upturned palm) from three cameras,
    with depth noise: 'front' (above, behind the hand), 'side' (Kinect v1) and 'overview' (where
    the ball hides the thumb's keypoints 2 and 3)."""
    world = SimWorld(build_scene(SCENES.get("open-palm-golf-ball")), seed=0)
    try:
        yield {cam: _view(world, cam, noise=True) for cam in ("front", "side", "overview")}
    finally:
        world.close()
