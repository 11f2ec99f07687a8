"""Another try: a failed try ends the run once `max_attempts` tries are spent; before that the
robot opens (RETRY), backs out of the grasp (RETRY_BACK_OUT), goes home (RETRY_HOME) and
perceives again. The three steps are logged as one `retry` event."""
from __future__ import annotations

from typing import cast

import numpy as np

from handoverkit.control.handover.phases import Phase
from handoverkit.control.handover.state import SpineState
from handoverkit.control.handover.strategy import GraspPlan
from handoverkit.control.robots.base import Robot
from handoverkit.core.geometry import Pose
from handoverkit.core.outcomes import EpisodeStatus


def retry_or_fail(spine: SpineState, robot: Robot, status: EpisodeStatus, reason: str) -> None:
    spine.tries += 1
    if spine.tries >= spine.config.max_attempts:
        spine.fail(status, reason if spine.tries == 1 else f"{reason} (try {spine.tries} of {spine.config.max_attempts})")
        return
    spine.event(f"try {spine.tries} failed: {reason}")
    if spine.phase is Phase.PERCEIVE:  # nothing was moved: look again
        perceive_again(spine, robot)
        return
    spine.enter(Phase.RETRY)
    spine.believed_held = None
    spine.hold_sensor.reset()  # the next grasp is sensed from scratch, not passed by this try's belief
    robot.command_effector(cast(GraspPlan, spine.plan).preshape)  # a plan led to the grasp


def on_open(spine: SpineState, robot: Robot) -> None:
    back_out_once_open(spine, robot, Phase.RETRY_BACK_OUT, logged=False)


def back_out_once_open(spine: SpineState, robot: Robot, phase: Phase, *, logged: bool) -> None:
    """Hold still while the hand opens (`open_wait_s`), then back out of the grasp in `phase`."""
    spine.motion.hold()
    if spine.motion.elapsed_s >= spine.config.open_wait_s:
        if logged:
            spine.enter(phase)
        else:
            spine.step(phase)
        start_back_out(spine, robot)


def on_back_out(spine: SpineState, robot: Robot) -> None:
    if spine.motion.follow():
        spine.step(Phase.RETRY_HOME)
        spine.motion.start(spine.home_pose, spine.config.transit_speed_mps)


def on_home(spine: SpineState, robot: Robot) -> None:
    if spine.motion.follow():
        perceive_again(spine, robot)


def perceive_again(spine: SpineState, robot: Robot) -> None:
    spine.plan = None
    spine.perceive_since_s = robot.time_s
    spine.next_frame_s = robot.time_s
    spine.enter(Phase.PERCEIVE)


def start_back_out(spine: SpineState, robot: Robot) -> None:
    """Out of the grasp along the strategy's direction (by default the tool axis reversed)."""
    tcp = robot.tool_pose()
    away = np.asarray(spine.strategy.back_out_direction(robot), dtype=float)
    p = np.asarray(tcp.position_m) + away / np.linalg.norm(away) * spine.config.back_out_m
    spine.motion.start(Pose(position_m=tuple(p), quat_wxyz=tcp.quat_wxyz), spine.config.back_out_speed_mps)


HANDLERS = {Phase.RETRY: on_open, Phase.RETRY_BACK_OUT: on_back_out, Phase.RETRY_HOME: on_home}
