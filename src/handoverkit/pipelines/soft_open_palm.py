"""The soft open-palm handover (seed 004) and its position-controlled pinch baseline, as policies
the episode runner drives (reset / act / stop / report).

Both share perception, planning and everything after the grasp:

  perceive  render the scene's Kinect v1 every `perception_period_s` of simulated time, run the
            perception chain (MediaPipe keypoints, hand plane, object mask, points, box on the
            hand plane), feed the world-frame box to the BoxStabilityMonitor until it is stable;
            no stable box within `perception_timeout_s` ends the episode PERCEPTION_FAILURE
  plan      the grasp pose from the box and the hand plane (soft_grasp.plan_soft_grasp), checked
            by IK from the initial configuration; unreachable ends it PLANNING_FAILURE
  reach     to the pose above the box (IK + the joint servo), the hand in its pre-shape
  ...       the method's own approach and closure (below)
  hold      lift along the hand normal, wait for the giver to let go; then back to the initial
            tool position with the palm kept facing down (the seed's "initial configuration",
            less the wrist's turn, which pours a caged object out), hold there `home_hold_s`
            (the seed's 2 s), carry the object to the scene's goal region and hold it (finished)

soft-open-palm: a partially closed pre-shape, then a descent along the tool z axis under
Cartesian impedance (compliant on z, stiff elsewhere) guarded by the tared wrist force along the
tool z: it stops when the force passes `force_threshold_n` or the deepest point is reached; the
synergy then closes fully while the impedance keeps the (compliant) contact, so the fingers slide
over the giver's palm under the object.

soft-baseline-pinch: position control only (IK + joint servo, no impedance, no force guard). The
hand, open, stops at the height where nothing of it, over the whole closing motion, comes nearer
than `palm_clearance_m` to the estimated hand plane, and closes there: the one-synergy hand
cannot close thumb and index alone, so the palm-avoiding pinch is realised by the height.

Safety (the state machine's rule, control/handover.py): no motion goes on while the contact force
on the human exceeds the limit; here every motion runs on a clock that stops while the force is
above `safety_fraction` of the scene's limit, so the set-point holds still.

Nothing here reads `SimWorld.ground_truth()`. The simulator stands in for the robot's own
sensors: rendered frames (camera), the wrist F/T sensor, the human-contact force (a skin or
estimated force), whether the hand holds the object (the hand's tendon/contact state), and
whether the giver has let go (as control/sim_driver.py reads them).
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from handoverkit.control.effector_commands import set_synergy
from handoverkit.control.ik import SiteIK
from handoverkit.control.impedance import CartesianImpedance, GuardedMove, GuardStatus, compliant_z
from handoverkit.control.motion import CartesianMove, ToolTracker, duration_for
from handoverkit.core.errors import ConfigError, HandoverkitError
from handoverkit.core.geometry import Pose, axis_angle_to_quat, matrix_to_quat, quat_to_matrix
from handoverkit.core.outcomes import EpisodeStatus
from handoverkit.perception.box import BoxStabilityMonitor, StabilityConfig
from handoverkit.perception.chain import ChainConfig, run_chain
from handoverkit.perception.segmenter import SEGMENTERS, make_segmenter
from handoverkit.core.observations import OrientedBox
from handoverkit.pipelines.policy import PolicyReport, require_effector
from handoverkit.pipelines.soft_grasp import (SoftGraspPlan, box_to_world, closing_reach_m, grasp_rotation,
                                              plan_soft_grasp, rotation_with_fingers_along)
from handoverkit.sim.effectors.base import EffectorKind
from handoverkit.sim.world import GiverState, SimWorld

IK_SEEDS = 4
PREFERRED_CAMERAS = ("palm-kinect", "side")  # the seed's Kinect v1 above the palm; else the side Kinect


@dataclass(frozen=True, kw_only=True)
class SoftHandoverConfig:
    camera: str | None = None  # None: the first of PREFERRED_CAMERAS the scene has
    segmenter: str = "model-free"  # a name in perception.segmenter.SEGMENTERS
    perception_period_s: float = 0.05  # simulated time between frames (render + chain ~50-80 ms wall)
    # 6 s: on a Kinect v1 the first stable box of a small object takes 1-4 s of frames.
    perception_timeout_s: float = 6.0
    # The seed's "volume and position stop changing" on the running median of 5 boxes (a quarter
    # of a second at the 20 Hz frame rate here): 10 smoothed boxes within 1 cm of their mean and
    # within 20 % in volume (perception/box.py's defaults; the seed gives no numbers).
    stability: StabilityConfig = StabilityConfig(median_of=5)
    # Boxes whose minor in-plane side is at least this fraction of the major one are "round": the
    # seed's "y along the shortest side" is then arbitrary, and the fingers are laid along the
    # giver's hand instead (wrist to middle knuckle, from the keypoints), pointing to its wrist.
    round_ratio: float = 0.75
    offset_m: float = 0.08  # the seed's "fixed offset" above the box centre (not given there)
    below_plane_m: float = 0.02  # the descent may end this far past the estimated hand plane
    dwell_s: float = 0.4  # a descent that reached its end waits this long for the compliant hand to settle
    preshape: float = 0.35  # synergy closure during the approach (0 open, 1 closed)
    descent_speed_mps: float = 0.06
    # The seed gives no number. 5 N: 5x the largest tared force measured while descending in free
    # space (below 1 N), well under what people find uncomfortable (the ISO/TS 15066 hand limit is
    # 140 N), and enough for the hand to settle onto the palm before it closes.
    force_threshold_n: float = 5.0
    z_stiffness_n_per_m: float = 200.0  # compliant_z's defaults: 200 N/m on z, 2000 N/m elsewhere
    stiff_n_per_m: float = 2000.0
    palm_clearance_m: float = 0.01  # baseline: the closing hand stays this far above the hand plane
    transit_speed_mps: float = 0.45
    settle_s: float = 0.25
    close_duration_s: float = 1.0  # the synergy ramps from the pre-shape to closed (the SoftHand's motor takes ~1 s)
    release_timeout_s: float = 3.0
    lift_m: float = 0.08
    lift_speed_mps: float = 0.10
    carry_speed_mps: float = 0.2  # with the object: back to the initial position and on to the goal, palm down
    angular_speed_rps: float = 2.5  # tool rotation speed in transit
    home_hold_s: float = 2.0  # the seed: back to the initial configuration, held there 2 s
    safety_fraction: float = 0.5
    # Experiment 2 of the seed: an error added to the estimated box centre, along the box's
    # shortest and longest in-plane sides (m); the object itself stays where it is.
    center_error_m: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        for name in ("perception_period_s", "perception_timeout_s", "offset_m", "descent_speed_mps",
                     "force_threshold_n", "z_stiffness_n_per_m", "stiff_n_per_m", "transit_speed_mps",
                     "close_duration_s", "release_timeout_s", "lift_m", "lift_speed_mps", "carry_speed_mps"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"{name} must be positive, got {getattr(self, name)}")
        if not 0.0 <= self.preshape < 1.0:
            raise ConfigError(f"preshape must be in [0, 1), got {self.preshape}")
        if not 0.0 < self.safety_fraction <= 1.0:
            raise ConfigError(f"safety_fraction must be in (0, 1], got {self.safety_fraction}")
        SEGMENTERS.get(self.segmenter)


class _SoftHandover:
    """Perception, planning and the phases after the grasp; subclasses approach and close."""

    name = "soft"
    effector_kind = EffectorKind.SOFT

    def __init__(self, config: SoftHandoverConfig | None = None) -> None:
        self.config = config or SoftHandoverConfig()

    # ---- the Policy protocol -------------------------------------------------------------
    def reset(self, world: SimWorld) -> None:
        require_effector(world, self.name, self.effector_kind)
        self.close()  # a policy reset for a new episode frees the last one's detector
        cfg = self.config
        self.report = PolicyReport()
        self.ik = SiteIK(world.model, world.tcp_site, world.arm_joints)
        self.q_home = world.data.qpos[world.arm_qpos].copy()
        self.tracker = ToolTracker(self.ik, self.q_home)
        self.camera = cfg.camera or next((c for c in PREFERRED_CAMERAS if c in {m.mount.name for m in world.scene.cameras}),
                                         None)
        if self.camera is None:
            self.report.fail(EpisodeStatus.PERCEPTION_FAILURE,
                             f"the scene has none of the cameras {', '.join(PREFERRED_CAMERAS)}")
            return
        from handoverkit.perception.hands_mediapipe import MediaPipeHands

        self.detector = MediaPipeHands(max_num_hands=2)
        self.segmenter = make_segmenter(cfg.segmenter)
        self.monitor = BoxStabilityMonitor(cfg.stability)
        self.next_frame_s = 0.0
        self.last_failure = "no frame yet"
        self.box = None
        self.last_perception = None
        self.hand_x_world = None
        self.home_pose = world.tcp_pose()
        self.plan: SoftGraspPlan | None = None
        self.clock = 0.0  # motion time: stops while the force on the human is above the safety limit
        self.move: CartesianMove | None = None
        self.tare = np.zeros(3)
        self._tare_samples: list[np.ndarray] = []
        self.impedance: CartesianImpedance | None = None
        self.hold_q = self.q_home.copy()
        self.object_in_tool = np.zeros(3)
        self.report.enter(world.time_s, "perceive")
        self.phase_t0 = 0.0

    def stop(self, world: SimWorld) -> None:
        self.report.finished = True
        self.impedance = None
        self.hold_q = world.data.qpos[world.arm_qpos].copy()

    def close(self) -> None:
        # MediaPipe's graph keeps threads and ~100 MB alive until closed; an experiment runs
        # hundreds of episodes in one process.
        detector, self.detector = getattr(self, "detector", None), None
        if detector is not None:
            detector.close()

    def act(self, world: SimWorld) -> None:
        r = self.report
        limit = self.config.safety_fraction * world.scene.config.contact_force_limit_n
        if world.human_contact_force_n() <= limit:
            self.clock += world.dt
        if r.failure is not None or (r.finished and r.phase != "deliver"):
            world.apply_joint_servo(self.hold_q)
            return
        getattr(self, f"_on_{r.phase}")(world)

    # ---- helpers ---------------------------------------------------------------------------
    def _enter(self, world: SimWorld, phase: str) -> None:
        self.report.enter(world.time_s, phase)
        self.phase_t0 = self.clock
        self.move = None

    def _elapsed(self) -> float:
        return self.clock - self.phase_t0

    def _servo(self, world: SimWorld, pose: Pose) -> None:
        q, _ = self.tracker.target(pose, world.data.qpos.copy())
        self.hold_q = q
        world.apply_joint_servo(q)

    def _start_move(self, world: SimWorld, goal: Pose, speed_mps: float) -> None:
        start = world.tcp_pose()
        self.move = CartesianMove(start=start, goal=goal, t0_s=self.clock,
                                  duration_s=duration_for(start, goal, speed_mps, self.config.angular_speed_rps))

    def _follow_move(self, world: SimWorld) -> bool:
        self._servo(world, self.move.pose_at(self.clock))
        return self.move.done(self.clock)

    def _switch_to_servo(self, world: SimWorld) -> None:
        self.impedance = None
        self.tracker.q = world.data.qpos[world.arm_qpos].copy()

    # ---- perception ------------------------------------------------------------------------
    def _on_perceive(self, world: SimWorld) -> None:
        cfg, r = self.config, self.report
        world.apply_joint_servo(self.q_home)
        t = world.time_s
        if t > cfg.perception_timeout_s:
            r.fail(EpisodeStatus.PERCEPTION_FAILURE,
                   f"no stable object box within {cfg.perception_timeout_s:.1f} s (last frame: {self.last_failure})")
            return
        if t + 1e-9 < self.next_frame_s:
            return
        self.next_frame_s = t + cfg.perception_period_s
        t0 = time.perf_counter()
        frame, _ = world.render(self.camera)
        res = run_chain(frame, self.detector.detect, self.segmenter, ChainConfig())
        if res.box is not None:
            self.last_perception = (frame, res)  # what the grasp was planned from, for reports
        box = None if res.box is None else box_to_world(res.box, frame.T_world_camera)
        stable = self.monitor.update(box)
        r.perception_s += time.perf_counter() - t0
        if box is None:
            self.last_failure = f"{res.failure[0]}: {res.failure[1]}"
            return
        self.box = _with_center_error(self.monitor.smoothed_box, cfg.center_error_m)
        self.hand_x_world = frame.T_world_camera.rotation @ res.hand.T_camera_hand.rotation[:, 0]
        self.last_failure = "box found, not yet stable"
        if stable:
            self._plan(world)

    # ---- planning ----------------------------------------------------------------------------
    def _plan(self, world: SimWorld) -> None:
        t0 = time.perf_counter()
        try:
            reason = self._plan_grasp(world)
        except HandoverkitError as exc:
            reason = str(exc)
        self.report.planning_s += time.perf_counter() - t0
        if reason:
            self.report.fail(EpisodeStatus.PLANNING_FAILURE, reason)
            return
        self._enter(world, "reach")
        self._preshape(world)
        self._start_move(world, self.plan.above, self.config.transit_speed_mps)

    def _grasp_rotations(self) -> list[np.ndarray]:
        """Tool orientations to try, best first (see SoftHandoverConfig.round_ratio)."""
        box = self.box
        major, minor = float(box.extent_m[0]), float(box.extent_m[1])
        seed_rule = [grasp_rotation(box, np.array([sign, 0.0, 0.0])) for sign in (1.0, -1.0)]
        swapped_box = OrientedBox(center_m=box.center_m, R_frame_box=box.R_frame_box[:, [1, 0, 2]] * [1, -1, 1],
                                  extent_m=box.extent_m[[1, 0, 2]], frame=box.frame)
        swapped = [grasp_rotation(swapped_box, np.array([sign, 0.0, 0.0])) for sign in (1.0, -1.0)]
        along_hand = []
        if self.hand_x_world is not None:
            for sign in (-1.0, 1.0):  # fingers toward the giver's wrist first, then toward its fingers
                try:
                    along_hand.append(rotation_with_fingers_along(box, sign * self.hand_x_world))
                except HandoverkitError:
                    pass
        if major > 0 and minor / major >= self.config.round_ratio:
            return along_hand + seed_rule + swapped
        return seed_rule + swapped + along_hand

    def _plan_grasp(self, world: SimWorld) -> str:
        """Plan from the stable box; '' on success, else why no plan was found. Tries the
        orientations of `_grasp_rotations` in turn (each of the seed's two signs is the other
        turned a half turn about the normal), each from several IK seeds."""
        cfg = self.config
        qpos = world.data.qpos.copy()
        plans = [plan_soft_grasp(self.box, offset_m=cfg.offset_m, below_plane_m=cfg.below_plane_m, rotation=R)
                 for R in self._grasp_rotations()]
        tried = []
        for plan in plans:
            end = self._descent_end(world, plan)
            rng = np.random.default_rng(0)
            for attempt in range(IK_SEEDS):  # the nearest branch first, then seeds around home
                seed = self.q_home if attempt == 0 else np.clip(self.q_home + rng.normal(0, 0.5, self.q_home.shape),
                                                                self.ik.lo, self.ik.hi)
                above = self.ik.solve(plan.above, seed, qpos, max_iters=300)
                low = self.ik.solve(end, above.q_rad, qpos, max_iters=300) if above.converged else None
                if above.converged and low is not None and low.converged:
                    self.plan = plan
                    return ""
            tried.append("above" if not above.converged else "at the grasp")
        return (f"the arm reaches none of {len(plans)} grasp orientations over the box at "
                f"{np.round(self.box.center_m, 3).tolist()} (IK failed: {', '.join(tried)})")

    # ---- to override -------------------------------------------------------------------------
    def _descent_end(self, world: SimWorld, plan: SoftGraspPlan) -> Pose:
        raise NotImplementedError

    def _preshape(self, world: SimWorld) -> None:
        raise NotImplementedError

    def _on_reach(self, world: SimWorld) -> None:
        if self._follow_move(world):
            self._tare_samples = []
            self._enter(world, "settle")

    def _on_settle(self, world: SimWorld) -> None:
        self._servo(world, self.plan.above)
        if self._elapsed() > self.config.settle_s - 0.1:
            self._tare_samples.append(world.wrist_force_world_n())
        if self._elapsed() >= self.config.settle_s:
            self.tare = np.mean(self._tare_samples, axis=0) if self._tare_samples else world.wrist_force_world_n()
            self._start_approach(world)

    def _start_approach(self, world: SimWorld) -> None:
        raise NotImplementedError

    def _hold_grasp(self, world: SimWorld) -> None:
        """Keep the arm where the grasp put it (impedance or servo, per method)."""
        world.apply_joint_servo(self.hold_q)

    # ---- after the grasp -------------------------------------------------------------------
    def _begin_close(self, world: SimWorld) -> None:
        self.close_from = float(np.clip((world.data.ctrl[world.ee_actuators[0]] - world.scene.effector.ctrl_open[0])
                                        / (world.scene.effector.ctrl_close[0] - world.scene.effector.ctrl_open[0]), 0, 1))
        self._enter(world, "close")

    def _on_close(self, world: SimWorld) -> None:
        cfg = self.config
        s = min(1.0, self._elapsed() / cfg.close_duration_s)
        set_synergy(world, self.close_from + s * (1.0 - self.close_from))
        self._hold_grasp(world)
        if self._elapsed() >= cfg.close_duration_s + cfg.settle_s:
            # The seed returns to the initial configuration right after the closure: first out
            # along the hand normal, slowly, so a caged object is drawn into the closed hand.
            tcp = world.tcp_pose()
            self.object_in_tool = tcp.rotation.T @ (np.asarray(self.plan.box_center_m) - np.asarray(tcp.position_m))
            self._switch_to_servo(world)
            self._enter(world, "lift")
            p = np.asarray(tcp.position_m) + cfg.lift_m * np.asarray(self.plan.hand_normal)
            self._start_move(world, Pose(position_m=tuple(p), quat_wxyz=tcp.quat_wxyz), cfg.lift_speed_mps)

    def _on_lift(self, world: SimWorld) -> None:
        if self._follow_move(world):
            if not world.robot_holds_object():
                self.report.fail(EpisodeStatus.GRASP_FAILURE, "the hand closed and lifted, but does not hold the object")
                return
            self._enter(world, "wait_release")

    def _on_wait_release(self, world: SimWorld) -> None:
        world.apply_joint_servo(self.hold_q)
        if world.giver_state is GiverState.RELEASED:
            # Back to the initial position with the palm kept facing down (turning it to the
            # initial orientation with a caged object in it pours the object out), slowly.
            self.tracker.q = world.data.qpos[world.arm_qpos].copy()
            self._enter(world, "home")
            tcp = world.tcp_pose()
            self._start_move(world, Pose(position_m=self.home_pose.position_m, quat_wxyz=tcp.quat_wxyz),
                             self.config.carry_speed_mps)
        elif not world.robot_holds_object():
            self.report.fail(EpisodeStatus.GRASP_FAILURE, "the grasp was lost before the giver let go")
        elif self._elapsed() > self.config.release_timeout_s:
            self.report.fail(EpisodeStatus.GRASP_FAILURE,
                             "the giver never let go: the hand did not hold the object firmly for long enough")

    def _on_home(self, world: SimWorld) -> None:
        if self._follow_move(world):
            self._enter(world, "hold_home")
            self.move = CartesianMove(start=world.tcp_pose(), goal=world.tcp_pose(), t0_s=self.clock, duration_s=0.0)

    def _on_hold_home(self, world: SimWorld) -> None:
        self._servo(world, self.move.goal)
        if self._elapsed() >= self.config.home_hold_s:
            self._enter(world, "carry")
            self._start_move(world, self._delivery_pose(world), self.config.carry_speed_mps)

    def _on_carry(self, world: SimWorld) -> None:
        if self._follow_move(world):
            self._enter(world, "deliver")
            self.report.finished = True

    def _on_deliver(self, world: SimWorld) -> None:
        self._servo(world, self.move.goal if self.move is not None else world.tcp_pose())

    def _delivery_pose(self, world: SimWorld) -> Pose:
        """A tool pose that puts the (estimated) object centre at the goal, in a wrist orientation
        the arm reaches: the present one first, then turned about the vertical."""
        start = world.tcp_pose()
        goal = np.array(world.scene.config.goal_position_m)
        qpos, q_now = world.data.qpos.copy(), world.data.qpos[world.arm_qpos].copy()
        for deg in (0, 45, -45, 90, -90, 135, -135, 180):
            R = quat_to_matrix(axis_angle_to_quat(np.array([0.0, 0.0, 1.0]), np.radians(deg))) @ start.rotation
            pose = Pose(position_m=tuple(goal - R @ self.object_in_tool), quat_wxyz=tuple(matrix_to_quat(R)))
            if self.ik.solve(pose, q_now, qpos, max_iters=300).converged:
                return pose
        return Pose(position_m=tuple(goal - start.rotation @ self.object_in_tool), quat_wxyz=start.quat_wxyz)


class SoftOpenPalm(_SoftHandover):
    """The seed's soft handover: pre-shape, compliant guarded descent onto the palm, close."""

    name = "soft-open-palm"

    def _descent_end(self, world: SimWorld, plan: SoftGraspPlan) -> Pose:
        return plan.deepest

    def _preshape(self, world: SimWorld) -> None:
        set_synergy(world, self.config.preshape)

    def _start_approach(self, world: SimWorld) -> None:
        cfg = self.config
        self.impedance = CartesianImpedance(world.model, world.tcp_site, world.arm_dofs, world.arm_actuators,
                                            compliant_z(cfg.z_stiffness_n_per_m, cfg.stiff_n_per_m))
        self.impedance.posture_rad = world.data.qpos[world.arm_qpos].copy()
        self.guard = GuardedMove(start=self.plan.above, direction=self.plan.above.rotation[:, 2],
                                 distance_m=self.plan.descent_m, speed_mps=cfg.descent_speed_mps,
                                 threshold_n=cfg.force_threshold_n, t0_s=self.clock)
        self.max_free_force_n = 0.0
        self.dwell_from = None
        self._enter(world, "descend")

    def _tool_force_n(self, world: SimWorld) -> float:
        """The tared wrist force against the descent (along the tool z axis), N."""
        z = world.tcp_pose().rotation[:, 2]
        return float((world.wrist_force_world_n() - self.tare) @ z)

    def _on_descend(self, world: SimWorld) -> None:
        force = self._tool_force_n(world)
        self.target = self.guard.target(self.clock, force)
        self.impedance.apply(world.data, self.target)
        if self.guard.status is not GuardStatus.MOVING:
            if self.dwell_from is None:
                self.dwell_from = self.clock
                self.report.events.append((round(world.time_s, 4), f"descent stopped: {self.guard.status.value} "
                                                                   f"({force:.1f} N after {self.guard.stopped_at_m:.3f} m)"))
            # The compliant hand lags its target: let it settle onto the palm before closing.
            if self.guard.status is GuardStatus.FORCE_REACHED or self.clock - self.dwell_from >= self.config.dwell_s:
                self._begin_close(world)

    def _hold_grasp(self, world: SimWorld) -> None:
        if self.impedance is not None:
            self.impedance.apply(world.data, self.target)
        else:
            world.apply_joint_servo(self.hold_q)


class SoftBaselinePinch(_SoftHandover):
    """The seed's baseline with the same hand: position control, a pinch that avoids the palm."""

    name = "soft-baseline-pinch"

    def _descent_end(self, world: SimWorld, plan: SoftGraspPlan) -> Pose:
        """The tool stops where the hand's whole closing motion stays `palm_clearance_m` above the
        estimated hand plane (the box's bottom face)."""
        reach = closing_reach_m(world.model, world.tcp_site, np.linspace(0.0, 1.0, 21))
        n = np.asarray(plan.hand_normal)
        plane = np.asarray(plan.box_center_m) - 0.5 * float(self.box.extent_m[2]) * n
        p = plane + (reach + self.config.palm_clearance_m) * n
        above = np.asarray(plan.above.position_m)
        if (p - above) @ n > 0:  # the pinch point must not be above the start of the approach
            p = above
        return Pose(position_m=tuple(p), quat_wxyz=plan.above.quat_wxyz)

    def _preshape(self, world: SimWorld) -> None:
        set_synergy(world, 0.0)

    def _start_approach(self, world: SimWorld) -> None:
        self.pinch_pose = self._descent_end(world, self.plan)
        self._enter(world, "approach")
        self._start_move(world, self.pinch_pose, self.config.descent_speed_mps)

    def _on_approach(self, world: SimWorld) -> None:
        if self._follow_move(world) and self._elapsed() > self.move.duration_s + self.config.settle_s:
            self._begin_close(world)

    def _hold_grasp(self, world: SimWorld) -> None:
        self._servo(world, self.pinch_pose)


__all__ = ["PREFERRED_CAMERAS", "SoftBaselinePinch", "SoftHandoverConfig", "SoftOpenPalm"]


def _with_center_error(box: OrientedBox, error_m: tuple[float, float]) -> OrientedBox:
    """The box moved by `error_m` along its shortest and longest in-plane sides (Experiment 2)."""
    if not any(error_m):
        return box
    R = box.R_frame_box  # columns: longest in-plane side, shortest in-plane side, hand normal
    shift = R[:, 1] * error_m[0] + R[:, 0] * error_m[1]
    return OrientedBox(center_m=np.asarray(box.center_m) + shift, R_frame_box=R, extent_m=box.extent_m, frame=box.frame)
