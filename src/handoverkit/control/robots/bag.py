"""`BagRobot`: a real robot's ROS bag played through the Robot interface, so that a pipeline's
perception and decisions run on what that robot sensed.

Each `tick()` moves the robot's clock one control period on and reads the bag up to it
(sensors/bag_stream.py); every sensor then reports the nearest earlier message of its topic:
camera frames (colour, depth, camera info, the pose from tf or a calibration), joint positions,
the wrist wrench (tared like a real one) and, with a tool frame in tf, the tool pose.

What a bag cannot say is stated, not invented:
- commands do nothing (the recording already holds the robot's motion), so what a pipeline
  decides after its first plan is what it would decide on these sensor readings, not on the
  motion it commanded;
- the tool pose comes from tf (`tool_frame`), else from the arm's kinematics over the recorded
  joints, else it stays at a fixed pose 0.4 m in front of the base, pointing down;
- IK uses the arm's kinematic model when one is given (the Panda's, for a Franka robot file);
  without one, any pose within `reach_m` of the base counts as reachable at the seed joints;
- the hand's state is the closure last commanded, as in free air (bags rarely hold a hand's
  state in a form that says whether it holds something), so sensing a hold will not succeed;
- the contact force on a person is estimated as the tared wrist force's magnitude.
"""
from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from handoverkit.control.robots.base import IKSolution, Indicator, Robot, Wrench
from handoverkit.control.robots.playback import PlaybackCommands
from handoverkit.core.camera import RGBDFrame
from handoverkit.core.effector import EffectorCommand, EffectorInfo, EffectorKind, EffectorState, Grip, SetClosure
from handoverkit.core.errors import ConfigError, SensorError, UnknownNameError
from handoverkit.core.geometry import Pose
from handoverkit.core.scan import LaserScan
from handoverkit.sensors.bag_stream import BagStream

FIXED_TOOL_POSE = Pose(position_m=(0.4, 0.0, 0.4), quat_wxyz=(0.0, 1.0, 0.0, 0.0))  # tool z along -world z
DEFAULT_JOINTS = 7
REACH_M = 0.85  # a Panda's reach, for IK without a kinematic model


class ArmKinematics(Protocol):
    """What the bag robot needs of an arm model (control/robots/panda_kinematics.py's PandaKinematics is one)."""

    lower_rad: NDArray[np.float64]
    upper_rad: NDArray[np.float64]
    home_rad: NDArray[np.float64]

    def forward(self, q_rad: NDArray[np.float64]) -> Pose: ...

    def solve(self, pose: Pose, q_seed_rad: NDArray[np.float64], *, max_iters: int = 300,
              tol_pos_m: float = 1e-3) -> IKSolution: ...


class _BagCamera:
    def __init__(self, robot: BagRobot, name: str) -> None:
        self.robot, self.name = robot, name

    def read(self) -> RGBDFrame:
        return self.robot.stream.frame(self.name)

    def close(self) -> None:
        pass


class BagRobot(PlaybackCommands, Robot):
    """See the module docstring. `stream` is opened by the caller and closed by `close()`."""

    def __init__(self, stream: BagStream, *, effector: EffectorInfo, control_period_s: float = 0.01,
                 kinematics: ArmKinematics | None = None, name: str = "bag") -> None:
        if not 0 < control_period_s <= 1.0:
            raise ConfigError(f"control_period_s must be in (0, 1] s, got {control_period_s}")
        self.stream, self.effector, self.kinematics, self.name = stream, effector, kinematics, name
        self._period_s = control_period_s
        self._ticks = 0
        self._t0_s = stream.time_s
        self._tare = np.zeros(3)
        self._command = 0.0
        self.indicator = Indicator.READY
        q0 = stream.joint_positions_rad()
        named = len(stream.topics.joint_names) or DEFAULT_JOINTS
        n = len(kinematics.home_rad) if kinematics is not None else (len(q0) if q0 is not None else named)
        if q0 is not None and len(q0) < n:
            raise SensorError(f"{stream.topics.joint_states}: {len(q0)} joint positions, the arm model has {n} joints; "
                              "name the arm's joints with --joint-names")
        self.joints = n
        self._home = (q0[:n] if q0 is not None else kinematics.home_rad if kinematics is not None else np.zeros(n)).copy()

    # ---- clock -----------------------------------------------------------------------------------
    @property
    def time_s(self) -> float:
        """Seconds since the bag's first message (the replay starts where every camera has sent)."""
        return self._t0_s + self._ticks * self._period_s

    @property
    def control_period_s(self) -> float:
        return self._period_s

    @property
    def finished(self) -> bool:
        return self.time_s >= self.stream.end_s

    def tick(self) -> None:
        self._ticks += 1
        self.stream.advance_to(self.time_s)

    # ---- sensing -----------------------------------------------------------------------------------
    def camera_names(self) -> tuple[str, ...]:
        return tuple(self.stream.cameras)

    def camera(self, name: str) -> _BagCamera:
        if name not in self.stream.cameras:
            raise UnknownNameError("camera", name, self.stream.cameras)
        return _BagCamera(self, name)

    def has_laser(self) -> bool:
        return self.stream.topics.laser is not None

    def laser_scan(self) -> LaserScan:
        scan = self.stream.laser_scan()
        if scan is None:
            raise SensorError(f"no laser scan on {self.stream.topics.laser} yet at {self.time_s:.3f} s")
        return scan

    def joint_positions_rad(self) -> NDArray[np.float64]:
        q = self.stream.joint_positions_rad()
        return self._home.copy() if q is None or len(q) < self.joints else q[: self.joints]

    def tool_pose(self) -> Pose:
        pose = self.stream.tool_pose()
        if pose is not None:
            return pose
        if self.kinematics is not None:
            return self.kinematics.forward(self.joint_positions_rad())
        return FIXED_TOOL_POSE

    def _wrench(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        w = self.stream.wrench()
        return (np.zeros(3), np.zeros(3)) if w is None else w

    def raw_wrist_force_n(self) -> NDArray[np.float64]:
        return self._wrench()[0]

    def set_wrist_tare(self, force_n: NDArray[np.float64]) -> None:
        self._tare = np.asarray(force_n, dtype=float).copy()

    def wrist_wrench(self) -> Wrench:
        force, torque = self._wrench()
        return Wrench(force_n=force - self._tare, torque_nm=torque)

    def contact_force_n(self) -> float:
        return float(np.linalg.norm(self.wrist_wrench().force_n))

    def effector_state(self) -> EffectorState:
        c = self._command
        if self.effector.kind is EffectorKind.PARALLEL_JAW:
            return EffectorState(command=c, closure=c, jaw_width_m=self.effector.max_aperture_m * (1.0 - c))
        return EffectorState(command=c, closure=c)

    # ---- kinematics ----------------------------------------------------------------------------------
    @property
    def home_joints_rad(self) -> NDArray[np.float64]:
        return self._home.copy()

    @property
    def joint_limits_rad(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        if self.kinematics is not None:
            return self.kinematics.lower_rad.copy(), self.kinematics.upper_rad.copy()
        return np.full(self.joints, -2 * np.pi), np.full(self.joints, 2 * np.pi)

    def solve_ik(self, pose: Pose, q_seed_rad: NDArray[np.float64], *, max_iters: int = 300,
                 tol_pos_m: float = 1e-3) -> IKSolution:
        if self.kinematics is not None:
            return self.kinematics.solve(pose, q_seed_rad, max_iters=max_iters, tol_pos_m=tol_pos_m)
        beyond = max(0.0, float(np.linalg.norm(pose.position_m)) - REACH_M)
        return IKSolution(q_rad=np.asarray(q_seed_rad, dtype=float).copy(), position_error_m=beyond,
                          rotation_error_rad=0.0, converged=beyond <= tol_pos_m)

    # ---- commands: the bag already holds the robot's motion (PlaybackCommands); the hand's is kept ------
    def command_effector(self, command: EffectorCommand) -> None:
        if isinstance(command, SetClosure):
            self._command = command.closure
        elif isinstance(command, Grip) and self.effector.max_aperture_m > 0:
            self._command = float(np.clip(1.0 - command.width_m / self.effector.max_aperture_m, 0.0, 1.0))

    def close(self) -> None:
        self.stream.close()


__all__ = ["FIXED_TOOL_POSE", "ArmKinematics", "BagRobot"]
