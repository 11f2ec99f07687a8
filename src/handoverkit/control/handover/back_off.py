"""BACK_OFF: the force on the person passed the limit. The arm stops and gives way in that very
period, yields while the force lasts (the spine's yield monitor, as in every phase), then moves
back along the tool axis; the episode ends in human contact."""
from __future__ import annotations

from typing import cast

import numpy as np

from handoverkit.control.handover.phases import Phase
from handoverkit.control.handover.state import SpineState
from handoverkit.control.robots.base import Robot
from handoverkit.core.geometry import Pose
from handoverkit.core.outcomes import EpisodeStatus


def start(spine: SpineState, robot: Robot, force: float, limit: float) -> None:
    robot.stop()
    robot.yield_to_contact()  # the arm gives way to the push at once
    tcp = robot.tool_pose()
    p = np.asarray(tcp.position_m) - tcp.rotation[:, 2] * spine.config.back_off_m
    spine.back_off_to = Pose(position_m=tuple(p), quat_wxyz=tcp.quat_wxyz)
    spine.report.fail(EpisodeStatus.HUMAN_CONTACT, f"contact force on the human {force:.0f} N > {limit:.0f} N")
    spine.enter(Phase.BACK_OFF)


def on_back_off(spine: SpineState, robot: Robot) -> None:
    if spine.motion.move is None:
        spine.motion.start(cast(Pose, spine.back_off_to), spine.config.back_off_speed_mps)  # set with BACK_OFF
    if spine.motion.follow():
        spine.event("backed off after excessive contact force on the human")
        spine.phase = Phase.ENDED
        robot.stop()


HANDLERS = {Phase.BACK_OFF: on_back_off}
