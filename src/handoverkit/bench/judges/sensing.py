"""The judge's view of the robot's beliefs: how often what the spine senses (the hand holds the
object; the giver has let go) agrees with the simulator's truth, and how late it decides.

Truth: `SimWorld.robot_holds_object()` (two-sided grasp contact with enough force, or the object
carried by the hand alone) and `not SimWorld.giver_holds_object()` (the giver has let go, or its
hand no longer touches the object). Hold agreement is counted over the control periods in which
the spine holds a belief; release is one decision per episode: right or wrong, and how late.
"""
from __future__ import annotations

from handoverkit.control.handover import HandoverSpine, Phase
from handoverkit.sim.world import SimWorld


class SensingJudge:
    hold_first_true_s: float | None
    hold_first_believed_s: float | None
    release_true_s: float | None
    release_believed_s: float | None
    release_wait_s: float | None
    release_decision_correct: bool | None

    def __init__(self, world: SimWorld) -> None:
        self.world = world
        self.hold_periods = self.hold_agree = 0
        self.release_periods = self.release_agree = 0
        self.hold_first_true_s = self.hold_first_believed_s = None
        self.release_true_s = self.release_believed_s = None
        self.release_wait_s = None
        self.release_decision_correct = None

    def update(self, spine: HandoverSpine) -> None:
        w, t = self.world, self.world.time_s
        believed = getattr(spine, "believed_held", None)
        if believed is not None:
            truth = w.robot_holds_object()
            self.hold_periods += 1
            self.hold_agree += int(truth == believed)
            if truth and self.hold_first_true_s is None:
                self.hold_first_true_s = t
            if believed and self.hold_first_believed_s is None:
                self.hold_first_believed_s = t
        if getattr(spine, "phase", None) is Phase.WAIT_RELEASE or (
                self.release_believed_s is None and spine.believed_released):
            truth = not w.giver_holds_object()
            believed = bool(spine.believed_released)
            self.release_wait_s = t if self.release_wait_s is None else self.release_wait_s
            if believed and self.release_believed_s is None:
                self.release_decision_correct = truth
            self.release_periods += 1
            self.release_agree += int(truth == believed)
            if truth and self.release_true_s is None:
                self.release_true_s = t
            if believed and self.release_believed_s is None:
                self.release_believed_s = t

    def summary(self) -> dict:
        def lat(a, b):
            return None if a is None or b is None else round(b - a, 4)

        return {"hold_periods": self.hold_periods, "hold_agree": self.hold_agree,
                "release_periods": self.release_periods, "release_agree": self.release_agree,
                "hold_latency_s": lat(self.hold_first_true_s, self.hold_first_believed_s),
                "release_decision_correct": self.release_decision_correct,
                # From the later of the true release and the start of the wait to the decision.
                "release_latency_s": lat(self.release_true_s, self.release_believed_s)}


__all__ = ["SensingJudge"]
