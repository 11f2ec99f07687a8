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

from dataclasses import replace
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

from handoverkit.control.handover import GraspPlan, HandoverStrategy, Motion, PerceptionSnapshot
from handoverkit.control.motion import CartesianMove, line_followable
from handoverkit.control.reach import ik_seeds, reach
from handoverkit.control.robots.base import HandoverTask, Robot
from handoverkit.core.effector import EffectorKind, SetClosure
from handoverkit.core.errors import PerceptionError, PlanningError
from handoverkit.core.geometry import Pose, quat_to_matrix
from handoverkit.grasping.utility_grasp import UtilityGrasp, UtilityGraspConfig, plan_utility_grasp
from handoverkit.pipelines.robot_to_human.config import RobotToHumanConfig, RobotToHumanObservationConfig
from handoverkit.pipelines.robot_to_human.grasp import above, pick_poses, presentation_candidates, rule_orientations
from handoverkit.pipelines.robot_to_human.perception import ObjectEstimate, R2HSeen, TableLook, locate_object


class RobotToHuman(HandoverStrategy):
    """The pick, the receiver and the presentation; subclasses choose the orientation method."""

    name = "r2h-rule"
    method = "rule"
    effector_kind = EffectorKind.PARALLEL_JAW
    robot_to_human = True
    approach_label = "descend"
    # the last look's frame, affordance map, crop and fitted model (None: a locate that did not look,
    # such as the oracle's from the truth, which sets up in its own `start`)
    _look: TableLook | None = None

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
        from handoverkit.perception.affordance_geometry import PartGeometryConfig
        from handoverkit.perception.affordance_segmenter import UNET_WEIGHTS

        choice = self.config.segmenter
        self.segmenter = AffordanceSegmenter(None if not choice else UNET_WEIGHTS if choice == "unet" else choice,
                                             geometry=PartGeometryConfig() if self.config.part_shapes else None)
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
        """The object from one frame of the table camera (perception.py locate_object)."""
        frame = robot.camera(self.config.camera).read()
        estimate, self._look, notes = locate_object(frame, base_m=np.asarray(robot.base_pose().position_m),
                                                    table_z=self._table_z(robot), segmenter=self.segmenter,
                                                    sources=self.sources, method=self.method, config=self.config)
        self.trace.extend(notes)
        return estimate

    def _table_z(self, robot: Robot) -> float:
        """The table top's world height: the robot stands on it, `table_offset_m` above or below."""
        return float(robot.base_pose().position_m[2]) + self.config.table_offset_m

    def observe(self, robot: Robot, motion: Motion) -> bool:
        try:
            self.estimate = self.locate(robot)
        except PerceptionError as exc:
            self.last_failure = str(exc)
            return False
        e = self.estimate
        look, self._look = self._look, None
        if look is not None:  # a locate of this class (the oracle's answers from the truth, unseen)
            self.last_perception = PerceptionSnapshot(frames=(look.frame,), detail=R2HSeen(
                estimate=e, affordance_px=look.affordance_px, crop_px=look.crop_px, model_points_m=look.model_points_m,
                model_labels=look.model_labels))
        self.trace.append({"t_s": round(robot.time_s, 3), "labels": sorted(e.labels_present), "source": e.source,
                           "T_world_object": [round(float(x), 4) for x in (*e.T_world_object.position_m, *e.T_world_object.quat_wxyz)]})
        return True

    # ---- the pick ----------------------------------------------------------------------------------
    def plan(self, robot: Robot) -> GraspPlan:
        e = cast(ObjectEstimate, self.estimate)  # observed before planning
        aperture = robot.effector.max_aperture_m or 0.08
        grasp = plan_utility_grasp(e.points_m, e.labels, table_z_m=self._table_z(robot),
                                   config=UtilityGraspConfig(aperture_m=aperture))
        for pose in pick_poses(grasp.grasp):  # the jaws are symmetric: the wrist may turn half a turn
            if self._reachable(robot, above(pose, self.config.pregrasp_m)) and self._reachable(robot, pose):
                self.grasp = UtilityGrasp(grasp=pose, width_m=grasp.width_m, part=grasp.part)
                break
        else:
            raise PlanningError(f"the grasp on the object's {grasp.part} part is out of the arm's reach")
        centre = e.points_m.mean(axis=0)
        return GraspPlan(pregrasp=above(self.grasp.grasp, self.config.pregrasp_m), preshape=SetClosure(closure=0.0),
                         object_center_m=cast(Any, tuple(float(c) for c in centre)))

    def _reachable(self, robot: Robot, pose: Pose) -> bool:
        return reach(robot, (pose,), ik_seeds(robot, self.config.ik_seeds)).reached

    def begin_approach(self, robot: Robot, motion: Motion) -> None:
        g = cast(UtilityGrasp, self.grasp).grasp
        motion.start(g, self.config.approach_speed_mps, start=above(g, self.config.pregrasp_m))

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
        e = cast(ObjectEstimate, self.estimate)
        orientations = list(self._orientations(e.labels_present))
        poses = presentation_candidates(location, R_world_giver, orientations, T_object_tool, centre_tool)
        tool, q_now = robot.tool_pose(), seeds[0]
        # Best: reached along a straight tool line (the object carried steadily); else any pose the
        # arm reaches, in joint space (the spine decides how to move).
        chosen = next((p for p in poses if reach(robot, (p[0],), (q_now,)) and line_followable(robot, tool, p[0], q_now)),
                      None) or next((p for p in poses if reach(robot, (p[0],), seeds)), None)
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
        """Object orientations in the giver's frame, in the order to try them (grasp.py rule_orientations)."""
        return rule_orientations(labels_present)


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


__all__ = ["RobotToHuman", "RobotToHumanObservation", "RobotToHumanRandom"]
