"""A Franka arm (Panda, FR3) with its Franka Hand, driven through franky-control.

Install the extra: `pip install 'handoverkit[franka]'`. franky is imported only when a
`FrankaRobot` is made, so nothing else in handoverkit needs it.

docs/robots.md tables how each `Robot` call maps onto franky; `FRANKY_API` lists every franky name
used, and the tests check each against the installed library. Two choices worth knowing: the
wrist wrench is libfranka's external-wrench estimate from the joint torque sensors
(`O_F_ext_hat_K`: the Franka has no wrist sensor), and impedance is franky's client-side
`CartesianImpedanceTrackingMotion`, its reference and gains updated every period.

franky refuses to change the control signal type (joint positions, Cartesian poses, torques) while
a motion runs, so switching between those commands first stops the arm.

Untested without hardware: everything past the connection. The tests check that connecting to a
loopback address fails with one line, that every name used here exists in franky, and the
kinematic model against the Panda's published geometry.
"""
from __future__ import annotations

from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

from handoverkit.control.robots.base import IKSolution, ImpedanceGains, PeriodClock, RealArmDriver
from handoverkit.control.robots.panda_kinematics import PandaKinematics
from handoverkit.control.robots.robot_file import RobotFileCameras, RobotFileConfig
from handoverkit.core.effector import EffectorCommand, EffectorKind, EffectorState, Grip, SetClosure
from handoverkit.core.errors import ConfigError, HandoverkitError, RobotConnectionError
from handoverkit.core.geometry import Pose
from handoverkit.sensors.base import CameraSource

# Every franky name this driver touches, by owner: the tests assert each exists in the installed franky.
FRANKY_API: dict[str, tuple[str, ...]] = {
    "franky": ("Robot", "Gripper", "Affine", "RobotPose", "JointMotion", "CartesianMotion", "JointStopMotion",
               "CartesianStopMotion", "TorqueStopMotion", "CartesianImpedanceTrackingMotion", "CartesianImpedanceGains",
               "CartesianReference", "PostureTask", "Exception"),
    "Robot": ("current_joint_state", "current_cartesian_state", "state", "move", "stop", "join_motion", "poll_motion",
              "recover_from_errors"),
    "RobotState": ("F_T_EE", "O_F_ext_hat_K"),
    "JointState": ("position",),
    "CartesianState": ("pose",),
    "RobotPose": ("end_effector_pose",),
    "Affine": ("matrix",),
    "Gripper": ("width", "max_width", "move_async", "grasp_async"),
    "CartesianImpedanceTrackingMotion": ("set_reference", "set_gains", "set_nullspace_gains", "get_nullspace_gains"),
    "CartesianImpedanceGains": ("diagonal", "stiffness", "damping"),
    "NullspaceGains": ("posture_stiffness",),
}

FRANKA_MAX_SPEED_MPS = 1.7  # the Panda's Cartesian speed limit: max_speed_mps is a fraction of it
_GRIPPER_SPEED_MPS = 0.1
_GRASP_EPSILON_M = 0.1  # accept any final width: hold sensing reads the width, not grasp()'s verdict
_POSTURE_STIFFNESS = 5.0  # N m/rad, nullspace pull toward the posture
_YIELD_DAMPING = (20.0, 20.0, 20.0, 2.0, 2.0, 2.0)  # N s/m, N m s/rad
_GAINS_TIME_CONSTANT_S = 0.02


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def tool_to_base_gains(R_base_tool: NDArray[np.float64], gains: ImpedanceGains) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """6x6 base-frame stiffness and damping from per-tool-axis stiffness (franky's controller works
    in the base frame); damping is `damping_ratio` times critical (2 sqrt(k)) per tool axis."""
    k = np.asarray(gains.stiffness, dtype=float)
    B = np.zeros((6, 6))
    B[:3, :3] = B[3:, 3:] = R_base_tool
    return B @ np.diag(k) @ B.T, B @ np.diag(2.0 * gains.damping_ratio * np.sqrt(k)) @ B.T


class FrankaRobot(RealArmDriver):
    """A Franka arm and Franka Hand at the robot file's address; see the module docstring."""

    def __init__(self, config: RobotFileConfig) -> None:
        if config.effector.kind is not EffectorKind.PARALLEL_JAW:
            raise ConfigError(f"{config.source}: effector.kind: the Franka driver drives a Franka Hand "
                              f"(parallel_jaw); got {config.effector.kind.value}")
        try:
            import franky
        except ImportError:
            raise ConfigError("the Franka backend needs franky-control; install the extra: "
                              "pip install 'handoverkit[franka]'") from None
        self._fr, self._config, self.name = franky, config, f"franka@{config.address}"
        self.effector = config.effector.info()
        factor = min(1.0, config.limits.max_speed_mps / FRANKA_MAX_SPEED_MPS)
        try:
            # The firmware's own collision reflex stops the arm at the configured contact force limit.
            self._robot = franky.Robot(config.address, relative_dynamics_factor=factor,
                                       default_force_threshold=config.limits.contact_force_limit_n)
            self._gripper = franky.Gripper(config.address)
            F_T_EE = np.array(self._robot.state.F_T_EE.matrix)
            max_width = float(self._gripper.max_width)
        except (franky.Exception, RuntimeError, OSError) as exc:
            raise RobotConnectionError(f"cannot reach the Franka at {config.address}: {_one_line(exc)}") from None
        self._kin = PandaKinematics(F_T_EE)
        self._max_width_m = max_width if max_width > 0.01 else config.effector.max_aperture_m
        self._cameras = RobotFileCameras(config.cameras)
        self._tare = np.zeros(3)
        self._mode: str | None = None  # the running signal type: "joint", "cartesian" or "torque"
        self._impedance: Any = None  # the running CartesianImpedanceTrackingMotion
        self._posture: NDArray[np.float64] | None = None
        self._yielding = False
        self._last_command: EffectorCommand | None = None
        self._command_closure = 0.0
        self._clock = PeriodClock(config.control_period_s)
        self._closed = False

    # ---- clock ----------------------------------------------------------------------------------
    def tick(self) -> None:
        """Wait for the next period, then surface any error of the running motion (a reflex)."""
        self._clock.wait()
        try:
            self._robot.poll_motion()
        except self._fr.Exception as exc:
            self._mode, self._impedance, self._posture, self._yielding = None, None, None, False
            raise HandoverkitError(f"the Franka at {self._config.address} aborted its motion: {_one_line(exc)}; "
                                   "clear it with recover_from_errors() once the arm is safe") from None

    def recover_from_errors(self) -> bool:
        """libfranka's automatic error recovery, needed after a reflex before the next motion."""
        return bool(self._robot.recover_from_errors())

    # ---- sensing --------------------------------------------------------------------------------
    def camera_names(self) -> tuple[str, ...]:
        return self._cameras.names()

    def camera(self, name: str) -> CameraSource:
        return self._cameras.get(name)

    def joint_positions_rad(self) -> NDArray[np.float64]:
        return np.array(self._robot.current_joint_state.position, dtype=float)

    def tool_pose(self) -> Pose:
        return Pose.from_matrix(np.array(self._robot.current_cartesian_state.pose.end_effector_pose.matrix))

    def _measured_wrench(self) -> NDArray[np.float64]:
        return np.array(self._robot.state.O_F_ext_hat_K, dtype=float)

    def contact_force_n(self) -> float:
        return float(np.linalg.norm(self._measured_wrench()[:3]))

    def effector_state(self) -> EffectorState:
        width = float(self._gripper.width)
        return EffectorState(command=self._command_closure, closure=float(np.clip(1.0 - width / self._max_width_m, 0, 1)),
                             jaw_width_m=width)

    # ---- kinematics -----------------------------------------------------------------------------
    @property
    def home_joints_rad(self) -> NDArray[np.float64]:
        return self._kin.home_rad.copy()

    @property
    def joint_limits_rad(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return self._kin.lower_rad.copy(), self._kin.upper_rad.copy()

    def solve_ik(self, pose: Pose, q_seed_rad: NDArray[np.float64], *, max_iters: int = 300, tol_pos_m: float = 1e-3) -> IKSolution:
        return self._kin.solve(pose, q_seed_rad, max_iters=max_iters, tol_pos_m=tol_pos_m)

    # ---- commands -------------------------------------------------------------------------------
    def command_effector(self, command: EffectorCommand) -> None:
        if command == self._last_command:  # loops resend the same command each period
            return
        if isinstance(command, SetClosure):
            self._gripper.move_async((1.0 - command.closure) * self._max_width_m, _GRIPPER_SPEED_MPS)
            self._command_closure = command.closure
        elif isinstance(command, Grip):
            self._gripper.grasp_async(command.width_m, _GRIPPER_SPEED_MPS, command.force_n, _GRASP_EPSILON_M,
                                      _GRASP_EPSILON_M)
            self._command_closure = float(np.clip(1.0 - command.width_m / self._max_width_m, 0, 1))
        else:
            raise ConfigError(f"the Franka Hand is a parallel jaw: it takes SetClosure or Grip, not {type(command).__name__}")
        self._last_command = command

    def servo_joints(self, q_rad: NDArray[np.float64]) -> None:
        q = self._joint_target(q_rad, 7, "Franka")
        self._enter("joint")
        q = np.clip(q, self._kin.lower_rad, self._kin.upper_rad)
        self._robot.move(self._fr.JointMotion(q, return_when_finished=False), asynchronous=True)

    def track_tool(self, pose: Pose) -> bool:
        """As in simulation: IK on the model decides whether the pose can be tracked closely (1 cm,
        0.1 rad); beyond that the arm is sent to the model's best effort toward it, which libfranka
        can reach, instead of a pose whose motion it would abort."""
        r = self.solve_ik(pose, self.joint_positions_rad(), max_iters=50, tol_pos_m=5e-4)
        close = r.position_error_m < 0.01 and r.rotation_error_rad < 0.1
        self._enter("cartesian")
        target = self._fr.RobotPose(self._fr.Affine((pose if close else self._kin.forward(r.q_rad)).matrix))
        self._robot.move(self._fr.CartesianMotion(target, return_when_finished=False), asynchronous=True)
        return close

    def _tracking_motion(self, posture: NDArray[np.float64] | None) -> Any:
        """The running impedance controller. It is started (from zero stiffness, rising with the
        gains' time constant) when none runs or when a new posture is asked for: a new motion of
        the same signal type takes over from the old one without a stop."""
        running = cast(NDArray[np.float64], self._posture)  # set with the running motion
        if self._impedance is not None and (posture is None or np.allclose(posture, running, atol=0.05)):
            return self._impedance
        fr = self._fr
        posture = self.joint_positions_rad() if posture is None else np.array(posture, dtype=float)
        motion = fr.CartesianImpedanceTrackingMotion(
            translational_stiffness=0.0, rotational_stiffness=0.0, posture_task=fr.PostureTask(posture, _POSTURE_STIFFNESS),
            lower_joint_limits=self._kin.lower_rad, upper_joint_limits=self._kin.upper_rad,
            gains_time_constant=_GAINS_TIME_CONSTANT_S)
        motion.set_reference(fr.CartesianReference(fr.Affine(self.tool_pose().matrix)))
        self._robot.move(motion, asynchronous=True)
        self._impedance, self._posture, self._yielding = motion, posture, False
        return motion

    def _set_posture_stiffness(self, motion: Any, stiffness: float) -> None:
        nullspace = motion.get_nullspace_gains()
        nullspace.posture_stiffness = np.full(7, stiffness)
        motion.set_nullspace_gains(nullspace)

    def set_impedance(self, target: Pose, gains: ImpedanceGains, posture_rad: NDArray[np.float64] | None = None) -> None:
        self._enter("torque")
        motion = self._tracking_motion(posture_rad)
        if self._yielding:
            self._set_posture_stiffness(motion, _POSTURE_STIFFNESS)
            self._yielding = False
        K, D = tool_to_base_gains(self.tool_pose().rotation, gains)
        g = self._fr.CartesianImpedanceGains.diagonal(np.zeros(6))
        g.stiffness, g.damping = K, D
        motion.set_reference(self._fr.CartesianReference(self._fr.Affine(target.matrix)))
        motion.set_gains(g)

    def yield_to_contact(self) -> None:
        """Zero stiffness, Cartesian damping only, no posture pull: libfranka's torque interface
        compensates gravity itself, so the arm floats and a push moves it at once."""
        self._enter("torque")
        motion = self._tracking_motion(None)
        if not self._yielding:
            motion.set_gains(self._fr.CartesianImpedanceGains.diagonal(np.zeros(6), np.array(_YIELD_DAMPING)))
            self._set_posture_stiffness(motion, 0.0)
            self._yielding = True

    def stop(self) -> None:
        """Bring the running motion to rest with its own stop motion (blocking); if that fails,
        preempt it with `Robot.stop()`. Once no motion runs, libfranka holds the arm in place."""
        stops = {"joint": "JointStopMotion", "cartesian": "CartesianStopMotion", "torque": "TorqueStopMotion"}
        mode, self._mode, self._impedance, self._posture, self._yielding = self._mode, None, None, None, False
        if mode is None:
            return
        try:
            self._robot.move(getattr(self._fr, stops[mode])(), asynchronous=False)
        except self._fr.Exception:
            self._robot.stop()
            try:
                self._robot.join_motion(1.0)
            except self._fr.Exception:
                pass  # the preempted motion reports the preemption itself

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        try:
            self.stop()
        finally:
            self._cameras.close()


__all__ = ["FRANKY_API", "FrankaRobot", "PandaKinematics", "tool_to_base_gains"]
