"""What the spine knows during an episode, and the only ways a flow changes its phase.

`SpineState` is the part of `HandoverSpine` the flow modules see: they read and set its fields
and move between phases with `enter` (a logged phase) or `step` (a step within the logged
phase), both checked against the transition table.
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from handoverkit.control.handover.config import SpineConfig
from handoverkit.control.handover.motion_clock import Motion
from handoverkit.control.handover.phases import INDICATOR, Phase, allowed
from handoverkit.control.handover.report import PolicyReport
from handoverkit.control.handover.strategy import GraspPlan, HandoverStrategy
from handoverkit.control.robots.base import HandoverTask, Indicator, Robot
from handoverkit.control.sensing import Debounced, HoldEstimator, ReleaseDetector
from handoverkit.core.errors import SpineError
from handoverkit.core.geometry import Pose
from handoverkit.core.outcomes import EpisodeStatus


class SpineState:
    """The episode's state; set up by `HandoverSpine.reset`."""

    strategy: HandoverStrategy
    config: SpineConfig
    report: PolicyReport
    robot: Robot
    task: HandoverTask
    motion: Motion
    hold_sensor: HoldEstimator
    release_sensor: ReleaseDetector
    deliver: Callable[[SpineState, Robot], None]  # after the hold is confirmed: the direction's delivery
    phase: Phase
    home_pose: Pose
    plan: GraspPlan | None
    object_in_tool: NDArray[np.float64]  # the held object's estimated centre, tool frame
    next_frame_s: float  # PERCEIVE: when the next observation is due
    perceive_since_s: float  # PERCEIVE: when this try's perception began (its timeout)
    tare_samples: list[NDArray[np.float64]]  # raw wrist forces averaged into the tare
    back_off_to: Pose | None
    believed_held: bool | None  # what the robot believes, for the judge to compare
    believed_released: bool | None
    pull: Debounced  # robot-to-human: the receiver's pull
    tries: int  # failed tries so far (max_attempts)

    def enter(self, phase: Phase, label: str | None = None) -> None:
        """A new phase, written in the event log (as `label`, by default the phase's name)."""
        self.step(phase)
        self.report.enter(self.robot.time_s, label or phase.value)
        self.robot.show(INDICATOR.get(phase, Indicator.MOVING))

    def step(self, phase: Phase) -> None:
        """A new phase that continues the one logged before it (a step of a retry): its own clock
        and move, no event."""
        if not allowed(self.phase, phase):
            raise SpineError(f"the spine has no transition {self.phase.value} -> {phase.value}")
        self.phase = phase
        self.motion.phase_t0_s = self.motion.clock_s
        self.motion.move = None

    def fail(self, status: EpisodeStatus, reason: str) -> None:
        self.report.fail(status, reason)
        self.phase = Phase.ENDED
        self.robot.stop()
        self.robot.show(Indicator.STOPPED)

    def event(self, text: str) -> None:
        self.motion.note(text)
