"""The robot-to-human handover oriented by object affordances (seed 000), three ways to orient:
`r2h-rule`, `r2h-observation` and `r2h-random`, as strategies of the handover spine.

  perceive  the table camera's RGB-D frame -> the affordance segmenter (UMD ids per pixel) -> the
            labelled object points in the world -> a source cloud chosen by the affordances seen
            (two sources for the rule method, seven for the observation method) -> affordance-aware
            ICP -> the object's pose (perception/affordance_icp.py); a container's pose from its
            geometry instead, upright with its handle if one sticks out (perception/container_pose.py)
  plan      a top-down parallel-jaw grasp on the part not meant for the receiver (the utility part:
            blade, head, bowl; a container's rim; a bottle's top), on the observed labelled points
            (grasping/utility_grasp.py), reachable by IK
  pick      reach above it, descend, close, lift (the spine)
  present   (with the pose of the look before the grasp, carried with the tool: no second look)
            the receiver from the 2D laser scan, the giver's frame at the robot base facing it,
            the handover location at the midpoint at `handover_height_m`; the object's orientation
            in that frame by the method; the tool pose that puts the object there, reachable by IK
  hand over wait for the receiver's pull on the wrist, open, back out, home (the spine)

Orientation methods (grasping/orientation.py):
- rule: a tool's handle towards the receiver, a container upright. The rule fixes only what it
  demands (the seed: "the rule-based method offers flexibility in orientation as long as the given
  rule is met"): a tool may roll about its handle axis and a container turn about the vertical,
  tried in turn until the arm reaches the pose;
- observation: the learned handover orientation (the seed's median of observations) of the class
  whose one-hot affordance vector is nearest the one seen (k-NN), exactly; only the location may
  move a little. `--set orientations=FILE` takes a file of `handoverkit orientation learn`;
- random: a uniformly random orientation (the seed's baseline); a draw the arm cannot reach is
  drawn again, up to `random_draws` times.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

from handoverkit.control.handover import GraspPlan, HandoverStrategy, Motion, PerceptionSnapshot, SpineConfig
from handoverkit.control.motion import CartesianMove, line_followable
from handoverkit.control.robots.base import HandoverTask, Robot
from handoverkit.core.effector import EffectorKind, SetClosure
from handoverkit.core.errors import ConfigError, PerceptionError, PlanningError
from handoverkit.core.geometry import Pose, axis_angle_to_quat, matrix_to_quat, quat_to_matrix
from handoverkit.grasping.utility_grasp import UtilityGrasp, UtilityGraspConfig, plan_utility_grasp
from handoverkit.pipelines.registry import register_pipeline
from handoverkit.pipelines.robot_to_human_seen import ObjectEstimate, R2HSeen

METHODS = ("rule", "observation", "random")


R2H_SPINE = SpineConfig(perception_timeout_s=3.0, transit_speed_mps=0.35, angular_speed_rps=1.2, settle_s=0.15,
                        lift_m=0.15, lift_speed_mps=0.12, confirm_timeout_s=1.5, back_out_m=0.10,
                        back_out_speed_mps=0.12)


@dataclass(frozen=True, kw_only=True)
class RobotToHumanConfig:
    camera: str = "table"
    min_object_pixels: int = 150
    max_object_range_m: float = 1.6  # points beyond this from the camera are not on the table
    robot_base_radius_m: float = 0.14  # points this near the base's vertical axis are the arm itself
    table_offset_m: float = 0.0  # the table top's height above the robot base (it stands on the table)
    crop_margin: float = 0.25  # the segmenter's crop: the object's pixel box grown by this fraction a side
    handover_height_m: float = 1.10  # world height of the handover location: a standing adult's elbow to chest
    pregrasp_m: float = 0.10  # the reach ends this far above the grasp
    approach_speed_mps: float = 0.10
    random_draws: int = 20
    ik_seeds: int = 3
    # The affordance segmenter's weights: "" is the shipped default (the pretrained-encoder net),
    # "unet" the small net trained from scratch, else a path to a .pt with its .json.
    segmenter: str = ""
    # The shared phases with this seed's values (`--set spine.FIELD=VALUE`): the pick lifts the
    # object 15 cm off the table before presenting it.
    spine: SpineConfig = field(default_factory=lambda: R2H_SPINE)

    def __post_init__(self) -> None:
        if self.segmenter not in ("", "unet"):
            from pathlib import Path

            if not (Path(self.segmenter).is_file() and Path(self.segmenter).with_suffix(".json").is_file()):
                raise ConfigError(f"segmenter {self.segmenter!r}: no such weights file with its .json beside it; "
                                  "accepted: '' (the default), 'unet', or a path to weights")
        if self.min_object_pixels < 10:
            raise ConfigError(f"min_object_pixels must be at least 10, got {self.min_object_pixels}")
        if not 0.6 <= self.handover_height_m <= 1.6:
            raise ConfigError(f"handover_height_m must be in [0.6, 1.6] m, got {self.handover_height_m}")
        for name in ("pregrasp_m", "approach_speed_mps", "max_object_range_m", "robot_base_radius_m"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"{name} must be positive, got {getattr(self, name)!r}")
        if not (-0.5 <= self.table_offset_m <= 0.5 and 0.0 <= self.crop_margin <= 1.0):
            raise ConfigError(f"table_offset_m must be in [-0.5, 0.5] m and crop_margin in [0, 1], got "
                              f"{self.table_offset_m}, {self.crop_margin}")
        if self.random_draws < 1 or self.ik_seeds < 1:
            raise ConfigError("random_draws and ik_seeds must be at least 1")


def _rot_z(deg: float) -> NDArray[np.float64]:
    return quat_to_matrix(axis_angle_to_quat(np.array([0.0, 0.0, 1.0]), math.radians(deg)))


def _rot_x(deg: float) -> NDArray[np.float64]:
    return quat_to_matrix(axis_angle_to_quat(np.array([1.0, 0.0, 0.0]), math.radians(deg)))


class RobotToHuman(HandoverStrategy):
    """The pick, the receiver and the presentation; subclasses choose the orientation method."""

    name = "r2h-rule"
    method = "rule"
    effector_kind = EffectorKind.PARALLEL_JAW
    robot_to_human = True
    approach_label = "descend"
    # the last look's frame, affordance map, crop and fitted model (None: a locate that did not look,
    # such as the oracle's from the truth, which sets up in its own `start`)
    _look: tuple[Any, ...] | None = None

    def __init__(self, config: RobotToHumanConfig | None = None) -> None:
        self.config = config or RobotToHumanConfig()
        self.spine = self.config.spine

    # ---- perception ------------------------------------------------------------------------------
    def start(self, robot: Robot, task: HandoverTask) -> None:
        from handoverkit.perception.affordance_models import load_affordance_models
        from handoverkit.perception.affordance_segmenter import AffordanceSegmenter

        if self.config.camera not in robot.camera_names():
            raise PerceptionError(f"the robot has no camera {self.config.camera!r} (it has {', '.join(robot.camera_names())})")
        if not robot.has_laser():
            raise PerceptionError("robot-to-human pipelines find the receiver with a 2D laser scanner; the robot has none")
        from handoverkit.perception.affordance_segmenter import UNET_WEIGHTS

        choice = self.config.segmenter
        self.segmenter = AffordanceSegmenter(None if not choice else UNET_WEIGHTS if choice == "unet" else choice)
        self.sources = load_affordance_models()
        self.rng = np.random.default_rng(int(round(robot.time_s * 1000)) + 17)
        self.estimate: ObjectEstimate | None = None
        self.grasp: UtilityGrasp | None = None
        self.T_tool_object: NDArray[np.float64] | None = None
        self.towards_receiver: NDArray[np.float64] | None = None
        self.trace = []
        self.last_failure = "no frame yet"
        self.last_perception = None
        self._look = None

    def locate(self, robot: Robot) -> ObjectEstimate:
        """The object from one frame of the table camera: what stands on the table (from depth), the
        affordance segmenter on that region, the labelled points matched by affordance-aware ICP."""
        from handoverkit.perception.affordance_icp import affordance_icp, present_labels, select_source
        from handoverkit.perception.pointcloud import deproject_pixels

        cfg = self.config
        frame = robot.camera(cfg.camera).read()
        depth = np.nan_to_num(np.asarray(frame.depth_m, dtype=np.float32), nan=0.0)
        v, u = np.nonzero((depth > 0) & (depth < cfg.max_object_range_m))
        T = frame.T_world_camera
        pts = deproject_pixels(u, v, depth[v, u], frame.intrinsics) @ T.rotation.T + np.asarray(T.position_m)
        # What stands on the table top (3 mm to 40 cm above it), the arm's own column left out:
        # the object's support, model-free; the segmenter then only labels its parts.
        base = np.asarray(robot.base_pose().position_m)
        table_z = self._table_z(robot)
        on_table = (pts[:, 2] > table_z + 0.003) & (pts[:, 2] < table_z + 0.4)
        on_table &= np.linalg.norm(pts[:, :2] - base[:2], axis=1) > cfg.robot_base_radius_m
        if int(on_table.sum()) < cfg.min_object_pixels:
            raise PerceptionError(f"{int(on_table.sum())} pixels stand on the table (at least {cfg.min_object_pixels} "
                                  "needed): no object in view of the table camera")
        near = np.linalg.norm(pts[:, :2] - np.median(pts[on_table, :2], axis=0), axis=1) < 0.3
        support = on_table & near
        u, v, pts = u[support], v[support], pts[support]
        # Only what touches the table: the arm at its home pose hangs into that window in some views
        # (a mug's frame held 1,700 arm pixels 35 cm up beside its 6,000), and the segmenter labels it.
        standing = _touching_table(pts, table_z)
        if int(standing.sum()) >= cfg.min_object_pixels:
            u, v, pts = u[standing], v[standing], pts[standing]
        label_map = self._segment_region(frame.rgb, depth, u, v)
        labels = label_map[v, u]
        keep = labels > 0
        if int(keep.sum()) < cfg.min_object_pixels:
            raise PerceptionError(f"the segmenter labelled {int(keep.sum())} of the object's {len(u)} pixels "
                                  f"(at least {cfg.min_object_pixels} needed)")
        pts, lab = pts[keep], labels[keep].astype(np.uint8)
        seen = frozenset(present_labels(lab))
        if select_source(seen, "rule", self.sources) is self.sources["rule:container"]:
            self._look = (frame, label_map, self._crop, None, None)
            return self._container(pts, lab, seen, table_z)
        source = select_source(seen, "observation" if self.method == "observation" else "rule", self.sources)
        est = affordance_icp(pts, lab, source, config=_icp_config())
        # for the report: the source cloud where the fit put it
        self._look = (frame, label_map, self._crop, est.T_frame_object.transform_points(source.points_m), source.labels)
        return ObjectEstimate(points_m=pts, labels=lab, labels_present=seen, T_world_object=est.T_frame_object,
                              source=source.name)

    def _container(self, pts: NDArray, lab: NDArray, seen: frozenset[int], table_z: float) -> ObjectEstimate:
        """A container (what the rule's test calls one: wrap-grasp, or contain without grasp): its
        pose from the geometry of its points (perception/container_pose.py), upright on the table
        with its handle, if one sticks out of its body, at the frame's -x; not by ICP on a source,
        which the segmenter's container labels tilted by 15-177 deg, and whose generic cup has no
        handle. The methods then act on what was found: a container with a handle is grasp +
        contain (the mug's combination), one without keeps the container affordances seen."""
        from handoverkit.perception.container_pose import container_pose

        found = container_pose(pts, table_z_m=table_z)
        handle = found.handle_azimuth_rad
        acts_on = frozenset({1, 4}) if handle is not None else frozenset(seen & {4, 7})
        self.trace.append({"container": {"seen": sorted(seen), "handle_deg": None if handle is None else round(math.degrees(handle), 1),
                                         "sticking_out": found.handle_points, "concentration": round(found.concentration, 2),
                                         "radius_cm": round(100 * found.radius_m, 1)}})
        return ObjectEstimate(points_m=pts, labels=lab, labels_present=acts_on, T_world_object=found.T_world_object,
                              source="container-geometry")

    def _table_z(self, robot: Robot) -> float:
        """The table top's world height: the robot stands on it, `table_offset_m` above or below."""
        return float(robot.base_pose().position_m[2]) + self.config.table_offset_m

    def _segment_region(self, rgb: NDArray[np.uint8], depth: NDArray[np.float32], u: NDArray, v: NDArray
                        ) -> NDArray[np.uint8]:
        """Affordance ids for the whole frame, segmented on a crop around the pixels (u, v) grown by a
        margin: the object then fills the net's input instead of a few of its pixels."""
        h, w = depth.shape
        u0, u1 = np.percentile(u, [1, 99])
        v0, v1 = np.percentile(v, [1, 99])
        half = 0.5 * max(u1 - u0, v1 - v0) * (1 + 2 * self.config.crop_margin) + 8
        cu, cv = (u0 + u1) / 2, (v0 + v1) / 2
        a, b = int(max(0, cu - half)), int(min(w, cu + half + 1))
        c, d = int(max(0, cv - half)), int(min(h, cv + half + 1))
        out = np.zeros((h, w), np.uint8)
        self._crop = (a, c, b, d)  # kept for the report's picture
        out[c:d, a:b] = self.segmenter.segment(np.ascontiguousarray(rgb[c:d, a:b]), np.ascontiguousarray(depth[c:d, a:b]))
        return out

    def observe(self, robot: Robot) -> bool:
        try:
            self.estimate = self.locate(robot)
        except PerceptionError as exc:
            self.last_failure = str(exc)
            return False
        e = self.estimate
        look, self._look = self._look, None
        if look is not None:  # a locate of this class (the oracle's answers from the truth, unseen)
            frame, label_map, crop, model_m, model_labels = look
            self.last_perception = PerceptionSnapshot(frames=(frame,), detail=R2HSeen(
                estimate=e, affordance_px=label_map, crop_px=crop, model_points_m=model_m, model_labels=model_labels))
        self.trace.append({"t_s": round(robot.time_s, 3), "labels": sorted(e.labels_present), "source": e.source,
                           "T_world_object": [round(float(x), 4) for x in (*e.T_world_object.position_m, *e.T_world_object.quat_wxyz)]})
        return True

    # ---- the pick ----------------------------------------------------------------------------------
    def plan(self, robot: Robot) -> GraspPlan:
        e = cast(ObjectEstimate, self.estimate)  # observed before planning
        aperture = robot.effector.max_aperture_m or 0.08
        grasp = plan_utility_grasp(e.points_m, e.labels, table_z_m=self._table_z(robot),
                                   config=UtilityGraspConfig(aperture_m=aperture))
        g = grasp.grasp
        for turn in (0.0, 180.0):  # the jaws are symmetric: the wrist may turn half a turn
            R = g.rotation @ _rot_z(turn)
            pose = Pose(position_m=g.position_m, quat_wxyz=tuple(matrix_to_quat(R)))
            if self._reachable(robot, _above(pose, self.config.pregrasp_m)) and self._reachable(robot, pose):
                self.grasp = UtilityGrasp(grasp=pose, width_m=grasp.width_m, part=grasp.part)
                break
        else:
            raise PlanningError(f"the grasp on the object's {grasp.part} part is out of the arm's reach")
        centre = e.points_m.mean(axis=0)
        return GraspPlan(pregrasp=_above(self.grasp.grasp, self.config.pregrasp_m), preshape=SetClosure(closure=0.0),
                         object_center_m=cast(Any, tuple(float(c) for c in centre)))

    def _reachable(self, robot: Robot, pose: Pose) -> bool:
        q0 = robot.home_joints_rad
        lo, hi = robot.joint_limits_rad
        rng = np.random.default_rng(0)
        for k in range(self.config.ik_seeds):
            seed = q0 if k == 0 else np.clip(q0 + rng.normal(0, 0.5, q0.shape), lo, hi)
            if robot.solve_ik(pose, seed).converged:
                return True
        return False

    def begin_approach(self, robot: Robot, motion: Motion) -> None:
        g = cast(UtilityGrasp, self.grasp).grasp
        motion.start(g, self.config.approach_speed_mps, start=_above(g, self.config.pregrasp_m))

    def approach(self, robot: Robot, motion: Motion) -> bool:
        arrived = motion.follow()
        return arrived and motion.elapsed_s > cast(CartesianMove, motion.move).duration_s + 0.15

    def close_hand(self, robot: Robot, motion: Motion) -> bool:
        robot.command_effector(SetClosure(closure=1.0))
        motion.hold()
        if motion.elapsed_s < 0.6:  # the jaws' travel
            return False
        e = cast(ObjectEstimate, self.estimate)
        self.T_tool_object = np.linalg.inv(robot.tool_pose().matrix) @ e.T_world_object.matrix
        return True

    # ---- the presentation ----------------------------------------------------------------------
    def presentation_pose(self, robot: Robot, object_in_tool_m: NDArray[np.float64]) -> Pose:
        from handoverkit.perception.receiver import estimate_receiver
        from handoverkit.perception.receiver_laser import giver_frame

        self._relocate(robot)
        scan = robot.laser_scan()
        receiver = estimate_receiver(scan)
        frame = giver_frame(receiver.position_m, robot.base_pose())
        location = frame.handover_location_m(self.config.handover_height_m)
        R_world_giver = frame.T_world_giver.rotation
        self.towards_receiver = R_world_giver[:, 0].copy()  # horizontal: the giver frame's z is up
        T_tool_object = cast(NDArray[np.float64], self.T_tool_object)  # set at the closure
        T_object_tool = np.linalg.inv(T_tool_object)
        # The held object's centre (in the tool frame) goes to the handover location.
        centre_tool = np.asarray(object_in_tool_m)
        seeds = (robot.joint_positions_rad(), robot.home_joints_rad)
        towards_base = -R_world_giver[:, 0]
        # The seed's midpoint first; then a little higher, lower or nearer the robot (still between
        # the two, so the receiver's reach decides, not the arm's).
        locations = [location + d for d in (np.zeros(3), np.array([0, 0, 0.06]), np.array([0, 0, -0.06]),
                                            0.06 * towards_base, 0.06 * towards_base + np.array([0, 0, 0.06]))]
        e = cast(ObjectEstimate, self.estimate)
        orientations = list(self._orientations(e.labels_present))
        poses = []  # the midpoint with every orientation first: the receiver's reach matters more than the turn
        for where in locations:
            for R_giver_object in orientations:
                R_world_tool = R_world_giver @ R_giver_object @ T_object_tool[:3, :3]
                poses.append((Pose(position_m=tuple(where - R_world_tool @ centre_tool),
                                   quat_wxyz=tuple(matrix_to_quat(R_world_tool))), where, R_giver_object))
        tool, q_now = robot.tool_pose(), seeds[0]
        # Best: reached along a straight tool line (the object carried steadily); else any pose the
        # arm reaches, in joint space (the spine decides how to move).
        chosen = next((p for p in poses if robot.solve_ik(p[0], q_now).converged and line_followable(robot, tool, p[0], q_now)),
                      None) or next((p for p in poses if any(robot.solve_ik(p[0], q).converged for q in seeds)), None)
        tried = len(orientations)
        if chosen is not None:
            pose, where, R_giver_object = chosen
            self.trace.append({"receiver_m": [round(float(x), 3) for x in receiver.position_m],
                               "location_m": [round(float(x), 3) for x in where],
                               "R_giver_object": np.round(R_giver_object, 3).tolist()})
            self._show_receiver(scan, receiver.position_m, where)
            return pose
        raise PlanningError(f"none of the {tried} {self.method} handover orientations is reachable at or near the "
                            f"handover location {np.round(location, 2).tolist()} m")

    def _show_receiver(self, scan: Any, receiver_m: NDArray[np.float64], location_m: NDArray[np.float64]) -> None:
        """The report's snapshot gains the sweep, the receiver and the handover location."""
        snap = self.last_perception
        if snap is not None and isinstance(snap.detail, R2HSeen):
            self.last_perception = replace(snap, detail=replace(snap.detail, scan=scan, receiver_m=np.asarray(receiver_m),
                                                                handover_location_m=np.asarray(location_m)))

    def back_out_direction(self, robot: Robot) -> NDArray[np.float64]:
        """Out of the grasp and away from the receiver at once: the tool axis reversed plus the
        horizontal direction from the receiver to the robot base (an object presented turned can
        leave the tool axis pointing at the person's hand)."""
        out = -robot.tool_pose().rotation[:, 2]
        if self.towards_receiver is not None:
            out = out / np.linalg.norm(out) - self.towards_receiver
        return cast(NDArray[np.float64], out / max(float(np.linalg.norm(out)), 1e-9))

    def _relocate(self, robot: Robot) -> None:
        """Where the object sits in the hand for the presentation: the pose of the look before the
        grasp, carried with the tool since the closure, unless `look_in_hand` gives another."""
        T_tool_object = cast(NDArray[np.float64], self.T_tool_object)  # set at the closure
        seen = self.look_in_hand(robot, Pose.from_matrix(robot.tool_pose().matrix @ T_tool_object))
        if seen is None:
            return
        self.T_tool_object = np.linalg.inv(robot.tool_pose().matrix) @ seen.matrix
        self.trace.append({"relocate": [round(float(x), 4) for x in (*seen.position_m, *seen.quat_wxyz)]})

    def look_in_hand(self, robot: Robot, predicted: Pose) -> Pose | None:
        """The held object's pose from a look once it is lifted; None keeps `predicted`.

        The pipelines do not look again (the seed computes the pose once): a second look of the
        table camera sees the hand around the object, which the segmenter labels as a part (the
        Franka Hand as "pound", with ten times the object's pixels), and a pose found afresh from
        it was wrong by 60-177 deg where the carried one was within 4-22 deg (knife, 4 seeds;
        docs/robot_to_human.md). The oracle answers with the true pose in the hand."""
        return None

    def _orientations(self, labels_present: frozenset[int]):
        """Object orientations in the giver's frame, in the order to try them."""
        from handoverkit.grasping.orientation import rule_orientation

        base = quat_to_matrix(np.asarray(rule_orientation(labels_present)))
        upright = base[2, 2] > 0.9 and not _is_tool(labels_present)
        if upright:  # a container: any turn about the vertical keeps it upright; one with a handle (a
            # mug) keeps the handle on the receiver's side
            turns = (0, 20, -20, 40, -40) if 1 in labels_present else (0, 45, -45, 90, -90, 135, -135, 180)
            for deg in turns:
                yield _rot_z(deg) @ base
        else:  # a tool: any roll about its handle axis keeps the handle pointing at the receiver
            for deg in (0, 30, -30, 60, -60, 90, -90, 180):
                for yaw in (0, 20, -20):  # the handle within the judge's 45 deg of the receiver's direction
                    yield _rot_z(yaw) @ base @ _rot_x(deg)


def _touching_table(pts: NDArray, table_z: float, voxel_m: float = 0.015, touch_m: float = 0.015) -> NDArray[np.bool_]:
    """Which points belong to a connected part (26-connected `voxel_m` cells) with a point within
    `touch_m` of the table top: an object on the table, not something hovering above it."""
    from scipy import ndimage

    cells = np.floor((pts - pts.min(axis=0)) / voxel_m).astype(int)
    grid = np.zeros(cells.max(axis=0) + 1, bool)
    grid[tuple(cells.T)] = True
    parts, _ = ndimage.label(grid, structure=np.ones((3, 3, 3)))
    of_point = parts[tuple(cells.T)]
    out: NDArray[np.bool_] = np.isin(of_point, np.unique(of_point[pts[:, 2] < table_z + touch_m]))
    return out


def _is_tool(labels: frozenset[int]) -> bool:
    return 1 in labels and bool(labels & {2, 3, 5, 6})


def _icp_config():
    from handoverkit.perception.affordance_icp import AffordanceICPConfig

    return AffordanceICPConfig(up_m=(0.0, 0.0, 1.0))  # the points are in the world: z is up


def _above(pose: Pose, height_m: float) -> Pose:
    return Pose(position_m=(pose.position_m[0], pose.position_m[1], pose.position_m[2] + height_m), quat_wxyz=pose.quat_wxyz)


@dataclass(frozen=True, kw_only=True)
class RobotToHumanObservationConfig(RobotToHumanConfig):
    # A file written by `handoverkit orientation learn` (`--set orientations=FILE`); empty: the
    # shipped one. Read here, so that a missing or malformed file fails before any episode.
    orientations: str = ""

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.orientations:
            from handoverkit.grasping.orientation import ObservationOrientation

            ObservationOrientation.from_file(self.orientations)


class RobotToHumanObservation(RobotToHuman):
    name = "r2h-observation"
    method = "observation"

    def __init__(self, config: RobotToHumanConfig | None = None) -> None:
        super().__init__(config or RobotToHumanObservationConfig())

    def start(self, robot: Robot, task: HandoverTask) -> None:
        from handoverkit.grasping.orientation import DEFAULT_ORIENTATIONS_PATH, ObservationOrientation

        super().start(robot, task)
        self.observed = ObservationOrientation.from_file(getattr(self.config, "orientations", "") or DEFAULT_ORIENTATIONS_PATH)

    def _orientations(self, labels_present: frozenset[int]):
        yield quat_to_matrix(np.asarray(self.observed.orientation(labels_present)))


class RobotToHumanRandom(RobotToHuman):
    name = "r2h-random"
    method = "random"

    def _orientations(self, labels_present: frozenset[int]):
        from handoverkit.grasping.orientation import random_orientation

        for _ in range(self.config.random_draws):
            yield quat_to_matrix(np.asarray(random_orientation(self.rng)))


register_pipeline(RobotToHuman, RobotToHumanConfig,
                  "robot-to-human (affordance seed): handle towards the receiver, containers upright (rule-based)")
register_pipeline(RobotToHumanObservation, RobotToHumanObservationConfig,
                  "robot-to-human (affordance seed): observed handover orientation per affordance class (k-NN); "
                  "--set orientations=FILE")
register_pipeline(RobotToHumanRandom, RobotToHumanConfig,
                  "robot-to-human (affordance seed): a random orientation, the seed's baseline")

__all__ = ["METHODS", "ObjectEstimate", "RobotToHuman", "RobotToHumanConfig", "RobotToHumanObservation",
           "RobotToHumanObservationConfig", "RobotToHumanRandom"]
