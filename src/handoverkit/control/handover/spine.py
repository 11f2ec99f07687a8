"""The loop and the safety monitors: `HandoverSpine` steps one `HandoverStrategy` on a `Robot`.

Every control period, before any phase runs:
- force on the person above `safety_fraction` of the limit: the motion clock stops, so every
  set-point holds still (no motion goes on against the person); above `yield_fraction`: the arm
  yields (gives way, gravity-compensated and damped) in that very period and no phase commands
  it until the force is back under `safety_fraction`, when the tool move in progress restarts
  from where the arm was pushed to; above the limit: BACK_OFF;
- hold and release are sensed (control/sensing.py), never read from a simulator.
Then the phase's handler runs (`HANDLERS`: one per phase, from the flow modules); every phase
change goes through `enter` or `step` (state.py), checked against the transition table (phases.py).
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from handoverkit.control.handover import back_off, hand_in, human_to_robot, pick, retry, robot_to_human
from handoverkit.control.handover.config import YIELD_BEFORE_ABORT_S, SpineConfig
from handoverkit.control.handover.motion_clock import Motion
from handoverkit.control.handover.phases import CLOSED_ON, HOLDING, TOWARD_PERSON, Phase
from handoverkit.control.handover.report import PolicyReport
from handoverkit.control.handover.state import SpineState
from handoverkit.control.handover.strategy import GraspPlan, HandoverStrategy, PerceptionSnapshot
from handoverkit.control.motion import MIN_JERK_PEAK_RATIO, CartesianMove
from handoverkit.control.robots.base import HandoverTask, Indicator, Robot
from handoverkit.control.sensing import Debounced, HoldEstimator, ReleaseDetector
from handoverkit.core.effector import SetClosure
from handoverkit.core.errors import ConfigError, HandoverkitError, SensorError
from handoverkit.core.geometry import Pose
from handoverkit.core.outcomes import EpisodeStatus

Handler = Callable[[SpineState, Robot], None]

HANDLERS: dict[Phase, Handler] = {**pick.HANDLERS, **human_to_robot.HANDLERS, **robot_to_human.HANDLERS,
                                  **hand_in.HANDLERS, **retry.HANDLERS, **back_off.HANDLERS}


class HandoverSpine(SpineState):
    """Drives one `HandoverStrategy` on a `Robot`: the Policy the episode runner steps."""

    def __init__(self, strategy: HandoverStrategy, config: SpineConfig | None = None) -> None:
        self.strategy = strategy
        self.config = config or strategy.spine
        self.name = strategy.name
        self.report = PolicyReport()

    @property
    def last_perception(self) -> PerceptionSnapshot | None:
        return self.strategy.last_perception

    # ---- the Policy protocol ------------------------------------------------------------------
    def reset(self, robot: Robot, task: HandoverTask) -> None:
        kind = self.strategy.effector_kind
        if kind is not None and robot.effector.kind is not kind:
            raise ConfigError(f"policy {self.name!r} needs a {kind.value.replace('_', '-')} end-effector; the robot "
                              f"has {robot.effector.name!r}")
        self.robot, self.task = robot, task
        self.report = PolicyReport()
        self.motion = Motion(robot, self.config, self.report)
        self.hold_sensor = HoldEstimator(robot.effector.kind, self.config.hold)
        self.release_sensor = ReleaseDetector(self.config.release, lifted=self.config.lift_m > 0 or self.config.pull_m > 0)
        # what comes after the hold is confirmed: the delivery of the strategy's direction
        self.deliver = robot_to_human.start if self.strategy.robot_to_human else human_to_robot.start
        self.home_pose = robot.tool_pose()
        self.plan: GraspPlan | None = None
        self.object_in_tool = np.zeros(3)
        self.next_frame_s = 0.0
        self.perceive_since_s = robot.time_s
        self.tare_samples: list[NDArray[np.float64]] = []
        self.back_off_to: Pose | None = None
        self.believed_held: bool | None = None  # what the robot believes, for the judge to compare
        self.believed_released: bool | None = None
        self.pull = Debounced(self.config.take_confirm_s)  # robot-to-human: the receiver's pull
        self._sensor_failing_since: float | None = None
        self.tries = 0  # failed tries so far (max_attempts)
        self._yielding = False
        self._yield_phase: Phase | None = None  # the phase `_yielded_s` was counted in
        self._yielded_s = 0.0  # time given way to a person in this phase, in all
        self.yields = 0  # times the arm yielded to a person (yield_fraction)
        self.phase = Phase.PERCEIVE
        self.report.enter(robot.time_s, Phase.PERCEIVE.value)
        robot.show(Indicator.READY)
        try:
            self.strategy.start(robot, task)
        except HandoverkitError as exc:
            self.fail(EpisodeStatus.PERCEPTION_FAILURE, str(exc))

    def act(self, robot: Robot) -> None:
        m, cfg = self.motion, self.config
        force = robot.contact_force_n()
        limit = self.task.contact_force_limit_n
        if force > limit and self.phase not in (Phase.BACK_OFF, Phase.ENDED):
            back_off.start(self, robot, force, limit)
        if force <= cfg.safety_fraction * limit:
            m.clock_s += robot.control_period_s * self._near_person_rate(robot)
        if self.phase is Phase.ENDED:
            return  # the robot keeps the stop it was given when the run ended
        self._sense(robot)
        if self._yield_to_person(robot, force, limit):  # BACK_OFF too: never stiff against a person
            return
        try:
            HANDLERS[self.phase](self, robot)
            self._sensor_failing_since = None
        except SensorError as exc:
            self._sensor_failed(robot, exc)

    def stop(self, robot: Robot) -> None:
        """A stop from outside (the judge's safety stop): hold still, nothing more."""
        robot.stop()
        self.report.finished = True
        self.phase = Phase.ENDED

    def close(self) -> None:
        self.strategy.shutdown()

    # ---- the monitors ---------------------------------------------------------------------------
    def _sense(self, robot: Robot) -> None:
        """Hold and release beliefs, from the hand's state and the wrist force only."""
        if self.phase in HOLDING:
            self.believed_held = self.hold_sensor.update(robot.effector_state(), robot.time_s)
        if self.phase is Phase.WAIT_RELEASE:
            self.believed_released = self.release_sensor.update(robot.wrist_wrench().force_n, robot.time_s)

    def _near_person_rate(self, robot: Robot) -> float:
        """How fast the motion clock runs: 1, or slower so that a reach or hand-in move within
        `near_person_m` of the perceived object peaks at `near_person_speed_mps`."""
        cfg, move, plan = self.config, self.motion.move, self.plan
        if (self.phase not in (Phase.REACH, Phase.HAND_IN) or plan is None or cfg.near_person_m <= 0
                or self.strategy.robot_to_human  # its reach goes to the object on the table, not to a person
                or not isinstance(move, CartesianMove) or move.duration_s <= 0):
            return 1.0
        gap = float(np.linalg.norm(np.subtract(robot.tool_pose().position_m, plan.object_center_m)))
        if gap > cfg.near_person_m:
            return 1.0
        length = float(np.linalg.norm(np.subtract(move.goal.position_m, move.start.position_m)))
        peak = MIN_JERK_PEAK_RATIO * length / move.duration_s
        return min(1.0, cfg.near_person_speed_mps / peak) if peak > 0 else 1.0

    def _yield_to_person(self, robot: Robot, force: float, limit: float) -> bool:
        """Power and force limiting: above `yield_fraction` of the limit the arm gives way at once
        and no phase commands it; the yield lasts until the force is under `safety_fraction`.
        A person still pressed above `yield_fraction` once the arm has given way for
        `YIELD_BEFORE_ABORT_S` in a phase, in one yield or several, ends the try: on the way to the
        person's hand the arm is held against them; with the hand closed, the hand holds them, and
        it opens. True while yielding (this period's phase step is skipped)."""
        cfg = self.config
        high = max(cfg.yield_fraction, cfg.safety_fraction) * limit
        if force > high or (self._yielding and force > cfg.safety_fraction * limit):
            if not self._yielding:
                self._yielding = True
                self.yields += 1
                self.event(f"yield: contact force on the person {force:.0f} N")
            if self._yield_phase is not self.phase:
                self._yield_phase, self._yielded_s = self.phase, 0.0
            self._yielded_s += robot.control_period_s
            if force > high and self._yielded_s > YIELD_BEFORE_ABORT_S and self.phase in TOWARD_PERSON | CLOSED_ON:
                if self.phase in CLOSED_ON:
                    robot.command_effector(SetClosure(closure=0.0))
                    what = f"the closed hand pressed the person in the {self.phase.value}"
                    reason = f"{what}: {force:.0f} N held after the arm gave way; the hand opened"
                else:
                    reason = f"the {self.phase.value} was blocked by the person: {force:.0f} N held after the arm gave way"
                # The try ends here, the arm stopped (with tries left: open, back out, home, perceive again).
                retry.retry_or_fail(self, robot, EpisodeStatus.GRASP_FAILURE, reason)
                self._yielding = False
                return True
            robot.yield_to_contact()
            return True
        if self._yielding:
            self._yielding = False
            self.motion.rebase()
        return False

    def _sensor_failed(self, robot: Robot, exc: SensorError) -> None:
        """A camera read failed (a dropped frame, a cable): the period's decision is skipped and the
        last command holds. While perceiving, the perception timeout decides; in any other phase a
        sensor that keeps failing for `sensor_timeout_s` ends the run, the robot stopped."""
        t = robot.time_s
        if self._sensor_failing_since is None:
            self._sensor_failing_since = t
            self.event(f"sensor error: {exc}")
        if self.phase is not Phase.PERCEIVE and t - self._sensor_failing_since > self.config.sensor_timeout_s:
            self.fail(EpisodeStatus.PERCEPTION_FAILURE, f"a sensor failed for {self.config.sensor_timeout_s:.1f} s: {exc}")
