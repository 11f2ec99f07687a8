"""Hand-in: the grasp is out of the arm's reach; the hand waits at the closest reachable pose for
the person to put the object into it, then closes (CLOSE, the strategy's closure from its start)."""
from __future__ import annotations

from typing import cast

import numpy as np

from handoverkit.control.handover.phases import Phase
from handoverkit.control.handover.state import SpineState
from handoverkit.control.handover.strategy import GraspPlan
from handoverkit.control.motion import CartesianMove
from handoverkit.control.robots.base import Robot
from handoverkit.core.effector import EffectorCommand
from handoverkit.core.geometry import Pose
from handoverkit.core.outcomes import EpisodeStatus
from handoverkit.core.unreachable import UnreachableError


def start(spine: SpineState, robot: Robot, exc: UnreachableError) -> None:
    """From the planner's `UnreachableError` with the closest reachable pose and the preshape."""
    spine.enter(Phase.HAND_IN)
    spine.tare_samples = []  # tared again at the waiting pose, not with an earlier try's samples
    preshape = cast(EffectorCommand, exc.preshape)  # given with `closest`
    robot.command_effector(preshape)
    # Toward the person's hand all the way: at most the near-person speed (peaks).
    cfg = spine.config
    speed = min(cfg.transit_speed_mps, cfg.near_person_speed_mps, cfg.hand_in_speed_mps)
    closest = cast(Pose, exc.closest)  # the caller checked
    spine.motion.start(closest, speed)
    spine.plan = GraspPlan(pregrasp=closest, preshape=preshape, object_center_m=closest.position_m)


def on_hand_in(spine: SpineState, robot: Robot) -> None:
    cfg = spine.config
    arrived = spine.motion.follow()
    if arrived and not spine.tare_samples:
        # Tared once still at the waiting pose, so that only a push by the person counts.
        spine.tare_samples = [robot.raw_wrist_force_n()]
        robot.set_wrist_tare(spine.tare_samples[0])
    pushed = bool(spine.tare_samples) and float(np.linalg.norm(robot.wrist_wrench().force_n)) > cfg.hand_in_trigger_n
    if pushed:
        spine.event("the person put the object into the hand")
        spine.enter(Phase.CLOSE)
        spine.strategy.begin_approach(robot, spine.motion)
    elif spine.motion.elapsed_s > cfg.hand_in_timeout_s + cast(CartesianMove, spine.motion.move).duration_s:
        spine.fail(EpisodeStatus.PLANNING_FAILURE, f"the grasp is out of reach and nothing was handed in within "
                                                   f"{cfg.hand_in_timeout_s:.0f} s")


HANDLERS = {Phase.HAND_IN: on_hand_in}
