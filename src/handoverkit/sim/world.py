"""The running simulation: stepping, the giver's behaviour, contact forces, rendering, ground truth."""
from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Literal, cast, overload

import mujoco
import numpy as np
from numpy.typing import NDArray

from handoverkit.core.camera import RGBDFrame
from handoverkit.core.errors import SceneError, SimulationError, UnknownNameError
from handoverkit.core.geometry import Pose, quat_multiply
from handoverkit.sim.config import GiverConfig, HoldType
from handoverkit.sim.depth_noise import apply_depth_noise
from handoverkit.sim.giver import GiverPlacement, GripFeel, posture_vector
from handoverkit.sim.laser import LaserScan, LaserScannerConfig, SimLaserScanner
from handoverkit.sim.receiver import Receiver
from handoverkit.sim.receiver_take import TakePoint, take_point
from handoverkit.sim.rendering import sized_renderer
from handoverkit.sim.scene import TABLE_TOP_M, BuiltScene, CameraHandle

SETTLE_S = 0.4  # the giver closes its fingers on the object before an episode starts
RELEASE_RETREAT_M = 0.12
HOLD_FORCE_N = 5.0  # grip force the giver must feel before counting the object as taken
RELEASE_RETREAT_S = 0.6
RELEASE_OPEN_S = 0.25  # the fingers open this long before the hand withdraws
CAUGHT_FORCE_N = 20.0  # the robot presses the withdrawing hand this hard: it holds still (a finger is caught)
TAKE_DISTANCE_M = 0.05  # the receiver's palm centre this close to the object closes the hand on it
PRESENTED_ABOVE_TABLE_M = 0.1  # an object lifted this far off the table counts as presented
PRESENTED_SPEED_MPS = 0.03  # ... once it moves slower than this (a person waits for the robot to stop)
PRESENTED_STILL_S = 0.3  # ... for this long
LASER_POSITION_M = (0.45, 0.0)  # world x, y of the 2D scanner, just in front of the table
# MuJoCo's camera frame looks along -z with y up; the optical frame looks along +z with y down.
_R_CAM_OPTICAL = np.diag([1.0, -1.0, -1.0])


class GiverState(str, Enum):
    HOLDING = "holding"
    RELEASED = "released"


@dataclass(frozen=True, kw_only=True)
class GroundTruth:
    """What the simulator knows; for evaluation and data generation, never for a pipeline under test."""

    object_pose: Pose
    hand_keypoints_m: NDArray[np.float64]  # 21 x 3 in the world, MediaPipe order
    palm_pose: Pose


@dataclass
class _ContactTable:
    """One state's contacts, and the answers already given about them (a memo: mutable)."""
    version: int
    geom1: NDArray[np.int32]
    geom2: NDArray[np.int32]
    normal_force_n: NDArray[np.float64]
    # (class a, class b) -> _pair_force_n's answer: the step, the robot's safety check and the
    # judge each ask for the force on the human of the same state
    pairs: dict[tuple[str, str], tuple[NDArray[np.bool_], float]] = field(default_factory=dict)
    grasp: tuple[frozenset[int], float] | None = None  # grasp_contacts of this state, once asked
    holds: bool | None = None  # robot_holds_object of this state, once asked


def _dense_block_index(model: mujoco.MjModel, dofs: NDArray[np.int64]) -> NDArray[np.int64]:
    """Where each entry of the `dofs` x `dofs` block of the dense inertia matrix lies in the sparse
    `MjData.M`: the servo reads its block every period without building the whole nv x nv matrix
    (`mj_fullM` copies entries, so the values are the same)."""
    scratch = mujoco.MjData(model)
    scratch.M[:] = np.arange(1, scratch.M.size + 1)
    dense = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, scratch, dense)
    index = dense[np.ix_(dofs, dofs)].astype(np.int64) - 1
    if (index < 0).any():
        raise SimulationError("the arm's joints are not one serial chain: its inertia block has structural zeros")
    return index


class SimWorld:
    """One episode's simulation state. Deterministic for a given scene and seed."""

    def __init__(self, scene: BuiltScene, seed: int = 0) -> None:
        self.scene, self.model = scene, scene.model
        self.data = mujoco.MjData(self.model)
        self.rng = np.random.default_rng(seed)
        m = self.model
        self.arm_joints = [j for j in range(m.njnt) if m.joint(j).name.startswith("arm/")]
        self.arm_qpos = np.array([m.jnt_qposadr[j] for j in self.arm_joints])
        self.arm_dofs = np.array([m.jnt_dofadr[j] for j in self.arm_joints])
        self._arm_inertia_index = _dense_block_index(m, self.arm_dofs)
        self.arm_actuators = np.array([a for a in range(m.nu) if m.actuator(a).name.startswith("arm/")])
        self.ee_actuators = np.array([a for a in range(m.nu) if m.actuator(a).name.startswith("ee/")])
        self.tcp_site = m.site("ee/tcp").id
        self.object_body = m.body("object").id
        body_names = [m.body(m.geom_bodyid[g]).name for g in range(m.ngeom)]
        self._geom_names = [m.geom(g).name for g in range(m.ngeom)]
        self.robot_geoms = {g for g, n in enumerate(body_names) if n.startswith(("arm/", "ee/"))}
        self.human_geoms = {g for g, n in enumerate(body_names) if n.startswith(("giver/", "receiver/"))}
        self.giver_geoms = {g for g, n in enumerate(body_names) if n.startswith("giver/")}
        self.object_geoms = {g for g in range(m.ngeom) if m.geom_bodyid[g] == self.object_body}
        self.grasp_geoms = {m.geom(f"ee/{n}").id for n in scene.effector.contact_geoms}
        self._is_robot, self._is_human, self._is_giver, self._is_object, self._is_grasp = (
            np.isin(np.arange(m.ngeom), sorted(g)) for g in (self.robot_geoms, self.human_geoms, self.giver_geoms,
                                                             self.object_geoms, self.grasp_geoms))
        self._geom_class = {"robot": self._is_robot, "not-robot": ~self._is_robot, "human": self._is_human,
                            "giver": self._is_giver, "object": self._is_object}
        self._version = 0  # bumped by every change of state: the contact table is made once per state
        self._contact_table: _ContactTable | None = None
        self._object_weight_n = float(m.body_subtreemass[self.object_body] * np.linalg.norm(m.opt.gravity))
        self.giver_state = GiverState.HOLDING
        # Fault injection (bench/faults.py): the giver's hand displaced from its offer (a jerk, a
        # withdrawal, a push back), and a giver who never lets go.
        self.giver_offset_m = np.zeros(3)
        self.giver_keeps_hold = False
        self._held_since_s: float | None = None
        self._release_time_s: float | None = None
        self.grip_feel = GripFeel()  # what the giver feels of a pull on the object
        self._renderers: dict[tuple[int, int, bool], mujoco.Renderer] = {}
        self.max_human_force_n = 0.0
        self.grip_eq = None
        if scene.placement is not None:
            self.giver_mocap = m.body_mocapid[m.body("giver/root").id]
            self._giver_palm = m.body("giver/palm").id
            self.giver_actuators = {m.actuator_trnid[a, 0]: a for a in range(m.nu)
                                    if m.actuator(a).name.startswith("giver/")}
            eq = [e for e in range(m.neq) if m.equality(e).name == "giver_grip"]
            self.grip_eq = eq[0] if eq else None
            posture = posture_vector(cast(GiverConfig, scene.config.giver).hold, m, prefix="giver/")
            for jid, a in self.giver_actuators.items():
                self.data.ctrl[a] = posture.get(jid, 0.0)
        self.receiver: Receiver | None = None
        self.receiver_take: TakePoint | None = None  # where and when the receiver took the object
        self.receiver_take_time_s: float | None = None
        self.receiver_take_quat_wxyz: tuple[float, ...] | None = None  # the object's orientation then
        self._last_object_m: NDArray | None = None
        self._still_s = 0.0
        if scene.config.receiver is not None:
            self.receiver = Receiver(m, self.data, scene.config.receiver)
            # A safety lidar at shin height at the table's front edge, looking at the person.
            self.laser: SimLaserScanner = SimLaserScanner(m, LaserScannerConfig(position_m=LASER_POSITION_M), exclude_body=-1)
        self._ft_force = m.sensor("wrist_force").id
        self._ft_torque = m.sensor("wrist_torque").id
        self._ft_site = m.site("ft_sensor").id
        self.reset()

    # ---- time and stepping ---------------------------------------------------------------
    @property
    def time_s(self) -> float:
        return float(self.data.time)

    @property
    def dt(self) -> float:
        return float(self.model.opt.timestep)

    def reset(self) -> None:
        ctrl = self.data.ctrl.copy()
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = self.scene.home_qpos
        self.data.ctrl[:] = ctrl
        self._start_giver_where_its_motion_starts()
        for a, v in zip(self.ee_actuators, self.scene.effector.ctrl_open):
            self.data.ctrl[a] = v
        mujoco.mj_forward(self.model, self.data)
        self.hold_arm_ctrl = None
        # Settle with the arm held at home by gravity compensation and a joint servo.
        q_home = self.data.qpos[self.arm_qpos].copy()
        for _ in range(int(SETTLE_S / self.dt)):
            self.apply_joint_servo(q_home)
            mujoco.mj_step(self.model, self.data)
        self.data.time = 0.0
        self._version += 1
        self.max_human_force_n = 0.0

    def _start_giver_where_its_motion_starts(self) -> None:
        """A recorded giver starts away from its offer (it approaches): the hand and the object it
        holds start there together, as the built scene places them at the offer."""
        if self.scene.placement is None:
            return
        start = cast(GiverConfig, self.scene.config.giver).offset_m(0.0)
        if not np.any(start):
            return
        self.data.mocap_pos[self.giver_mocap] += start
        adr = self.model.jnt_qposadr[self.model.body_jntadr[self.object_body]]
        self.data.qpos[adr:adr + 3] += start

    def apply_joint_servo(self, q_target: NDArray, qd_target: NDArray | None = None,
                          kp: float = 400.0, kd: float = 40.0) -> None:
        """Computed-torque joint servo: tau = M (kp e - kd e_dot) + bias, clipped to the motors' limits."""
        m, d = self.model, self.data
        q, qd = d.qpos[self.arm_qpos], d.qvel[self.arm_dofs]
        qd_ref = np.zeros_like(q) if qd_target is None else qd_target
        Ma = d.M[self._arm_inertia_index]  # the arm's block of the inertia, read from the sparse matrix
        tau = Ma @ (kp * (q_target - q) + kd * (qd_ref - qd)) + d.qfrc_bias[self.arm_dofs]
        lo, hi = m.actuator_ctrlrange[self.arm_actuators].T
        d.ctrl[self.arm_actuators] = np.clip(tau, lo, hi)

    def set_effector(self, closure: float) -> None:
        """0 = open, 1 = closed, linear between the model's open and close commands."""
        e = self.scene.effector
        for a, lo, hi in zip(self.ee_actuators, e.ctrl_open, e.ctrl_close):
            self.data.ctrl[a] = lo + float(np.clip(closure, 0, 1)) * (hi - lo)

    def step(self) -> None:
        """One physics step, with the giver moving and releasing by its rule."""
        if self.scene.placement is not None:
            self._update_giver()
        if self.receiver is not None:
            self._update_receiver()
        mujoco.mj_step(self.model, self.data)
        self._version += 1
        force = self.human_contact_force_n()
        self.max_human_force_n = max(self.max_human_force_n, force)
        if not np.all(np.isfinite(self.data.qpos)) or np.abs(self.data.qvel).max() > 1e3:
            raise SimulationError(f"physics diverged at t={self.time_s:.3f} s (NaN or exploding velocity)")

    # ---- giver ------------------------------------------------------------------------------
    def _update_giver(self) -> None:
        # only called for a scene with a giver
        cfg, placement, d = cast(GiverConfig, self.scene.config.giver), cast(GiverPlacement, self.scene.placement), self.data
        pos = placement.root_position_m + cfg.offset_m(self.time_s) + self.giver_offset_m
        if self.giver_state is GiverState.HOLDING:
            if self.robot_holds_object():
                self._held_since_s = self._held_since_s if self._held_since_s is not None else self.time_s
                if (self.time_s - self._held_since_s >= cfg.release_after_s and not self.giver_keeps_hold
                        and (cfg.release_pull_n == 0 or self.grip_eq is None or self.grip_feel.pulled(cfg.release_pull_n))):
                    self._release()
            else:
                self._held_since_s = None
            grip = self._grip_force_n() if cfg.release_pull_n > 0 else None  # felt only by a giver who waits for a pull
            if grip is not None:
                palm = self._giver_palm
                place = d.xmat[palm].reshape(3, 3).T @ (d.xpos[self.object_body] - d.xpos[palm])
                self.grip_feel.update(np.concatenate([grip, self._giver_contact_force_n()]), place, self.dt)
        else:
            # After letting go the hand opens, then withdraws along the forearm: a hand that pulled
            # away with its fingers still closed would drag the object out of the robot's grasp.
            # A person whose finger is caught stops withdrawing instead of pulling harder.
            since = self.time_s - cast(float, self._release_time_s) - RELEASE_OPEN_S
            if since > 0 and self.human_contact_force_n() >= CAUGHT_FORCE_N:
                self._caught_s += self.dt
            frac = float(np.clip((since - self._caught_s) / RELEASE_RETREAT_S, 0.0, 1.0))
            R = Pose(position_m=(0, 0, 0), quat_wxyz=tuple(placement.root_quat_wxyz)).rotation
            away = -R[:, 2] if cfg.hold is not HoldType.OPEN_PALM else np.array([0.0, 0.0, -1.0])
            pos = self._release_pos + frac * RELEASE_RETREAT_M * away
        d.mocap_pos[self.giver_mocap] = pos
        d.mocap_quat[self.giver_mocap] = placement.root_quat_wxyz

    def _grip_force_n(self) -> NDArray[np.float64] | None:
        """The force in the giver's grip (its weld's translational rows, world axes); None without one."""
        if self.grip_eq is None or not self.data.eq_active[self.grip_eq]:
            return None
        d = self.data
        rows = np.flatnonzero((d.efc_type[:d.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY) & (d.efc_id[:d.nefc] == self.grip_eq))
        return d.efc_force[rows[:3]].copy() if rows.size >= 3 else None

    def _giver_contact_force_n(self) -> NDArray[np.float64]:
        """The giver's fingers' contact forces on the object, summed as a vector (world, N)."""
        m, d = self.model, self.data
        total, buf = np.zeros(3), np.zeros(6)
        for i in np.flatnonzero(self._pair_force_n("object", "giver")[0]):
            c = d.contact[i]
            mujoco.mj_contactForce(m, d, int(i), buf)
            f = c.frame.reshape(3, 3).T @ buf[:3]
            total += f if self._is_object[c.geom2] else -f
        return total

    def _release(self) -> None:
        self.giver_state = GiverState.RELEASED
        self._release_time_s = self.time_s
        self._caught_s = 0.0  # time the withdrawal was held up by a caught finger
        self._release_pos = self.data.mocap_pos[self.giver_mocap].copy()
        if self.grip_eq is not None:
            self.data.eq_active[self.grip_eq] = 0
        for a in self.giver_actuators.values():
            self.data.ctrl[a] = 0.0

    # ---- receiver ---------------------------------------------------------------------------
    def _update_receiver(self) -> None:
        """The person reaches for an object the robot presents within reach and holds still, by the
        part a person would use (sim/receiver_take.py), and takes it on touch."""
        rec, d = cast(Receiver, self.receiver), self.data  # only called with a receiver
        obj = d.xpos[self.object_body].copy()
        speed = 0.0 if self._last_object_m is None else float(np.linalg.norm(obj - self._last_object_m)) / self.dt
        self._last_object_m = obj
        self._still_s = self._still_s + self.dt if speed < PRESENTED_SPEED_MPS else 0.0
        if rec.is_holding(d):
            rec.update(d, None, self.dt)  # draws the object in
            return
        point = None
        if obj[2] > TABLE_TOP_M + PRESENTED_ABOVE_TABLE_M and self._still_s >= PRESENTED_STILL_S and self.robot_holds_object():
            T = Pose(position_m=tuple(obj), quat_wxyz=tuple(d.xquat[self.object_body]))
            point = take_point(self.scene.obj, T, d.site_xpos[self.tcp_site], rec)
        rec.update(d, None if point is None else point.position_m, self.dt)
        if point is not None and np.linalg.norm(rec.hand_position_m(d) - point.position_m) < TAKE_DISTANCE_M:
            rec.grasp(self.model, d, "object")
            self.receiver_take = point
            self.receiver_take_time_s = self.time_s
            self.receiver_take_quat_wxyz = tuple(float(v) for v in d.xquat[self.object_body])

    def receiver_holds_object(self) -> bool:
        return self.receiver is not None and self.receiver.is_holding(self.data)

    def laser_scan(self) -> LaserScan:
        """One sweep of the scene's 2D laser scanner (robot-to-human scenes)."""
        if self.receiver is None:
            raise SceneError("this scene has no receiver and so no laser scanner; use a robot-to-human scene")
        return self.laser.scan(self.data, self.rng)

    def wrist_wrench(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Force (N) and torque (N m) measured at the wrist F/T sensor, in the sensor's frame."""
        m, d = self.model, self.data
        f = d.sensordata[m.sensor_adr[self._ft_force]:m.sensor_adr[self._ft_force] + 3].copy()
        t = d.sensordata[m.sensor_adr[self._ft_torque]:m.sensor_adr[self._ft_torque] + 3].copy()
        return f, t

    def wrist_wrench_world(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Force (N) and torque (N m) of the wrist sensor, rotated into the world frame."""
        R = self.data.site_xmat[self._ft_site].reshape(3, 3)
        f, t = self.wrist_wrench()
        return R @ f, R @ t

    def wrist_force_world_n(self) -> NDArray[np.float64]:
        """The wrist sensor's force in the world frame: what the arm pushes the effector with.

        It includes the effector's weight; tare it (subtract a reading taken in free space)
        before using it to detect contact."""
        return self.wrist_wrench_world()[0]

    @property
    def release_time_s(self) -> float | None:
        return self._release_time_s

    # ---- contacts ---------------------------------------------------------------------------
    def _contacts(self) -> _ContactTable:
        """This instant's contacts as arrays, made once per state: a step's judge, robot and
        giver ask a dozen questions of the same contacts."""
        if self._contact_table is None or self._contact_table.version != self._version:
            con, n = self.data.contact, self.data.ncon
            adr = con.efc_address[:n]
            # With elliptic cones (sim/scene.py) a contact's normal force is its first efc row,
            # which is what mj_contactForce returns first; an excluded contact (-1) has none.
            fn = np.where(adr >= 0, np.abs(self.data.efc_force[np.maximum(adr, 0)]), 0.0) if n else np.zeros(0)
            self._contact_table = _ContactTable(self._version, con.geom1[:n].copy(), con.geom2[:n].copy(), fn)
        return self._contact_table

    def _pair_force_n(self, a: str, b: str) -> tuple[NDArray[np.bool_], float]:
        """Which contacts join a geom of class `a` to one of class `b` (either way round), and their
        total normal force (summed in contact order)."""
        c = self._contacts()
        if (a, b) not in c.pairs:
            ma, mb = self._geom_class[a], self._geom_class[b]
            hit = (ma[c.geom1] & mb[c.geom2]) | (mb[c.geom1] & ma[c.geom2])
            c.pairs[(a, b)] = (hit, float(sum(c.normal_force_n[hit].tolist())))
        return c.pairs[(a, b)]

    def human_contact_force_n(self) -> float:
        """Total normal force between the robot and any human body."""
        return self._pair_force_n("robot", "human")[1]

    def grasp_contacts(self) -> tuple[set[int], float]:
        """Grasping-surface geoms that touch the object, and their total normal force."""
        c = self._contacts()
        if c.grasp is not None:
            return set(c.grasp[0]), c.grasp[1]
        one = self._is_grasp[c.geom1] & self._is_object[c.geom2]
        two = self._is_grasp[c.geom2] & self._is_object[c.geom1]
        touching = {int(g) for g in c.geom1[one]} | {int(g) for g in c.geom2[two]}
        # a grasp geom that is also an object geom would count twice, as the pairwise loop did
        force = float(sum((c.normal_force_n * (one.astype(np.int64) + two)).tolist()))
        c.grasp = (frozenset(touching), force)
        return touching, force

    def robot_holds_object(self) -> bool:
        c = self._contacts()
        if c.holds is None:  # asked by the giver, the judge and the robot's sensing at every step
            c.holds = self._robot_holds_object()
        return c.holds

    def _robot_holds_object(self) -> bool:
        touching, force = self.grasp_contacts()
        names = {self._geom_names[g] for g in touching}
        two_sided = len(names) >= 2 and not (names <= {"ee/left_pad", "ee/left_finger"}
                                              or names <= {"ee/right_pad", "ee/right_finger"})
        if not two_sided:
            return False
        # Squeezed firmly, or (a soft hand's cage) carrying the object's weight on its own: the
        # object touches nothing but the robot and the robot pushes on it with at least half its weight.
        return force >= HOLD_FORCE_N or (not self._object_touches_other() and force >= 0.5 * self._object_weight_n)

    def _object_touches_other(self) -> bool:
        return bool(self._pair_force_n("object", "not-robot")[0].any())

    def object_touches_human(self) -> bool:
        return bool(self._pair_force_n("object", "human")[0].any())

    def giver_holds_object(self) -> bool:
        """Whether the giver still holds the object: it has not let go, and its hand still touches
        the object (an object lifted off an open palm is no longer held, whatever the giver intends)."""
        if self.giver_state is GiverState.RELEASED:
            return False
        return bool(self._pair_force_n("object", "giver")[0].any())

    # ---- state ------------------------------------------------------------------------------
    def tcp_pose(self) -> Pose:
        R = self.data.site_xmat[self.tcp_site].reshape(3, 3)
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, self.data.site_xpos[self.tcp_site]
        return Pose.from_matrix(T)

    def ground_truth(self) -> GroundTruth:
        m, d = self.model, self.data
        obj = Pose(position_m=tuple(d.xpos[self.object_body]), quat_wxyz=tuple(d.xquat[self.object_body]))
        if self.scene.placement is None:
            return GroundTruth(object_pose=obj, hand_keypoints_m=np.zeros((0, 3)), palm_pose=obj)
        kps = np.array([d.site_xpos[m.site(f"giver/kp{i:02d}").id] for i in range(21)])
        palm = m.body("giver/palm").id
        return GroundTruth(object_pose=obj, hand_keypoints_m=kps,
                           palm_pose=Pose(position_m=tuple(d.xpos[palm]), quat_wxyz=tuple(d.xquat[palm])))

    # ---- rendering --------------------------------------------------------------------------
    def camera(self, name: str) -> CameraHandle:
        for cam in self.scene.cameras:
            if cam.mount.name == name:
                return cam
        raise UnknownNameError("camera", name, [c.mount.name for c in self.scene.cameras])

    def physics_state(self) -> NDArray[np.float64]:
        """The integration state (time, joints, velocities, mocap bodies, active constraints): a copy of
        this world built elsewhere shows the same instant after `set_physics_state` (a report's renderer
        in another process)."""
        spec = mujoco.mjtState.mjSTATE_INTEGRATION
        state = np.empty(mujoco.mj_stateSize(self.model, spec))
        mujoco.mj_getState(self.model, self.data, state, spec)
        return state

    def set_physics_state(self, state: NDArray[np.float64]) -> None:
        spec = mujoco.mjtState.mjSTATE_INTEGRATION
        if state.shape != (mujoco.mj_stateSize(self.model, spec),):
            raise SimulationError(f"a physics state of shape {state.shape}; this world's has "
                                  f"{mujoco.mj_stateSize(self.model, spec)} values")
        mujoco.mj_setState(self.model, self.data, state, spec)
        mujoco.mj_forward(self.model, self.data)
        self._version += 1

    def _renderer(self, w: int, h: int, *, multisample: bool = True) -> mujoco.Renderer:
        key = (w, h, multisample)
        if key not in self._renderers:
            self._renderers[key] = sized_renderer(self.model, w, h, multisample=multisample)
        return self._renderers[key]

    def camera_pose(self, name: str) -> Pose:
        cid = self.model.camera(self.camera(name).mj_name).id
        T = np.eye(4)
        T[:3, :3] = self.data.cam_xmat[cid].reshape(3, 3) @ _R_CAM_OPTICAL
        T[:3, 3] = self.data.cam_xpos[cid]
        return Pose.from_matrix(T)

    def render_rgb(self, name: str) -> NDArray[np.uint8]:
        """The colour image alone (a video frame): no depth pass and no noise, about half of `render`'s time."""
        cam = self.camera(name)
        r = self._renderer(cam.intrinsics.width_px, cam.intrinsics.height_px)
        r.update_scene(self.data, camera=cam.mj_name)
        return r.render().copy()

    def render_close_up(self, lookat_m: NDArray[np.float64] | tuple[float, float, float], *, distance_m: float = 0.55,
                        azimuth_deg: float = 90.0, elevation_deg: float = -25.0, width_px: int = 640,
                        height_px: int = 480) -> NDArray[np.uint8]:
        """A colour view from a free camera `distance_m` from `lookat_m`, facing along the heading
        `azimuth_deg` (about z from +x: 90 looks along +y) and `elevation_deg` up (negative: down),
        for pictures framed on something (the report's close-ups); no scene camera is moved."""
        r = self._renderer(width_px, height_px)
        r.update_scene(self.data, camera=_free_camera(lookat_m, distance_m, azimuth_deg, elevation_deg))
        return r.render().copy()

    def visible_object_px(self, lookat_m: NDArray[np.float64] | tuple[float, float, float], *, distance_m: float,
                          azimuth_deg: float, elevation_deg: float, width_px: int = 160, height_px: int = 120) -> int:
        """How many pixels of the object a free camera placed as `render_close_up` places it sees
        (at a low resolution): to choose a close-up the arm does not hide."""
        r = self._renderer(width_px, height_px, multisample=False)
        ids = self._geom_ids(r, _free_camera(lookat_m, distance_m, azimuth_deg, elevation_deg))
        return int(np.isin(ids, sorted(self.object_geoms)).sum())

    def _geom_ids(self, r: mujoco.Renderer, camera: str | mujoco.MjvCamera) -> NDArray[np.int32]:
        """The geom id per pixel from `camera` (-1 where no geom is seen)."""
        r.enable_segmentation_rendering()
        try:
            r.update_scene(self.data, camera=camera)
            raw = r.render()
        finally:
            r.disable_segmentation_rendering()
        return np.where(raw[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM), raw[..., 0], -1).astype(np.int32)

    @overload
    def render(self, name: str, *, noise: bool = ..., segmentation: Literal[True],
               rng: np.random.Generator | None = ...) -> tuple[RGBDFrame, NDArray[np.int32]]:
        ...

    @overload
    def render(self, name: str, *, noise: bool = ..., segmentation: bool = ...,
               rng: np.random.Generator | None = ...) -> tuple[RGBDFrame, NDArray[np.int32] | None]:
        ...

    def render(self, name: str, *, noise: bool = True, segmentation: bool = False,
               rng: np.random.Generator | None = None) -> tuple[RGBDFrame, NDArray[np.int32] | None]:
        """Colour and depth from a camera (depth with the camera model's noise), and optionally
        the ground-truth segmentation (geom id per pixel, -1 for background). `rng` draws the
        noise (default the world's own): an observer's frames (a report's snapshots) pass their
        own, so that watching an episode does not change the noise its robot sees."""
        cam = self.camera(name)
        intr = cam.intrinsics
        rgb = self.render_rgb(name)
        r = self._renderer(intr.width_px, intr.height_px, multisample=False)
        r.enable_depth_rendering()
        r.update_scene(self.data, camera=cam.mj_name)
        depth = r.render().astype(np.float32)
        r.disable_depth_rendering()
        seg = None
        # Segmentation costs as much as colour: rendered only when asked for, or when the depth
        # noise needs the mask of a dark or shiny object.
        if segmentation or (noise and self.scene.obj.dark_or_shiny):
            seg = self._geom_ids(r, cam.mj_name)
        depth[depth > cam.model.depth_max_m * 2] = 0.0  # the far plane is no reading
        if noise:
            dark = np.isin(cast(NDArray[np.int32], seg), [g for g in self.object_geoms]) if self.scene.obj.dark_or_shiny else None
            depth = apply_depth_noise(depth, cam.model.noise, self.rng if rng is None else rng, dark_or_shiny_mask=dark,
                                      depth_min_m=cam.model.depth_min_m, depth_max_m=cam.model.depth_max_m)
        frame = RGBDFrame(rgb=rgb, depth_m=depth, intrinsics=intr, T_world_camera=self.camera_pose(name),
                          timestamp_s=self.time_s, camera_name=name)
        return frame, (seg if segmentation else None)

    def close(self) -> None:
        for r in self._renderers.values():
            r.close()
        self._renderers.clear()


def _free_camera(lookat_m: NDArray[np.float64] | tuple[float, float, float], distance_m: float, azimuth_deg: float,
                 elevation_deg: float) -> mujoco.MjvCamera:
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = np.asarray(lookat_m, dtype=float)
    cam.distance, cam.azimuth, cam.elevation = distance_m, azimuth_deg, elevation_deg
    return cam


def quat_err(q_target: NDArray, q: NDArray) -> NDArray:
    """Rotation vector of q_target * q^-1 (the rotation still to go), in the world frame."""
    q_inv = np.array([q[0], -q[1], -q[2], -q[3]])
    e = quat_multiply(q_target, q_inv)
    if e[0] < 0:
        e = -e
    return 2.0 * e[1:]


ENTITIES = ("background", "floor", "table", "robot", "giver", "receiver", "object")


def entity_ids(world: SimWorld) -> np.ndarray:
    """Geom id -> index into ENTITIES: the ground-truth instance classes of a segmentation image."""
    m = world.model
    out = np.zeros(m.ngeom, dtype=np.int32)
    for g in range(m.ngeom):
        body = m.body(m.geom_bodyid[g]).name
        name = m.geom(g).name
        if g in world.object_geoms:
            out[g] = ENTITIES.index("object")
        elif body.startswith(("arm/", "ee/")):
            out[g] = ENTITIES.index("robot")
        elif body.startswith("giver/"):
            out[g] = ENTITIES.index("giver")
        elif body.startswith("receiver/"):
            out[g] = ENTITIES.index("receiver")
        elif name in ("floor", "table"):
            out[g] = ENTITIES.index(name)
    return out


def instance_mask(world: SimWorld, seg: NDArray[np.int32]) -> NDArray[np.int32]:
    """Per-pixel entity index (see ENTITIES) from a geom-id segmentation image."""
    lut = entity_ids(world)
    return np.where(seg >= 0, lut[np.clip(seg, 0, None)], 0)
