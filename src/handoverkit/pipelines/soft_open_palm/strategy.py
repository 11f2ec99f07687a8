"""The soft open-palm handover (seed 004) and its position-controlled pinch baseline, as
strategies of the handover spine (control/handover/), which runs every shared phase.

Both share perception and planning; the spine does everything after the grasp:

  perceive  render the scene's Kinect v1 every `spine.perception_period_s` of simulated time, run the
            perception chain (MediaPipe keypoints, hand plane, object mask, points, box on the
            hand plane), feed the world-frame box to the BoxStabilityMonitor until it is stable
            (perception.py);
            no stable box within `spine.perception_timeout_s` ends the episode PERCEPTION_FAILURE
  plan      the grasp pose from the box and the hand plane (grasp.py plan_soft_grasp), checked
            by IK from the initial configuration; unreachable ends it PLANNING_FAILURE
  reach     to the pose above the box (IK + the joint servo), the hand in its pre-shape
  ...       the method's own approach and closure (below)
  hold      lift along the hand normal, wait for the giver to let go; then back to the initial
            tool position with the palm kept facing down (the seed's "initial configuration",
            less the wrist's turn, which pours a caged object out), hold there `spine.home_hold_s`
            (the seed's 2 s), carry the object to the scene's goal region and hold it (finished)

soft-open-palm: a partially closed pre-shape, then a descent along the tool z axis under
Cartesian impedance (compliant on z, stiff elsewhere) guarded by the tared wrist force along the
tool z: it stops when the force passes `force_threshold_n` or the deepest point is reached; the
synergy then closes fully while the impedance keeps the (compliant) contact, so the fingers slide
over the giver's palm under the object.

soft-baseline-pinch: position control only (IK + joint servo, no impedance, no force guard). A
hand with a thumb-index synergy (soft-hand-19) puts its pinch point over the box centre, at the
object's middle or as low as keeps the closing pinch `palm_clearance_m` above the palm, and
pinches; the one-synergy hand (soft-hand) cannot close thumb and index alone, so it stops where
nothing of it, over its whole closing motion, comes nearer than the clearance to the palm, and
closes whole there. The palm is the hand plane through the hand keypoints (the box's bottom
face lies higher where the camera sees only an object's top).

Safety (the spine's rule): no motion goes on while the contact force on the human exceeds the
limit; every motion runs on a clock that stops while the force is above `safety_fraction` of the
limit, so the set-point holds still.

Everything comes through the Robot interface: camera frames, the tared wrist force, the hand's
state and joint kinematics. Whether the hand holds the object and whether the giver has let go are
sensed by the spine (control/sensing.py), as on a real robot.
"""
from __future__ import annotations

from typing import cast

import numpy as np
from numpy.typing import NDArray

from handoverkit.control.handover import GraspPlan, HandoverStrategy, Motion
from handoverkit.control.impedance import GuardedMove, GuardStatus, compliant_z
from handoverkit.control.motion import CartesianMove
from handoverkit.control.reach import ik_seeds, reach
from handoverkit.control.robots.base import HandoverTask, Robot
from handoverkit.core.effector import EffectorCommand, EffectorKind, SetClosure, SetPinch
from handoverkit.core.errors import HandoverkitError, PlanningError
from handoverkit.core.geometry import Pose, Vec3
from handoverkit.core.observations import OrientedBox
from handoverkit.perception.chain import ChainConfig
from handoverkit.pipelines.soft_open_palm.config import DEFAULT_PRESHAPE, PREFERRED_CAMERAS, SoftHandoverConfig
from handoverkit.pipelines.soft_open_palm.grasp import (
    SoftGraspPlan,
    approach_offset_m,
    grasp_rotations,
    pinch_pose,
    pinch_preshape,
    plan_soft_grasp,
    tilt_about_tool_y,
)
from handoverkit.pipelines.soft_open_palm.perception import SoftPerception

IK_SEEDS = 4


class SoftHandover(HandoverStrategy):
    """Perception and planning; subclasses approach and close. The spine does the rest."""

    name = "soft"
    effector_kind = EffectorKind.SOFT
    seen: SoftPerception | None = None

    def __init__(self, config: SoftHandoverConfig | None = None) -> None:
        self.config = config or SoftHandoverConfig()
        self.spine = self.config.spine
        self.chain_config = ChainConfig()

    # ---- perception (perception.py) --------------------------------------------------------
    def start(self, robot: Robot, task: HandoverTask) -> None:
        self.shutdown()  # a strategy started for a new episode frees the last one's detectors
        names = robot.camera_names()
        self.camera = self.config.camera or next((c for c in PREFERRED_CAMERAS if c in names), None)
        if self.camera is None:
            raise HandoverkitError(f"the robot has none of the cameras {', '.join(PREFERRED_CAMERAS)} "
                                   f"(it has: {', '.join(names) or 'none'})")
        self.seen = SoftPerception(self.config, self.chain_config)
        self.last_failure = self.seen.last_failure
        self.last_perception = None
        self.trace = self.seen.trace
        self.box: OrientedBox | None = None  # the box the grasp is planned from
        self.soft_plan: SoftGraspPlan | None = None

    def shutdown(self) -> None:
        seen, self.seen = self.seen, None
        if seen is not None:
            seen.close()

    def observe(self, robot: Robot, motion: Motion) -> bool:
        seen = cast(SoftPerception, self.seen)  # set by start()
        stable = seen.update(robot.camera(cast(str, self.camera)).read())
        self.box, self.last_failure, self.last_perception = seen.box, seen.last_failure, seen.last_perception
        return stable

    # ---- planning (grasp.py) -----------------------------------------------------------------
    def plan(self, robot: Robot) -> GraspPlan:
        self.soft_plan = self._plan_grasp(robot)
        p = self.soft_plan
        return GraspPlan(pregrasp=p.above, preshape=self.preshape_command(robot),
                         object_center_m=cast(Vec3, tuple(float(v) for v in p.box_center_m)),
                         lift_direction=cast(Vec3, tuple(float(v) for v in p.hand_normal)))

    def _plan_grasp(self, robot: Robot) -> SoftGraspPlan:
        """The first of `grasp_rotations` the arm reaches (above the box and at the descent's
        end), each tried from several IK seeds (each of the seed's two signs is the other turned
        a half turn about the normal)."""
        cfg, box = self.config, cast(OrientedBox, self.box)  # planned from a box
        offset = approach_offset_m(box, offset_m=cfg.offset_m, closing_reach_m=robot.effector.closing_reach_m,
                                   clearance_m=cfg.approach_clearance_m)
        hand_x = self.seen.hand_x_world if self.seen is not None else None
        plans = [plan_soft_grasp(box, offset_m=offset, below_plane_m=cfg.below_plane_m, rotation=R,
                                 tilt_rad=self.approach_tilt_rad) for R in grasp_rotations(box, hand_x, cfg.round_ratio, cfg.max_across_hand_deg)]
        if not plans:
            raise PlanningError(f"every grasp orientation over the box lays the fingers more than "
                                f"{cfg.max_across_hand_deg:g} deg across the giver's hand (max_across_hand_deg)")
        tried = []
        for plan in plans:
            reached = reach(robot, (plan.above, self.descent_end(robot, plan)), ik_seeds(robot, IK_SEEDS))
            if reached:
                return plan
            tried.append("above" if reached.missed_at == 0 else "at the grasp")
        raise PlanningError(f"the arm reaches none of {len(plans)} grasp orientations over the box at "
                            f"{np.round(box.center_m, 3).tolist()} (IK failed: {', '.join(tried)})")

    # ---- to override -------------------------------------------------------------------------
    approach_tilt_rad = 0.0

    def preshape_command(self, robot: Robot) -> EffectorCommand:
        return SetClosure(closure=0.0)

    def closing_command(self, robot: Robot, closure: float) -> EffectorCommand:
        return SetClosure(closure=closure)

    _close_from: float | None

    def descent_end(self, robot: Robot, plan: SoftGraspPlan) -> Pose:
        raise NotImplementedError

    def hold_during_close(self, robot: Robot, ramped: float) -> None:
        """Keep the arm in place while the hand closes; `ramped`: how far the closure has ramped, 0 to 1."""
        raise NotImplementedError

    def close_hand(self, robot: Robot, motion: Motion) -> bool:
        """The hand ramps from where the approach left it to closed, the arm kept in place."""
        cfg = self.config
        if self._close_from is None:
            self._close_from = float(np.clip(robot.effector_state().command, 0.0, 1.0))
        s = min(1.0, motion.elapsed_s / cfg.close_duration_s)
        robot.command_effector(self.closing_command(robot, self._close_from + s * (1.0 - self._close_from)))
        self.hold_during_close(robot, s)
        return motion.elapsed_s >= cfg.close_duration_s + cfg.spine.settle_s


class SoftOpenPalm(SoftHandover):
    """The seed's soft handover: pre-shape, compliant guarded descent onto the palm, close."""

    name = "soft-open-palm"
    approach_label = "descend"

    def preshape_command(self, robot: Robot) -> EffectorCommand:
        """The configured pre-shape, else the hand's own (soft-open-palm approaches partially closed)."""
        closure = self.config.preshape
        if closure is None:
            closure = robot.effector.preshape_closure
        return SetClosure(closure=DEFAULT_PRESHAPE if closure is None else closure)

    @property
    def approach_tilt_rad(self) -> float:  # type: ignore[override]  # overrides the base's default value
        return float(np.radians(self.config.approach_tilt_deg))

    def _descent_tool(self) -> NDArray[np.float64]:
        """The descent direction (against the hand normal) in the tilted tool's frame."""
        return tilt_about_tool_y(self.approach_tilt_rad).T[:, 2]

    def descent_end(self, robot: Robot, plan: SoftGraspPlan) -> Pose:
        return plan.deepest

    def begin_approach(self, robot: Robot, motion: Motion) -> None:
        cfg, plan = self.config, cast(SoftGraspPlan, self.soft_plan)  # planned before the approach
        self.gains = compliant_z(cfg.z_stiffness_n_per_m, cfg.stiff_n_per_m)
        self.posture = robot.joint_positions_rad()
        self.guard = GuardedMove(start=plan.above, direction=plan.above.rotation @ self._descent_tool(), distance_m=plan.descent_m,
                                 speed_mps=cfg.descent_speed_mps, threshold_n=cfg.force_threshold_n, t0_s=motion.clock_s)
        self.target = plan.above
        self.dwell_from: float | None = None
        self._close_from = None

    def approach(self, robot: Robot, motion: Motion) -> bool:
        # The tared wrist force against the descent (the tool z axis, untilted).
        force = float(robot.wrist_wrench().force_n @ (robot.tool_pose().rotation @ self._descent_tool()))
        self.target = self.guard.target(motion.clock_s, force)
        robot.set_impedance(self.target, self.gains, self.posture)
        if self.guard.status is GuardStatus.MOVING:
            return False
        if self.dwell_from is None:
            self.dwell_from = motion.clock_s
            motion.note(f"descent stopped: {self.guard.status.value} "
                        f"({force:.1f} N after {self.guard.stopped_at_m:.3f} m)")
        # The compliant hand lags its target: let it settle onto the palm before closing.
        return self.guard.status is GuardStatus.FORCE_REACHED or motion.clock_s - self.dwell_from >= self.config.dwell_s

    def hold_during_close(self, robot: Robot, ramped: float) -> None:
        press = self.config.press_while_closing_m * ramped
        target = self.target if press == 0 else Pose(
            position_m=cast(Vec3, tuple(np.asarray(self.target.position_m) + press * self.guard.direction)),
            quat_wxyz=self.target.quat_wxyz)
        robot.set_impedance(target, self.gains, self.posture)


class SoftBaselinePinch(SoftHandover):
    """The seed's baseline with the same hand: position control, a pinch that avoids the palm."""

    name = "soft-baseline-pinch"

    def descent_end(self, robot: Robot, plan: SoftGraspPlan) -> Pose:
        """Where the tool stops before it closes (grasp.py pinch_pose)."""
        hand_points = self.seen.hand_points_world if self.seen is not None else []
        return pinch_pose(plan, cast(OrientedBox, self.box), hand_points, robot.effector, self.config.palm_clearance_m)

    def begin_approach(self, robot: Robot, motion: Motion) -> None:
        self.pinch_pose = self.descent_end(robot, cast(SoftGraspPlan, self.soft_plan))
        self._close_from = None
        motion.start(self.pinch_pose, self.config.descent_speed_mps)

    def approach(self, robot: Robot, motion: Motion) -> bool:
        return motion.follow() and motion.elapsed_s > cast(CartesianMove, motion.move).duration_s + self.config.spine.settle_s

    def preshape_command(self, robot: Robot) -> EffectorCommand:
        """A pinching hand approaches with thumb and index already about the object (grasp.py
        pinch_preshape)."""
        gaps = robot.effector.pinch_gaps_m
        if robot.effector.pinch_point_tool_m is None or not gaps:
            return super().preshape_command(robot)
        return SetPinch(closure=pinch_preshape(cast(OrientedBox, self.box), gaps, self.config.pinch_margin_m))

    def closing_command(self, robot: Robot, closure: float) -> EffectorCommand:
        """A pinching hand closes its pinch; the one-synergy hand its synergy."""
        return super().closing_command(robot, closure) if robot.effector.pinch_point_tool_m is None else SetPinch(closure=closure)

    def hold_during_close(self, robot: Robot, ramped: float) -> None:
        robot.track_tool(self.pinch_pose)


__all__ = ["SoftBaselinePinch", "SoftHandover", "SoftOpenPalm"]
