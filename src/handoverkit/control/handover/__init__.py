"""The handover spine: one state machine, with its safety monitors, that drives every pipeline.

A pipeline (a `HandoverStrategy`) supplies what is specific to its seed: perception until it is
sure enough to plan, the grasp plan, the approach and the closure. The spine does the rest, the
same for every pipeline and on any `Robot`:

    PERCEIVE -> REACH -> SETTLE -> APPROACH -> CLOSE -> [LIFT] -> CONFIRM_HOLD -> WAIT_RELEASE
        -> [LET_GO] -> RETREAT -> [HOLD_HOME] -> CARRY -> DELIVER
    robot-to-human (a strategy with `robot_to_human = True`): the same pick, then
        ... -> CONFIRM_HOLD -> PRESENT -> WAIT_TAKE -> OPEN -> BACK_OUT -> GO_HOME
        PRESENT asks the strategy where to present the object (it finds the receiver and chooses
        the orientation), WAIT_TAKE waits for the receiver's pull on the wrist (never a timer),
        OPEN lets go.
    HAND_IN: the grasp is out of reach; wait at the closest reachable pose for the person to put
             the object into the hand, then CLOSE.
    RETRY: a failed try with tries left: open, back out, go home, PERCEIVE again.
    BACK_OFF: the force on the person passed the limit: stop in that very period, yield while it
             lasts, then move back along the approach; the episode ends in human contact.

The parts: phases.py (the phases and the transition table), spine.py (the loop and the safety
monitors), one module per flow (pick.py, human_to_robot.py, robot_to_human.py, hand_in.py,
retry.py, back_off.py), strategy.py (what a pipeline supplies), config.py, motion_clock.py.
Motions run on the motion clock: minimum-jerk tool moves tracked through `Robot.track_tool`.
"""
from __future__ import annotations

from handoverkit.control.handover.config import SpineConfig
from handoverkit.control.handover.motion_clock import Motion
from handoverkit.control.handover.phases import Phase
from handoverkit.control.handover.report import PolicyReport
from handoverkit.control.handover.spine import HandoverSpine
from handoverkit.control.handover.strategy import GraspPlan, HandoverStrategy, PerceptionSnapshot

__all__ = ["GraspPlan", "HandoverSpine", "HandoverStrategy", "Motion", "PerceptionSnapshot", "Phase", "PolicyReport",
           "SpineConfig"]
