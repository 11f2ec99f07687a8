"""The robot-to-human handover oriented by object affordances (seed 000): `r2h-rule`,
`r2h-observation` and `r2h-random`.

    config.py      RobotToHumanConfig, RobotToHumanObservationConfig (the spine's phases nested), default_config(name)
    perception.py  the object on the table, its affordances and pose; what is kept for reports
    grasp.py       the pick's poses, the orientations per method, the presentation's poses (pure)
    strategy.py    RobotToHuman, RobotToHumanObservation, RobotToHumanRandom: the spine's strategy interface
"""
from __future__ import annotations

from handoverkit.pipelines.registry import register_pipeline
from handoverkit.pipelines.robot_to_human.config import (
    METHODS,
    R2H_SPINE,
    RobotToHumanConfig,
    RobotToHumanObservationConfig,
    default_config,
)
from handoverkit.pipelines.robot_to_human.perception import ObjectEstimate, R2HSeen
from handoverkit.pipelines.robot_to_human.strategy import RobotToHuman, RobotToHumanObservation, RobotToHumanRandom

register_pipeline(RobotToHuman, RobotToHumanConfig,
                  "robot-to-human (affordance seed): handle towards the receiver, containers upright (rule-based)")
register_pipeline(RobotToHumanObservation, RobotToHumanObservationConfig,
                  "robot-to-human (affordance seed): observed handover orientation per affordance class (k-NN); "
                  "--set orientations=FILE")
register_pipeline(RobotToHumanRandom, RobotToHumanConfig,
                  "robot-to-human (affordance seed): a random orientation, the seed's baseline")

__all__ = ["METHODS", "R2H_SPINE", "ObjectEstimate", "R2HSeen", "RobotToHuman", "RobotToHumanConfig", "RobotToHumanObservation",
           "RobotToHumanObservationConfig", "RobotToHumanRandom", "default_config"]
