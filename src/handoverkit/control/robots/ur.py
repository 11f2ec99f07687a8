"""A Universal Robots arm (CB3 or e-Series) driven through ur-rtde.

Install the extra: `pip install 'handoverkit[ur]'`; ur_rtde is imported only when a `URRobot` is
made. Connecting uploads ur-rtde's control script, which takes the arm over: the pendant must be
in Remote Control and any running program is stopped.

docs/robots.md tables how each `Robot` call maps onto ur-rtde; `UR_RTDE_API` lists every name
used, and the tests check each against the installed library. `set_impedance` is NOT an
impedance controller: UR has no torque interface. It offers `forceMode(task_frame,
selection_vector, wrench, type, limits)`: along each selected axis of the task frame the arm moves
(at most at `limits`) until it applies `wrench`. Here every tool axis is selected and the wrench
is a spring's, K (target - pose), recomputed each period: compliant like Franka's impedance when
the arm is free, but only as stiff and as stable as the period, the sensor and UR's force-mode
gains allow, and blind to the posture. Tune it on hardware. There is no hand driver yet: UR arms
carry third-party hands (Robotiq, OnRobot) with their own protocols.

Untested without hardware: everything past the connection.
"""
from __future__ import annotations

import os
import sys
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from handoverkit.control.robots.base import IKSolution, ImpedanceGains, PeriodClock, RealArmDriver
from handoverkit.control.robots.robot_file import RobotFileCameras, RobotFileConfig
from handoverkit.core.effector import EffectorCommand, EffectorState
from handoverkit.core.errors import ConfigError, HandoverkitError, RobotConnectionError
from handoverkit.core.geometry import Pose, axis_angle_to_quat, matrix_to_quat, rotation_angle_rad
from handoverkit.sensors.base import CameraSource

UR_RTDE_API: dict[str, tuple[str, ...]] = {
    "RTDEReceiveInterface": ("getActualQ", "getActualTCPPose", "getActualTCPForce", "isProtectiveStopped",
                             "isEmergencyStopped", "disconnect"),
    "RTDEControlInterface": ("servoJ", "servoL", "servoStop", "forceMode", "forceModeSetDamping", "forceModeStop",
                             "stopJ", "zeroFtSensor", "getInverseKinematics", "getInverseKinematicsHasSolution",
                             "getForwardKinematics", "isProgramRunning", "stopScript", "disconnect"),
}

UR_HOME_RAD = (0.0, -1.9, 2.2, -1.87, -1.57, 0.0)  # tool down, as the simulated UR5e
_JOINT_LIMIT_RAD = 2 * np.pi  # every e-Series joint turns +-360 deg; the controller's safety limits still apply
_MAX_JOINT_SPEED_RADPS = 1.0
_MAX_TOOL_ROT_SPEED_RADPS = 1.0
_SERVO = {"lookahead_time": 0.1, "gain": 300.0}  # servoJ/servoL: smooth, moderate tracking
_FORCE_MODE_DAMPING = 0.1  # UR's 0..1 (default 0.005): a starting value, to be tuned on hardware
_MAX_SPRING_TORQUE_NM = 10.0
_STOP_DECEL_RADPS2 = 2.0


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


@contextmanager
def _native_stderr_quieted() -> Iterator[None]:
    """ur_rtde's C++ code prints a failed connection to stderr itself ("connect: Connection
    refused") before raising; the exception carries the message, so the duplicate is dropped."""
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


# ---- UR pose vectors: (x, y, z, rx, ry, rz) with an axis-angle rotation ---------------------------
def rotvec_from_matrix(R: NDArray[np.float64]) -> NDArray[np.float64]:
    q = matrix_to_quat(R)  # w >= 0: the rotation vector of the shorter way round
    s = np.linalg.norm(q[1:])
    return np.zeros(3) if s < 1e-12 else q[1:] / s * 2.0 * np.arctan2(s, q[0])


def matrix_from_rotvec(rv: ArrayLike) -> NDArray[np.float64]:
    rv = np.asarray(rv, dtype=float)
    angle = float(np.linalg.norm(rv))
    if angle < 1e-12:
        return np.eye(3)
    return Pose(position_m=(0.0, 0.0, 0.0), quat_wxyz=tuple(axis_angle_to_quat(rv / angle, angle))).rotation


def pose_from_ur(v: Sequence[float]) -> Pose:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = matrix_from_rotvec(v[3:6]), v[:3]
    return Pose.from_matrix(T)


def ur_from_pose(pose: Pose) -> list[float]:
    return [*pose.position_m, *rotvec_from_matrix(pose.rotation).tolist()]


def limit_tool_step(current: Pose, target: Pose, max_step_m: float, max_step_rad: float) -> Pose:
    """`target`, or the pose that far toward it from `current` (straight line, shortest rotation)."""
    p0, dp = np.array(current.position_m), np.array(target.position_m) - np.array(current.position_m)
    n = np.linalg.norm(dp)
    rv = rotvec_from_matrix(current.rotation.T @ target.rotation)
    angle = np.linalg.norm(rv)
    T = np.eye(4)
    T[:3, 3] = p0 + (dp * max_step_m / n if n > max_step_m else dp)
    T[:3, :3] = current.rotation @ matrix_from_rotvec(rv * max_step_rad / angle if angle > max_step_rad else rv)
    return Pose.from_matrix(T)


def spring_wrench(current: Pose, target: Pose, gains: ImpedanceGains, max_force_n: float) -> list[float]:
    """The wrench, in the target's (tool) frame, a spring of per-tool-axis stiffness would apply to
    pull the tool from `current` to `target`: what force mode is asked to apply each period."""
    R_t = target.rotation
    k = np.asarray(gains.stiffness, dtype=float)
    e_pos = R_t.T @ (np.array(target.position_m) - np.array(current.position_m))
    e_rot = -rotvec_from_matrix(R_t.T @ current.rotation)
    force, torque = k[:3] * e_pos, k[3:] * e_rot
    fn, tn = np.linalg.norm(force), np.linalg.norm(torque)
    force = force * (max_force_n / fn) if fn > max_force_n else force
    torque = torque * (_MAX_SPRING_TORQUE_NM / tn) if tn > _MAX_SPRING_TORQUE_NM else torque
    return [*force.tolist(), *torque.tolist()]


class URRobot(RealArmDriver):
    """A UR arm at the robot file's address; see the module docstring for what each call does."""

    def __init__(self, config: RobotFileConfig) -> None:
        try:
            import rtde_control
            import rtde_receive
        except ImportError:
            raise ConfigError("the UR backend needs ur-rtde; install the extra: pip install 'handoverkit[ur]'") from None
        self._config, self.name, self.effector = config, f"ur@{config.address}", config.effector.info()
        self._receive: Any = None  # ur-rtde's interfaces (untyped)
        self._control: Any = None
        try:
            with _native_stderr_quieted():
                self._receive = rtde_receive.RTDEReceiveInterface(config.address)
                self._control = rtde_control.RTDEControlInterface(config.address)
        except RuntimeError as exc:
            if self._receive is not None:
                self._receive.disconnect()
            raise RobotConnectionError(f"cannot reach the UR at {config.address}: {_one_line(exc)}") from None
        self._cameras = RobotFileCameras(config.cameras)
        self._tare = np.zeros(3)
        self._mode: str | None = None  # "servo" (servoJ/servoL) or "force" (forceMode)
        self._clock = PeriodClock(config.control_period_s)
        self._closed = False

    # ---- clock ----------------------------------------------------------------------------------
    def tick(self) -> None:
        """Wait for the next period, then report a stopped arm or control script."""
        self._clock.wait()
        if (self._receive.isProtectiveStopped() or self._receive.isEmergencyStopped()
                or not self._control.isProgramRunning()):
            self._mode = None
            raise HandoverkitError(f"the UR at {self._config.address} stopped (protective or emergency stop, or its "
                                   "control script ended): clear it on the pendant")

    # ---- sensing --------------------------------------------------------------------------------
    def camera_names(self) -> tuple[str, ...]:
        return self._cameras.names()

    def camera(self, name: str) -> CameraSource:
        return self._cameras.get(name)

    def joint_positions_rad(self) -> NDArray[np.float64]:
        return np.array(self._receive.getActualQ(), dtype=float)

    def tool_pose(self) -> Pose:
        return pose_from_ur(self._receive.getActualTCPPose())

    def _measured_wrench(self) -> NDArray[np.float64]:
        return -np.array(self._receive.getActualTCPForce(), dtype=float)

    def zero_ft_sensor(self) -> None:
        """Zero the arm's own F/T reading (arm at rest, nothing held); the software tare stays."""
        self._control.zeroFtSensor()

    def contact_force_n(self) -> float:
        """The tared wrist force: the UR's only external-force signal is its TCP force."""
        return float(np.linalg.norm(self.wrist_wrench().force_n))

    def effector_state(self) -> EffectorState:
        raise HandoverkitError(f"the UR driver drives no hand yet ({self.effector.name!r} in {self._config.source}): "
                               "a Robotiq or OnRobot driver is still to be written")

    # ---- kinematics -----------------------------------------------------------------------------
    @property
    def home_joints_rad(self) -> NDArray[np.float64]:
        return np.array(UR_HOME_RAD)

    @property
    def joint_limits_rad(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return np.full(6, -_JOINT_LIMIT_RAD), np.full(6, _JOINT_LIMIT_RAD)

    def solve_ik(self, pose: Pose, q_seed_rad: NDArray[np.float64], *, max_iters: int = 300, tol_pos_m: float = 1e-3) -> IKSolution:
        """The controller's closed-form IK, nearest the seed (`max_iters` does not apply)."""
        x, seed = ur_from_pose(pose), [float(v) for v in q_seed_rad]
        solvable = self._control.getInverseKinematicsHasSolution(x, seed)
        q = np.array(self._control.getInverseKinematics(x, seed) if solvable else seed)
        reached = pose_from_ur(self._control.getForwardKinematics(q.tolist()))
        pos_err = float(np.linalg.norm(np.array(reached.position_m) - np.array(pose.position_m)))
        rot_err = rotation_angle_rad(reached.rotation, pose.rotation)
        return IKSolution(q_rad=q, position_error_m=pos_err, rotation_error_rad=rot_err,
                          converged=pos_err <= tol_pos_m and rot_err < 1e-2)

    # ---- commands -------------------------------------------------------------------------------
    def command_effector(self, command: EffectorCommand) -> None:
        self.effector_state()  # raises: no hand driver

    def servo_joints(self, q_rad: NDArray[np.float64]) -> None:
        q = self._joint_target(q_rad, 6, "UR")
        self._enter("servo")
        dt = self.control_period_s
        q0 = self.joint_positions_rad()
        step = np.clip(q - q0, -_MAX_JOINT_SPEED_RADPS * dt, _MAX_JOINT_SPEED_RADPS * dt)
        self._control.servoJ((q0 + step).tolist(), 0.5, 0.5, dt, _SERVO["lookahead_time"], _SERVO["gain"])

    def track_tool(self, pose: Pose) -> bool:
        if not self._control.getInverseKinematicsHasSolution(ur_from_pose(pose), self.joint_positions_rad().tolist()):
            return False  # not sent: the controller would stop the arm on an unreachable servo target
        self._enter("servo")
        dt = self.control_period_s
        step = limit_tool_step(self.tool_pose(), pose, self._config.limits.max_speed_mps * dt,
                               _MAX_TOOL_ROT_SPEED_RADPS * dt)
        self._control.servoL(ur_from_pose(step), 0.25, 0.5, dt, _SERVO["lookahead_time"], _SERVO["gain"])
        return True

    def _force_mode(self, task_frame: Pose, wrench: list[float]) -> None:
        if self._mode != "force":
            self._enter("force")
            self._control.forceModeSetDamping(_FORCE_MODE_DAMPING)  # read when force mode starts
        v = self._config.limits.max_speed_mps
        self._control.forceMode(ur_from_pose(task_frame), [1] * 6, wrench, 2, [v, v, v, 1.0, 1.0, 1.0])

    def set_impedance(self, target: Pose, gains: ImpedanceGains, posture_rad: NDArray[np.float64] | None = None) -> None:
        """Force mode with a spring wrench (see the module docstring); `posture_rad` is ignored:
        a 6-joint arm has no redundancy to shape."""
        self._force_mode(target, spring_wrench(self.tool_pose(), target, gains, self._config.limits.contact_force_limit_n))

    def yield_to_contact(self) -> None:
        self._force_mode(self.tool_pose(), [0.0] * 6)

    def stop(self) -> None:
        mode, self._mode = self._mode, None
        if mode == "servo":
            self._control.servoStop()
        elif mode == "force":
            self._control.forceModeStop()
        if mode is not None:
            self._control.stopJ(_STOP_DECEL_RADPS2)

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        try:
            self.stop()
            self._control.stopScript()
        finally:
            self._control.disconnect()
            self._receive.disconnect()
            self._cameras.close()


__all__ = ["URRobot", "UR_RTDE_API", "limit_tool_step", "pose_from_ur", "spring_wrench", "ur_from_pose"]
