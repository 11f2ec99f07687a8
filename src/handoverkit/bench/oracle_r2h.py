"""The robot-to-human oracle: the `r2h-rule` pipeline with perception replaced by the truth.

It reads the object's pose from the simulator and its labelled model cloud from the shipped
models (one per registered object), so its results bound what better perception could give the
pipelines; the grasp, the receiver from the laser and the presentation are the pipeline's own.
Not a pipeline: it reads ground truth.
"""
from __future__ import annotations

import numpy as np

from handoverkit.bench.oracle_robot import GroundTruthBaseline, truth_of
from handoverkit.control.robots.base import HandoverTask, Robot
from handoverkit.core.errors import ConfigError
from handoverkit.core.geometry import Pose
from handoverkit.pipelines.robot_to_human.perception import ObjectEstimate
from handoverkit.pipelines.robot_to_human.strategy import RobotToHuman
from handoverkit.sim.world import SimWorld


class OracleRobotToHuman(GroundTruthBaseline, RobotToHuman):
    name = "oracle-r2h"
    world: SimWorld | None = None  # the simulator's truth, from the OracleRobot at the start

    def start(self, robot: Robot, task: HandoverTask) -> None:
        from handoverkit.perception.affordance_models import load_affordance_models

        self.world = truth_of(robot)
        if not robot.has_laser():
            raise ConfigError("the robot-to-human oracle needs the scene's laser scanner")
        self.sources = load_affordance_models()
        self.rng = np.random.default_rng(17)
        self.estimate = None
        self.grasp = None
        self.T_tool_object = None
        self.towards_receiver = None
        self.trace = []
        self.last_failure = "no frame yet"

    def locate(self, robot: Robot) -> ObjectEstimate:
        w = self.world
        assert w is not None  # checked in start()
        name = w.scene.config.object
        if name not in self.sources:
            raise ConfigError(f"no labelled model of {name!r} in the shipped models; accepted: {sorted(self.sources)}")
        model = self.sources[name]
        T = Pose(position_m=tuple(w.data.xpos[w.object_body]), quat_wxyz=tuple(w.data.xquat[w.object_body]))
        pts = model.points_m @ T.rotation.T + np.asarray(T.position_m)
        return ObjectEstimate(points_m=pts, labels=model.labels, labels_present=model.label_set, T_world_object=T,
                              source=name)

    def look_in_hand(self, robot: Robot, predicted: Pose) -> Pose | None:
        """The true pose in the hand once lifted (the pipelines keep the pose of their look before the grasp)."""
        return self.locate(robot).T_world_object


__all__ = ["OracleRobotToHuman"]
