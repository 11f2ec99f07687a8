"""What the agent observes: only what the `Robot` reports, as a pipeline would read it.

Keys (a flat `spaces.Dict`, which vector environments and most learning libraries take as it is):

- `<camera>_rgb` (H x W x 3, uint8) and `<camera>_depth` (H x W, float32, m, 0 = no reading) for
  each observed camera: `Robot.camera(name).read()`, with the camera model's depth noise;
- `joint_positions_rad` (n, the arm's joints);
- `tool_position_m` (3, world) and `tool_rotation_6d` (6: the tool's x and y axes in the world,
  the first two columns of its rotation matrix; unlike a quaternion it has no sign flip);
- `wrist_wrench` (6: force N, torque N m, world frame, tared when the episode starts);
- `effector` (3: commanded closure, measured closure, the jaw width in m or 0 for a hand);
- `hand_joints_rad` (k, the finger joints) for the soft and dexterous hands.

Every value is clipped into its box, so an observation is always inside the space.
"""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from handoverkit.control.robots.base import Robot
from handoverkit.core.effector import EffectorKind

DEPTH_MAX_M = 10.0  # beyond any camera model's range: a far reading is clipped here
WRENCH_MAX = 500.0  # N and N m: far above what the arm's contacts reach before the force limit stops it
POSITION_MAX_M = 3.0
JOINT_MARGIN_RAD = 0.2  # a joint pushed past its limit reads a little beyond it
HAND_JOINT_MAX_RAD = 3.2
CLOSURE_LOW, CLOSURE_HIGH = -1.0, 2.0  # measured closure: a hand pushed open reads below 0, a bent one above 1


def _box(low: float | NDArray[np.float64], high: float | NDArray[np.float64], shape: tuple[int, ...]) -> spaces.Box:
    return spaces.Box(low=np.broadcast_to(low, shape).astype(np.float32), high=np.broadcast_to(high, shape).astype(np.float32),
                      shape=shape, dtype=np.float32)


class ObservationReader:
    """Builds the observation space for one robot and reads observations from it."""

    def __init__(self, robot: Robot, image_shapes: Mapping[str, tuple[int, int]], *, depth: bool) -> None:
        self.cameras, self.depth = dict(image_shapes), depth
        lo, hi = robot.joint_limits_rad
        self.joint_low = np.asarray(lo, float) - JOINT_MARGIN_RAD
        self.joint_high = np.asarray(hi, float) + JOINT_MARGIN_RAD
        self.hand_joints = len(robot.effector_state().joint_positions_rad)
        self.has_hand_joints = robot.effector.kind is not EffectorKind.PARALLEL_JAW and self.hand_joints > 0
        items: dict[str, spaces.Space] = {}
        for name, (h, w) in self.cameras.items():
            items[f"{name}_rgb"] = spaces.Box(0, 255, shape=(h, w, 3), dtype=np.uint8)
            if depth:
                items[f"{name}_depth"] = _box(0.0, DEPTH_MAX_M, (h, w))
        items["joint_positions_rad"] = _box(self.joint_low, self.joint_high, self.joint_low.shape)
        items["tool_position_m"] = _box(-POSITION_MAX_M, POSITION_MAX_M, (3,))
        items["tool_rotation_6d"] = _box(-1.0, 1.0, (6,))
        items["wrist_wrench"] = _box(-WRENCH_MAX, WRENCH_MAX, (6,))
        items["effector"] = _box(np.array([0.0, CLOSURE_LOW, 0.0]), np.array([1.0, CLOSURE_HIGH, 1.0]), (3,))
        if self.has_hand_joints:
            items["hand_joints_rad"] = _box(-HAND_JOINT_MAX_RAD, HAND_JOINT_MAX_RAD, (self.hand_joints,))
        self.space = spaces.Dict(items)

    def read(self, robot: Robot) -> dict[str, NDArray]:
        obs: dict[str, NDArray] = {}
        for name in self.cameras:
            frame = robot.camera(name).read()
            obs[f"{name}_rgb"] = np.ascontiguousarray(frame.rgb, dtype=np.uint8)
            if self.depth:
                obs[f"{name}_depth"] = np.clip(np.nan_to_num(frame.depth_m, nan=0.0), 0.0, DEPTH_MAX_M).astype(np.float32)
        obs["joint_positions_rad"] = self._clip("joint_positions_rad", robot.joint_positions_rad())
        pose = robot.tool_pose()
        obs["tool_position_m"] = self._clip("tool_position_m", np.asarray(pose.position_m))
        obs["tool_rotation_6d"] = self._clip("tool_rotation_6d", pose.rotation[:, :2].T.reshape(6))
        wrench = robot.wrist_wrench()
        obs["wrist_wrench"] = self._clip("wrist_wrench", np.concatenate([wrench.force_n, wrench.torque_nm]))
        state = robot.effector_state()
        width = state.jaw_width_m if state.jaw_width_m is not None else 0.0
        obs["effector"] = self._clip("effector", np.array([state.command, state.closure, width]))
        if self.has_hand_joints:
            obs["hand_joints_rad"] = self._clip("hand_joints_rad", np.asarray(state.joint_positions_rad))
        return obs

    def _clip(self, key: str, value: NDArray) -> NDArray[np.float32]:
        box = self.space[key]
        assert isinstance(box, spaces.Box)
        clean = np.nan_to_num(np.asarray(value, dtype=np.float64), nan=0.0)
        return np.clip(clean, box.low, box.high).astype(np.float32)


__all__ = ["ObservationReader"]
