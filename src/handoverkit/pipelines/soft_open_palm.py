"""The soft open-palm handover (seed 004) and its position-controlled pinch baseline, as
strategies of the handover spine (control/handover/), which runs every shared phase.

Both share perception and planning; the spine does everything after the grasp:

  perceive  render the scene's Kinect v1 every `spine.perception_period_s` of simulated time, run the
            perception chain (MediaPipe keypoints, hand plane, object mask, points, box on the
            hand plane), feed the world-frame box to the BoxStabilityMonitor until it is stable;
            no stable box within `spine.perception_timeout_s` ends the episode PERCEPTION_FAILURE
  plan      the grasp pose from the box and the hand plane (soft_grasp.plan_soft_grasp), checked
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

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, cast

import numpy as np
from numpy.typing import NDArray

from handoverkit.control.handover import GraspPlan, HandoverStrategy, Motion, PerceptionSnapshot, SpineConfig
from handoverkit.control.impedance import GuardedMove, GuardStatus, compliant_z
from handoverkit.control.motion import CartesianMove
from handoverkit.control.robots.base import HandoverTask, Robot
from handoverkit.core.camera import RGBDFrame
from handoverkit.core.effector import EffectorCommand, EffectorKind, SetClosure, SetPinch
from handoverkit.core.errors import ConfigError, HandoverkitError, PerceptionError, PlanningError
from handoverkit.core.geometry import Pose, Vec3
from handoverkit.core.observations import HandObservation, OrientedBox, PointCloud
from handoverkit.perception.box import BoxStabilityMonitor, StabilityConfig, box_on_hand_plane
from handoverkit.perception.chain import ChainConfig, ChainResult, run_chain
from handoverkit.perception.hand_search import HandSearch, HandSearchConfig
from handoverkit.perception.segmenter import SEGMENTERS, make_segmenter
from handoverkit.pipelines.registry import register_pipeline
from handoverkit.pipelines.soft_grasp import (
    SoftGraspPlan,
    box_to_world,
    grasp_rotation,
    plan_soft_grasp,
    rotation_with_fingers_along,
    tilt_about_tool_y,
)

if TYPE_CHECKING:
    from handoverkit.perception.hands_mediapipe import HandDetection, MediaPipeHands

IK_SEEDS = 4
PREFERRED_CAMERAS = ("palm-kinect", "side")  # the seed's Kinect v1 above the palm; else the side Kinect


SOFT_SPINE = SpineConfig(
    perception_period_s=0.05,  # simulated time between frames (render + chain ~50-80 ms wall)
    perception_timeout_s=6.0,  # on a Kinect v1 the first stable box of a small object takes 1-4 s of frames
    transit_speed_mps=0.45, angular_speed_rps=2.5, settle_s=0.25,
    lift_m=0.08, lift_speed_mps=0.10, release_timeout_s=3.0, retreat="home",
    carry_speed_mps=0.2,  # with the object: back to the initial position and on to the goal, palm down
    home_hold_s=2.0,  # the seed: back to the initial configuration, held there 2 s
    safety_fraction=0.5)


@dataclass(frozen=True, kw_only=True)
class SoftHandoverConfig:
    camera: str | None = None  # None: the first of PREFERRED_CAMERAS the scene has
    segmenter: str = "model-free"  # a name in perception.segmenter.SEGMENTERS
    # MediaPipe on the whole frame, then zoomed windows, then the last hand for a few frames
    # (perception/hand_search.py); HandSearchConfig(window_px=(), mirror=False, carry_frames=0): single images.
    hand_search: HandSearchConfig = HandSearchConfig()
    # MediaPipe's tracking mode on the whole frames (the palm detector runs only while no hand is
    # followed: about half the keypoint time); False: every frame as a single image, as before.
    mediapipe_tracking: bool = True
    # The seed's "volume and position stop changing" on the running median of 5 boxes (a quarter
    # of a second at the 20 Hz frame rate here): 10 smoothed boxes within 1 cm of their mean and
    # within 20 % in volume (perception/box.py's defaults; the seed gives no numbers).
    # Thin objects: sides steady within 5 mm pass as steady though their volume is not, and up to
    # two frames in a row without a box (too few points) do not restart the count.
    stability: StabilityConfig = StabilityConfig(median_of=5, max_extent_change_m=0.005, missing_frames=2)
    # Thin or dark objects (a marker, a badge holder on the palm) leave a Kinect v1 frame a handful
    # of points above the hand plane, too few for a box. A frame with fewer than
    # `accumulate_below_points` object points adds them to those of up to `accumulate_frames`
    # earlier such frames (world frame) taken while the hand stayed within `accumulate_hand_still_m`,
    # and the box is fitted to them all. 0: each frame alone, as the seed.
    accumulate_below_points: int = 40
    accumulate_frames: int = 10
    accumulate_hand_still_m: float = 0.01
    # Boxes whose minor in-plane side is at least this fraction of the major one are "round": the
    # seed's "y along the shortest side" is then arbitrary, and the fingers are laid along the
    # giver's hand instead (wrist to middle knuckle, from the keypoints), pointing to its wrist.
    round_ratio: float = 0.75
    offset_m: float = 0.08  # the seed's "fixed offset" above the box centre (not given there)
    # ... raised where the hand would not clear the object there: the soft hand's fingers and
    # thumb reach up to `Robot.effector.closing_reach_m` (6.5 cm) past the tool point, so over a
    # tall box (a standing Lego brick, a cup) the seed's offset put the thumb into the object or
    # the giver's fingers at the end of the transit (232 N once, on a pitched hand). The approach
    # pose keeps every part of the hand `approach_clearance_m` above the box top.
    approach_clearance_m: float = 0.02
    below_plane_m: float = 0.02  # the descent may end this far past the estimated hand plane
    dwell_s: float = 0.4  # a descent that reached its end waits this long for the compliant hand to settle
    # soft-open-palm: the hand turned about its tool y axis, fingertips toward the palm, while it
    # descends along the hand normal (0: the seed's palm parallel to the giver's).
    approach_tilt_deg: float = 0.0
    # soft-open-palm: while the hand closes, its impedance target goes on this far along the descent
    # (ramped with the closure), so the hand keeps pressing on the palm by up to z stiffness x this
    # (0: the seed, the target stays where the descent stopped).
    press_while_closing_m: float = 0.0
    preshape: float = 0.35  # synergy closure during the approach (0 open, 1 closed)
    descent_speed_mps: float = 0.06
    # The seed gives no number. 5 N: 5x the largest tared force measured while descending in free
    # space (below 1 N), well under what people find uncomfortable (the ISO/TS 15066 hand limit is
    # 140 N), and enough for the hand to settle onto the palm before it closes.
    force_threshold_n: float = 5.0
    z_stiffness_n_per_m: float = 200.0  # compliant_z's defaults: 200 N/m on z, 2000 N/m elsewhere
    stiff_n_per_m: float = 2000.0
    palm_clearance_m: float = 0.01  # baseline: the closing hand stays this far above the hand plane
    pinch_margin_m: float = 0.015  # baseline, pinching hand: the pads' clearance on each side of the object before closing
    close_duration_s: float = 1.0  # the synergy ramps from the pre-shape to closed (the SoftHand's motor takes ~1 s)
    # Experiment 2 of the seed: an error added to the estimated box centre, along the box's
    # shortest and longest in-plane sides (m); the object itself stays where it is.
    center_error_m: tuple[float, float] = (0.0, 0.0)
    # The shared phases with this seed's values (`--set spine.FIELD=VALUE`): lift along the hand
    # normal, back to the initial position, hold there, carry. `settle_s` also settles the closed
    # hand and the ended descent.
    spine: SpineConfig = field(default_factory=lambda: SOFT_SPINE)

    def __post_init__(self) -> None:
        for name in ("offset_m", "descent_speed_mps", "force_threshold_n", "z_stiffness_n_per_m", "stiff_n_per_m",
                     "close_duration_s", "approach_clearance_m"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"{name} must be positive, got {getattr(self, name)}")
        if not 0.0 <= self.preshape < 1.0:
            raise ConfigError(f"preshape must be in [0, 1), got {self.preshape}")
        if self.accumulate_below_points < 0 or self.accumulate_frames < 1 or not self.accumulate_hand_still_m > 0:
            raise ConfigError("accumulate_below_points must be >= 0, accumulate_frames >= 1 and accumulate_hand_still_m "
                              f"positive; got {self.accumulate_below_points}, {self.accumulate_frames}, "
                              f"{self.accumulate_hand_still_m}")
        if not 0.0 <= self.press_while_closing_m <= 0.1:
            raise ConfigError(f"press_while_closing_m must be in [0, 0.1] m, got {self.press_while_closing_m}")
        if not -60.0 <= self.approach_tilt_deg <= 60.0:
            raise ConfigError(f"approach_tilt_deg must be in [-60, 60] deg, got {self.approach_tilt_deg}")
        SEGMENTERS.get(self.segmenter)


class _SoftHandover(HandoverStrategy):
    """Perception and planning; subclasses approach and close. The spine does the rest."""

    name = "soft"
    effector_kind = EffectorKind.SOFT

    def __init__(self, config: SoftHandoverConfig | None = None) -> None:
        self.config = config or SoftHandoverConfig()
        self.spine = self.config.spine
        self.detector: MediaPipeHands | None = None
        self.tracker: MediaPipeHands | None = None
        self.chain_config = ChainConfig()

    # ---- perception ------------------------------------------------------------------------
    def start(self, robot: Robot, task: HandoverTask) -> None:
        self.shutdown()  # a strategy started for a new episode frees the last one's detector
        cfg = self.config
        names = robot.camera_names()
        self.camera = cfg.camera or next((c for c in PREFERRED_CAMERAS if c in names), None)
        if self.camera is None:
            raise HandoverkitError(f"the robot has none of the cameras {', '.join(PREFERRED_CAMERAS)} "
                                   f"(it has: {', '.join(names) or 'none'})")
        from handoverkit.perception.hands_mediapipe import MediaPipeHands

        # One hand followed: with two, MediaPipe looks for the second with the palm detector on every frame.
        self.tracker = MediaPipeHands(max_num_hands=1, static_image_mode=False) if cfg.mediapipe_tracking else None
        full = self.tracker.detect if self.tracker is not None else self._detect_single
        self.hands = HandSearch(full, cfg.hand_search, window_detect=self._detect_single)
        self.segmenter = make_segmenter(cfg.segmenter)
        self.monitor = BoxStabilityMonitor(cfg.stability)
        self.last_failure = "no frame yet"
        self.last_perception = None
        self.box: OrientedBox | None = None
        self.hand_x_world: NDArray[np.float64] | None = None
        self.hand_points_world: list[NDArray[np.float64]] = []  # the hand frame's origin, on the palm, per frame with a box
        self.sparse_frames: list[tuple[NDArray[np.float64], NDArray[np.float64]]] = []  # (hand position, object points), world
        self.soft_plan: SoftGraspPlan | None = None
        self.trace: list[Any] = []

    def _detect_single(self, rgb: NDArray[np.uint8]) -> list[HandDetection]:
        # Built at its first use: with tracking, most episodes never need the single-image graph
        # (zoomed windows, the mirrored frame), and building one costs 0.7 s of a 10 s episode.
        if self.detector is None:
            from handoverkit.perception.hands_mediapipe import MediaPipeHands

            self.detector = MediaPipeHands(max_num_hands=2)
        return self.detector.detect(rgb)

    def shutdown(self) -> None:
        # MediaPipe's graph keeps threads and ~100 MB alive until closed; an experiment runs
        # hundreds of episodes in one process.
        for name in ("detector", "tracker"):
            detector = getattr(self, name, None)
            setattr(self, name, None)
            if detector is not None:
                detector.close()

    def observe(self, robot: Robot) -> bool:
        # both set by start()
        frame = robot.camera(cast(str, self.camera)).read()
        res = run_chain(frame, self.hands.detect, self.segmenter, self.chain_config)
        if res.box is not None:
            self.last_perception = PerceptionSnapshot(frames=(frame,), chain=res)  # what the grasp was planned from
        box = self._accumulated_box(frame, res)
        if box is None and res.box is not None:
            box = box_to_world(res.box, frame.T_world_camera)
        stable = self.monitor.update(box)
        if box is None:
            failure = cast(tuple[str, str], res.failure)  # set when there is no box
            if failure[0] == "object_mask":  # nothing on that hand: a zoomed window's false hand
                self.hands.reject()
            self.last_failure = f"{failure[0]}: {failure[1]}"
            return False
        self.trace.append({"t_s": frame.timestamp_s, "box_center_m": [float(v) for v in box.center_m],
                           "box_extent_m": [float(v) for v in box.extent_m]})
        # a box found: the monitor has one to smooth, and the chain a hand
        self.box = _with_center_error(cast(OrientedBox, self.monitor.smoothed_box), self.config.center_error_m)
        hand = cast(HandObservation, res.hand)
        self.hand_x_world = frame.T_world_camera.rotation @ hand.T_camera_hand.rotation[:, 0]
        self.hand_points_world = (self.hand_points_world + [frame.T_world_camera.transform_points(np.asarray(hand.T_camera_hand.position_m))])[-10:]
        self.last_failure = "box found, not yet stable"
        return stable

    def _accumulated_box(self, frame: RGBDFrame, res: ChainResult) -> OrientedBox | None:
        """The world box of this and the earlier sparse frames' object points (see
        SoftHandoverConfig.accumulate_below_points), or None when this frame is not sparse or all
        of them are still too few; a frame with enough points of its own starts afresh."""
        cfg = self.config
        if res.object_points is None or res.hand is None:  # no hand or no mask: nothing to add
            return None
        if len(res.object_points) >= cfg.accumulate_below_points:
            self.sparse_frames = []
            return None
        T_world_hand = frame.T_world_camera.compose(res.hand.T_camera_hand)
        here = np.asarray(T_world_hand.position_m)
        points = frame.T_world_camera.transform_points(res.object_points.points_m)
        kept = [(p, q) for p, q in self.sparse_frames if np.linalg.norm(p - here) <= cfg.accumulate_hand_still_m]
        self.sparse_frames = (kept + [(here, points.reshape(-1, 3))])[-cfg.accumulate_frames:]
        cloud = PointCloud(points_m=np.concatenate([q for _, q in self.sparse_frames]), frame="world")
        try:
            return box_on_hand_plane(cloud, T_world_hand, method=self.chain_config.box_method,
                                     complete_hidden_side=self.chain_config.complete_hidden_side,
                                     viewpoint_m=np.asarray(frame.T_world_camera.position_m))
        except PerceptionError:
            return None

    # ---- planning ----------------------------------------------------------------------------
    def plan(self, robot: Robot) -> GraspPlan:
        self.soft_plan = self._plan_grasp(robot)
        p = self.soft_plan
        return GraspPlan(pregrasp=p.above, preshape=self.preshape_command(robot),
                         object_center_m=cast(Vec3, tuple(float(v) for v in p.box_center_m)),
                         lift_direction=cast(Vec3, tuple(float(v) for v in p.hand_normal)))

    def _grasp_rotations(self) -> list[np.ndarray]:
        """Tool orientations to try, best first (see SoftHandoverConfig.round_ratio)."""
        box = cast(OrientedBox, self.box)  # planned from a box
        major, minor = float(box.extent_m[0]), float(box.extent_m[1])
        seed_rule = [grasp_rotation(box, np.array([sign, 0.0, 0.0])) for sign in (1.0, -1.0)]
        swapped_box = OrientedBox(center_m=box.center_m, R_frame_box=box.R_frame_box[:, [1, 0, 2]] * [1, -1, 1],
                                  extent_m=box.extent_m[[1, 0, 2]], frame=box.frame)
        swapped = [grasp_rotation(swapped_box, np.array([sign, 0.0, 0.0])) for sign in (1.0, -1.0)]
        along_hand: list[NDArray[np.float64]] = []
        if self.hand_x_world is not None:
            for sign in (-1.0, 1.0):  # fingers toward the giver's wrist first, then toward its fingers
                try:
                    along_hand.append(rotation_with_fingers_along(box, sign * self.hand_x_world))
                except HandoverkitError:
                    pass
        if major > 0 and minor / major >= self.config.round_ratio:
            return along_hand + seed_rule + swapped
        return seed_rule + swapped + along_hand

    def _plan_grasp(self, robot: Robot) -> SoftGraspPlan:
        """The first of `_grasp_rotations` the arm reaches (above the box and at the descent's
        end), each tried from several IK seeds (each of the seed's two signs is the other turned
        a half turn about the normal)."""
        cfg, box = self.config, cast(OrientedBox, self.box)  # planned from a box
        offset = max(cfg.offset_m, 0.5 * float(box.extent_m[2]) + robot.effector.closing_reach_m + cfg.approach_clearance_m)
        plans = [plan_soft_grasp(box, offset_m=offset, below_plane_m=cfg.below_plane_m, rotation=R,
                                 tilt_rad=self.approach_tilt_rad) for R in self._grasp_rotations()]
        q_home = robot.home_joints_rad
        lo, hi = robot.joint_limits_rad
        tried = []
        for plan in plans:
            end = self.descent_end(robot, plan)
            rng = np.random.default_rng(0)
            for attempt in range(IK_SEEDS):  # the nearest branch first, then seeds around home
                seed = q_home if attempt == 0 else np.clip(q_home + rng.normal(0, 0.5, q_home.shape), lo, hi)
                above = robot.solve_ik(plan.above, seed)
                low = robot.solve_ik(end, above.q_rad) if above.converged else None
                if above.converged and low is not None and low.converged:
                    return plan
            tried.append("above" if not above.converged else "at the grasp")
        raise PlanningError(f"the arm reaches none of {len(plans)} grasp orientations over the box at "
                            f"{np.round(box.center_m, 3).tolist()} (IK failed: {', '.join(tried)})")

    # ---- to override -------------------------------------------------------------------------
    preshape_closure = 0.0
    approach_tilt_rad = 0.0

    def preshape_command(self, robot: Robot) -> EffectorCommand:
        return SetClosure(closure=self.preshape_closure)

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


class SoftOpenPalm(_SoftHandover):
    """The seed's soft handover: pre-shape, compliant guarded descent onto the palm, close."""

    name = "soft-open-palm"
    approach_label = "descend"

    @property
    def preshape_closure(self) -> float:  # type: ignore[override]  # overrides the base's default value
        return self.config.preshape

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


class SoftBaselinePinch(_SoftHandover):
    """The seed's baseline with the same hand: position control, a pinch that avoids the palm."""

    name = "soft-baseline-pinch"

    def descent_end(self, robot: Robot, plan: SoftGraspPlan) -> Pose:
        """Where the tool stops before it closes.

        A hand with a thumb-index synergy (`EffectorInfo.pinch_point_tool_m`) pinches: its pinch
        point goes over the box centre, at the centre's height or, if that is lower, as low as
        keeps every part of the closing pinch `palm_clearance_m` above the estimated hand plane.
        A one-synergy hand closes whole: the tool stops where the hand's whole closing motion
        stays `palm_clearance_m` above the plane."""
        n, c = np.asarray(plan.hand_normal), np.asarray(plan.box_center_m)
        half_height = 0.5 * float(cast(OrientedBox, self.box).extent_m[2])
        # The palm under the object: the box's bottom face sits on the points seen above the
        # palm, which for a ball or a brick on its side miss its lower part (points 8 mm above the
        # plane, the sides the camera does not see), so the palm is taken from the hand frames
        # of the last frames (median distance along the normal) unless they disagree with the box.
        below = [float((c - np.asarray(q)) @ n) for q in self.hand_points_world]
        center_height = float(np.median(below)) if below else half_height
        if not half_height <= center_height <= half_height + 0.04:
            center_height = half_height
        plane = c - center_height * n
        e, clearance = robot.effector, self.config.palm_clearance_m
        if e.pinch_point_tool_m is not None:
            pp = np.asarray(e.pinch_point_tool_m)
            R = plan.above.rotation
            # the tool z axis points into the plane: the tool sits pp[2] above the pinch point
            pinch_height = max(center_height, e.pinch_reach_m + clearance - float(pp[2]))
            p = plane + pinch_height * n - R @ pp
        else:
            p = plane + (e.closing_reach_m + clearance) * n
        above = np.asarray(plan.above.position_m)
        if (p - above) @ n > 0:  # the pinch point must not be above the start of the approach
            p = above + (p - above) - ((p - above) @ n) * n
        return Pose(position_m=tuple(p), quat_wxyz=plan.above.quat_wxyz)

    def begin_approach(self, robot: Robot, motion: Motion) -> None:
        self.pinch_pose = self.descent_end(robot, cast(SoftGraspPlan, self.soft_plan))
        self._close_from = None
        motion.start(self.pinch_pose, self.config.descent_speed_mps)

    def approach(self, robot: Robot, motion: Motion) -> bool:
        return motion.follow() and motion.elapsed_s > cast(CartesianMove, motion.move).duration_s + self.config.spine.settle_s

    def preshape_command(self, robot: Robot) -> EffectorCommand:
        """A pinching hand approaches with thumb and index already about the object: the most
        closed pinch whose pads stay `pinch_margin_m` clear of each side of the box's shorter
        in-plane side (like a gripper opened a little wider than the object)."""
        gaps = robot.effector.pinch_gaps_m
        if robot.effector.pinch_point_tool_m is None or not gaps:
            return super().preshape_command(robot)
        need = float(cast(OrientedBox, self.box).extent_m[1]) + 2 * self.config.pinch_margin_m
        closures = np.linspace(0.0, 1.0, len(gaps))
        wide = [c for c, g in zip(closures, gaps) if g >= need]
        return SetPinch(closure=float(max(wide)) if wide else 0.0)

    def closing_command(self, robot: Robot, closure: float) -> EffectorCommand:
        """A pinching hand closes its pinch; the one-synergy hand its synergy."""
        return super().closing_command(robot, closure) if robot.effector.pinch_point_tool_m is None else SetPinch(closure=closure)

    def hold_during_close(self, robot: Robot, ramped: float) -> None:
        robot.track_tool(self.pinch_pose)


__all__ = ["PREFERRED_CAMERAS", "SoftBaselinePinch", "SoftHandoverConfig", "SoftOpenPalm"]


def _with_center_error(box: OrientedBox, error_m: tuple[float, float]) -> OrientedBox:
    """The box moved by `error_m` along its shortest and longest in-plane sides (Experiment 2)."""
    if not any(error_m):
        return box
    R = box.R_frame_box  # columns: longest in-plane side, shortest in-plane side, hand normal
    shift = R[:, 1] * error_m[0] + R[:, 0] * error_m[1]
    return OrientedBox(center_m=np.asarray(box.center_m) + shift, R_frame_box=R, extent_m=box.extent_m, frame=box.frame)


register_pipeline(SoftOpenPalm, SoftHandoverConfig,
                  "soft open palm (seed 004): MediaPipe hand plane, object box, impedance descent onto the palm")
register_pipeline(SoftBaselinePinch, SoftHandoverConfig,
                  "the soft seed's baseline: position-controlled pinch above the palm")
