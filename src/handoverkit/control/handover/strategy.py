"""What a pipeline supplies to the spine (`HandoverStrategy`), what it plans (`GraspPlan`) and
what it shows of its perception (`PerceptionSnapshot`)."""
from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from handoverkit.control.handover.config import SpineConfig
from handoverkit.control.handover.motion_clock import Motion
from handoverkit.control.robots.base import HandoverTask, Robot
from handoverkit.core.camera import RGBDFrame
from handoverkit.core.effector import EffectorCommand, EffectorKind
from handoverkit.core.errors import PlanningError
from handoverkit.core.geometry import Pose

if TYPE_CHECKING:
    from handoverkit.perception.chain import ChainResult


@dataclass(frozen=True, kw_only=True)
class GraspPlan:
    """What a pipeline decided, in the world frame."""

    pregrasp: Pose  # where the reach ends and the approach starts
    preshape: EffectorCommand  # the hand's shape during the reach
    object_center_m: tuple[float, float, float]  # the object's estimated centre, to carry it to the goal
    lift_direction: tuple[float, float, float] = (0.0, 0.0, 1.0)  # unit: the LIFT phase's direction


@dataclass(frozen=True)
class PerceptionSnapshot:
    """What a strategy planned from, for reports and recordings (never read by control)."""

    frames: tuple[RGBDFrame, ...]  # the camera frames the plan came from, the main one first
    chain: ChainResult | None = None  # the soft pipelines' `ChainResult` on frames[0]: hand, box, masks (drawn as an overlay)
    detail: Any = None  # the pipeline's own result (the dexterous observation, the chosen grasp)

    @property
    def frame(self) -> RGBDFrame:
        return self.frames[0]


class HandoverStrategy(ABC):
    """What a pipeline supplies to the spine. Subclasses set `name`, `effector_kind`, `spine`."""

    name: str = "strategy"
    effector_kind: EffectorKind | None = None
    spine: SpineConfig = SpineConfig()
    approach_label = "approach"  # the seed's name for its approach, for the event log
    last_perception: PerceptionSnapshot | None = None  # what the plan came from, for reports
    last_failure: str = "no frame yet"  # why the last observation gave nothing to plan from
    robot_to_human = False  # True: the robot picks the object and presents it (`presentation_pose`)
    # What the strategy decided, one JSON-able entry per decision (e.g. each box it saw): written
    # into recordings and compared on replay. Reset it in `start`.
    trace: list[Any]


    def start(self, robot: Robot, task: HandoverTask) -> None:  # noqa: B027  (optional hook)
        """Called once per episode before the first period (build detectors here)."""

    @abstractmethod
    def observe(self, robot: Robot, motion: Motion) -> bool:
        """Take one observation; True once the pipeline is ready to plan. Called every
        `spine.perception_period_s` while the arm waits at home; a strategy that moves its camera
        asks for the move with `motion.tour(...)` and is called again once the arm has settled."""

    @abstractmethod
    def plan(self, robot: Robot) -> GraspPlan:
        """Plan from what was observed; raise PlanningError (or UnreachableError) with the reason."""

    @abstractmethod
    def begin_approach(self, robot: Robot, motion: Motion) -> None: ...

    @abstractmethod
    def approach(self, robot: Robot, motion: Motion) -> bool:
        """One period of the approach; True once the hand is where it closes."""

    @abstractmethod
    def close_hand(self, robot: Robot, motion: Motion) -> bool:
        """One period of the closure; True once it is complete."""

    def object_in_tool_m(self, robot: Robot, estimate_m: NDArray[np.float64]) -> NDArray[np.float64]:
        """Where the held object's centre is in the tool frame when carrying starts; by default
        the estimate made at the closure, from the plan's object centre."""
        return estimate_m

    def presentation_pose(self, robot: Robot, object_in_tool_m: NDArray[np.float64]) -> Pose:
        """Robot-to-human: the tool pose that presents the held object to the receiver. Raise
        PerceptionError (no receiver found) or PlanningError (no reachable pose) with the reason."""
        raise PlanningError(f"{self.name} is a human-to-robot strategy: it has no presentation pose")

    def back_out_direction(self, robot: Robot) -> NDArray[np.float64]:
        """Robot-to-human: where the open hand moves after letting go (unit vector, world); by
        default out of the grasp, along the tool axis reversed."""
        return -robot.tool_pose().rotation[:, 2]

    def shutdown(self) -> None:  # noqa: B027  (optional hook)
        """Free detectors and models; called once at the end of an episode."""
