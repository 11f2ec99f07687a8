"""`SimRobot`: the Robot interface over a MuJoCo SimWorld, playing the part of a real arm's driver.

What it reports is what the robot's own sensors would: rendered (noisy) camera frames, joint
positions, the tool pose from the kinematics, the wrist F/T reading, the hand's joint positions.
Two deviations from a real arm, both written down in docs/architecture.md: `contact_force_n` is
the simulator's robot-to-human contact force (the role a tactile skin or the arm's external-force
estimate plays on hardware), and the commands take effect at once, one physics step per tick.
Ground truth (object pose, whether the hand holds it, the giver's state) is not reachable from
here: the judge in bench reads it from the world it built.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import mujoco
import numpy as np
from numpy.typing import NDArray

from handoverkit.control.ik import SiteIK
from handoverkit.control.impedance import CartesianImpedance
from handoverkit.control.planning import RRTConnectPlanner
from handoverkit.control.robots import sim_effectors as ec
from handoverkit.control.robots.base import IKSolution, ImpedanceGains, Indicator, Robot, Wrench, named_camera
from handoverkit.core.effector import (
    EffectorCommand,
    EffectorInfo,
    EffectorKind,
    EffectorState,
    Grip,
    SetClosure,
    SetJoints,
    SetPinch,
)
from handoverkit.core.errors import ConfigError, PlanningError
from handoverkit.core.geometry import Pose
from handoverkit.core.scan import LaserScan
from handoverkit.sensors.base import CameraSource
from handoverkit.sensors.sim_source import SimCameraSource
from handoverkit.sim.scene import ROBOT_BASE_M
from handoverkit.sim.world import SimWorld

JOINT_TARGET_MIN_RAD = 0.2  # joint targets nearer 0 than this are not read for blocking
YIELD_DAMPING = 20.0  # N m s/rad per joint while yielding: brakes the arm within a control period


class SimRobot(Robot):
    def __init__(self, world: SimWorld, *, camera_noise: bool = True) -> None:
        self._world = world
        w, m = world, world.model
        e = w.scene.effector
        self.name = f"sim-{w.scene.config.arm}"
        self._ik = SiteIK(m, w.tcp_site, w.arm_joints)
        self._home = w.data.qpos[w.arm_qpos].copy()
        self._free_closed = _free_closed_joints(w)
        self._free_closed_qadr = np.array([w.model.jnt_qposadr[j] for j in self._free_closed], dtype=np.int64)
        self._pinch = _pinch(w)
        self.effector = EffectorInfo(name=e.name, kind=e.kind, max_aperture_m=e.max_aperture_m,
                                     closing_reach_m=_closing_reach(w) if e.kind is EffectorKind.SOFT else 0.0,
                                     pinch_point_tool_m=None if self._pinch is None else self._pinch.point_tool_m,
                                     pinch_reach_m=0.0 if self._pinch is None else self._pinch.reach_m,
                                     pinch_gaps_m=() if self._pinch is None else self._pinch.gaps_m,
                                     preshape_closure=e.preshape_closure)
        self._cameras = {c.mount.name: SimCameraSource(w, c.mount.name, noise=camera_noise) for c in w.scene.cameras}
        self._tare = np.zeros(3)
        self._planner: RRTConnectPlanner | None = None  # built on the first plan_joint_path
        self._plans = 0
        self._mode = "servo"
        self._q_target = self._home.copy()
        self._tracker_q = self._home.copy()
        self._impedance: CartesianImpedance | None = None
        self._impedance_target: Pose | None = None
        self._closure_cmd = 0.0
        self._joint_targets: NDArray[np.float64] | None = None  # the last SetJoints posture
        self.indicator = Indicator.READY

    # ---- clock ---------------------------------------------------------------------------------
    @property
    def time_s(self) -> float:
        return self._world.time_s

    @property
    def control_period_s(self) -> float:
        return self._world.dt

    def tick(self) -> None:
        w = self._world
        if self._mode == "impedance":
            # both set by set_impedance(), which enters this mode
            cast(CartesianImpedance, self._impedance).apply(w.data, cast(Pose, self._impedance_target))
        elif self._mode == "yield":
            d = w.data
            tau = d.qfrc_bias[w.arm_dofs] - YIELD_DAMPING * d.qvel[w.arm_dofs]
            lo, hi = w.model.actuator_ctrlrange[w.arm_actuators].T
            d.ctrl[w.arm_actuators] = np.clip(tau, lo, hi)
        else:
            w.apply_joint_servo(self._q_target)
        w.step()

    # ---- sensing ---------------------------------------------------------------------------------
    def camera_names(self) -> tuple[str, ...]:
        return tuple(self._cameras)

    def camera(self, name: str) -> CameraSource:
        return named_camera(self._cameras, name)

    def base_pose(self) -> Pose:
        return Pose(position_m=ROBOT_BASE_M, quat_wxyz=(1.0, 0.0, 0.0, 0.0))  # world-aligned on the table

    def plan_joint_path(self, q_goal_rad: NDArray[np.float64], *, time_budget_s: float = 1.0,
                        algorithm: str = "rrt-connect") -> NDArray[np.float64]:
        """RRT-Connect (OMPL) in the arm's joint space on the scene's model, with the safety margin
        around people; the object in the hand is left out of the checks (it touches the pads)."""
        from handoverkit.control.planning import CollisionChecker, PlannerConfig

        w = self._world
        config = PlannerConfig(time_budget_s=time_budget_s, algorithm=algorithm)
        if self._planner is None or self._planner.config != config:
            checker = CollisionChecker(w.model, w.arm_joints, ignore_bodies=("object",))
            self._planner = RRTConnectPlanner(checker, config)
        self._planner.checker.set_scene_state(w.data.qpos.copy())
        res = self._planner.plan(self.joint_positions_rad(), np.asarray(q_goal_rad, dtype=float), seed=self._plans)
        self._plans += 1
        if not res.solved:
            raise PlanningError(res.reason or f"{algorithm} found no path")
        return res.path_rad

    def has_laser(self) -> bool:
        return self._world.receiver is not None

    def laser_scan(self) -> LaserScan:
        if not self.has_laser():
            return super().laser_scan()
        return self._world.laser_scan()

    def joint_positions_rad(self) -> NDArray[np.float64]:
        w = self._world
        return cast(NDArray[np.float64], w.data.qpos[w.arm_qpos].copy())

    def tool_pose(self) -> Pose:
        return self._world.tcp_pose()

    def raw_wrist_force_n(self) -> NDArray[np.float64]:
        return self._world.wrist_force_world_n()

    def set_wrist_tare(self, force_n: NDArray[np.float64]) -> None:
        self._tare = np.asarray(force_n, float).copy()

    def wrist_wrench(self) -> Wrench:
        force, torque = self._world.wrist_wrench_world()
        return Wrench(force_n=force - self._tare, torque_nm=torque)

    def contact_force_n(self) -> float:
        return self._world.human_contact_force_n()

    def effector_state(self) -> EffectorState:
        w, kind = self._world, self.effector.kind
        if kind is EffectorKind.PARALLEL_JAW:
            width = ec.jaw_width_m(w)
            return EffectorState(command=self._closure_cmd, closure=float(1.0 - width / self.effector.max_aperture_m),
                                 jaw_width_m=width)
        q = w.data.qpos[self._free_closed_qadr]
        free = np.array(list(self._free_closed.values()))
        frac = np.clip(np.divide(q, free, out=np.zeros_like(q), where=np.abs(free) > 1e-6), -0.5, 1.5)
        if self._joint_targets is not None:
            # Joint targets (a grasp taxonomy's closure): each joint's closure is how far it got to
            # its own target, so a joint the object holds back reads below 1 and a free one about
            # 1; joints commanded to stay near 0 (abduction, a finger kept out) cannot be blocked.
            t = self._joint_targets
            frac = np.where(np.abs(t) > JOINT_TARGET_MIN_RAD,
                            np.clip(np.divide(q, t, out=np.ones_like(q), where=np.abs(t) > 1e-6), -0.5, 1.5), 1.0)
        return EffectorState(command=self._closure_cmd, closure=float(frac.mean()) if frac.size else 0.0,
                             joint_positions_rad=tuple(float(v) for v in q), joint_closures=tuple(float(v) for v in frac))

    # ---- kinematics --------------------------------------------------------------------------------
    @property
    def home_joints_rad(self) -> NDArray[np.float64]:
        return cast(NDArray[np.float64], self._home.copy())

    @property
    def joint_limits_rad(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return self._ik.lo.copy(), self._ik.hi.copy()

    def solve_ik(self, pose: Pose, q_seed_rad: NDArray[np.float64], *, max_iters: int = 300, tol_pos_m: float = 1e-3) -> IKSolution:
        return self._ik.solve(pose, q_seed_rad, self._world.data.qpos.copy(), max_iters=max_iters, tol_pos_m=tol_pos_m)

    # ---- commands -----------------------------------------------------------------------------------
    def command_effector(self, command: EffectorCommand) -> None:
        w = self._world
        if isinstance(command, SetClosure):
            self._closure_cmd = command.closure
            self._joint_targets = None
            w.set_effector(command.closure)
        elif isinstance(command, Grip):
            ec.grip(w, command.width_m, command.force_n)
            self._closure_cmd = 1.0 - command.width_m / self.effector.max_aperture_m
        elif isinstance(command, SetJoints):
            q = np.asarray(command.q_rad, float)
            ec.set_hand_configuration(w, q)
            # The commanded closure of a posture: its mean fraction of the free-air closed posture
            # (what `closure` measures), so that hold sensing sees the hand closing.
            free = np.array(list(self._free_closed.values()))
            self._closure_cmd = float(np.clip(np.divide(q, free, out=np.zeros_like(q), where=np.abs(free) > 1e-6),
                                              0.0, 1.5).mean()) if len(free) == len(q) else float("nan")
            self._joint_targets = q if len(free) == len(q) else None
        elif isinstance(command, SetPinch):
            if self._pinch is None:
                raise ConfigError(f"{self.effector.name} has no pinch synergy; it takes SetClosure")
            w.data.ctrl[w.ee_actuators] = 0.0
            w.data.ctrl[self._pinch.actuator] = command.closure * self._pinch.force_n
            self._closure_cmd = command.closure
            # Hold sensing reads each joint against where the pinch takes it; the fingers it
            # leaves open read 1 (cannot be blocked).
            self._joint_targets = np.array([self._pinch.angles.get(j, 0.0) for j in self._free_closed])
        else:
            raise ConfigError(f"unknown effector command {command!r}; accepted: SetClosure, Grip, SetJoints, SetPinch")

    def servo_joints(self, q_rad: NDArray[np.float64]) -> None:
        self._mode, self._q_target = "servo", np.asarray(q_rad, float).copy()
        self._tracker_q = self._q_target.copy()

    def track_tool(self, pose: Pose) -> bool:
        if self._mode != "servo":  # leaving torque control: track from where the arm is
            self._tracker_q = self.joint_positions_rad()
        r = self._ik.solve(pose, self._tracker_q, self._world.data.qpos.copy(), max_iters=20, tol_pos_m=5e-4,
                           tol_rot_rad=5e-3)
        self._tracker_q = r.q_rad  # the best effort even when not converged: the next period starts closer
        self._mode, self._q_target = "servo", r.q_rad.copy()
        return r.position_error_m < 0.01 and r.rotation_error_rad < 0.1

    def set_impedance(self, target: Pose, gains: ImpedanceGains, posture_rad: NDArray[np.float64] | None = None) -> None:
        w = self._world
        if self._impedance is None or self._impedance.config != gains or self._mode != "impedance":
            self._impedance = CartesianImpedance(w.model, w.tcp_site, w.arm_dofs, w.arm_actuators, gains)
            self._impedance.posture_rad = self.joint_positions_rad() if posture_rad is None else np.asarray(posture_rad)
        elif posture_rad is not None:
            self._impedance.posture_rad = np.asarray(posture_rad)
        self._mode, self._impedance_target = "impedance", target

    def yield_to_contact(self) -> None:
        self._mode = "yield"

    def stop(self) -> None:
        self._mode = "servo"
        self._q_target = self.joint_positions_rad()
        self._tracker_q = self._q_target.copy()

    def show(self, indicator: Indicator) -> None:
        self.indicator = indicator

    def close(self) -> None:
        for cam in self._cameras.values():
            cam.close()


def _free_closed_joints(world: SimWorld) -> dict[int, float]:
    """Hand joint id -> the angle it reaches when the hand closes in free air (rad).

    Soft hand: each tendon joint rests where its spring balances its share of the full tendon
    pull (pulley x force / stiffness, within its range). Dexterous hand: the closed posture's
    command. Parallel jaw: none (its closure is read from the jaw width)."""
    m, e = world.model, world.scene.effector
    if e.kind is EffectorKind.SOFT:
        from handoverkit.sim.effectors.soft import free_angles

        return free_angles(m, "ee/synergy", float(e.ctrl_close[0]))
    if e.kind is EffectorKind.DEXTEROUS:
        return {int(m.actuator_trnid[a, 0]): float(c) for a, c in zip(world.ee_actuators, e.ctrl_close)}
    return {}


@dataclass(frozen=True)
class _PinchSynergy:
    actuator: int
    force_n: float
    angles: dict[int, float]  # joint id -> where the full pinch pull takes it in free air
    point_tool_m: tuple[float, float, float]
    reach_m: float
    gaps_m: tuple[float, ...]  # pad gap at closures 0, 0.1, ..., 1


def _pinch(world: SimWorld) -> _PinchSynergy | None:
    """The soft hand's second synergy, if its model has a tendon "pinch" with an actuator."""
    m = world.model
    if world.scene.effector.kind is not EffectorKind.SOFT or mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TENDON, "ee/pinch") < 0:
        return None
    from handoverkit.sim.effectors.soft import (
        closing_reach_m,
        free_angles,
        pinch_gaps_m,
        pinch_meeting,
        tendon_actuator,
    )

    act = tendon_actuator(m, m.tendon("ee/pinch").id)
    f = float(m.actuator_ctrlrange[act, 1])
    meet, point = pinch_meeting(m, world.tcp_site)
    # the pinch sweeps the hand only until the tips meet (on the object, or each other)
    return _PinchSynergy(actuator=act, force_n=f, angles=free_angles(m, "ee/pinch", f), point_tool_m=point,
                         reach_m=closing_reach_m(m, world.tcp_site, np.linspace(0.0, meet, 11), tendon="ee/pinch"),
                         gaps_m=pinch_gaps_m(m, np.linspace(0.0, 1.0, 11)))


def _closing_reach(world: SimWorld) -> float:
    from handoverkit.sim.effectors.soft import closing_reach_m

    return closing_reach_m(world.model, world.tcp_site, np.linspace(0.0, 1.0, 21))


__all__ = ["SimRobot"]
