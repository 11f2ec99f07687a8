"""The handover spine: one state machine, with its safety monitors, that drives every pipeline.

A pipeline (a `HandoverStrategy`) supplies what is specific to its seed: perception until it is
sure enough to plan, the grasp plan, the approach and the closure. The spine does the rest, the
same for every pipeline and on any `Robot`:

    PERCEIVE -> REACH -> SETTLE -> APPROACH -> CLOSE -> [LIFT] -> CONFIRM_HOLD -> WAIT_RELEASE
        -> [LET_GO] -> RETREAT -> [HOLD_HOME] -> CARRY -> DELIVER
    robot-to-human (a strategy with `robot_to_human = True`): the same pick, then
        ... -> CONFIRM_HOLD -> PRESENT -> WAIT_TAKE -> OPEN -> RETREAT (back out, home) -> HOLD_HOME
        PRESENT asks the strategy where to present the object (it finds the receiver and chooses
        the orientation), WAIT_TAKE waits for the receiver's pull on the wrist (never a timer),
        OPEN lets go.
    HAND_IN: the grasp is out of reach; wait at the closest reachable pose for the person to put
             the object into the hand, then CLOSE.
    BACK_OFF: the force on the person passed the limit: stop in that very period, yield while it
             lasts, then move back along the approach; the episode ends in human contact.

Monitors, checked first in every control period:
- force on the person above `safety_fraction` of the limit: the motion clock stops, so every
  set-point holds still (no motion goes on against the person); above `yield_fraction`: the arm
  yields (gives way, gravity-compensated and damped) in that very period and no phase commands
  it until the force is back under `safety_fraction`, when the tool move in progress restarts
  from where the arm was pushed to; above the limit: BACK_OFF;
- hold and release are sensed (control/sensing.py), never read from a simulator;
- every phase has a time limit that ends the episode in a defined status with a reason.

Motions run on the motion clock: minimum-jerk tool moves tracked through `Robot.track_tool`.
"""
from __future__ import annotations

import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from enum import Enum
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

from handoverkit.control.motion import MIN_JERK_PEAK_RATIO, CartesianMove, JointMove, duration_for, line_followable
from handoverkit.control.robots.base import HandoverTask, Indicator, Robot
from handoverkit.control.sensing import (
    Debounced,
    HoldEstimator,
    HoldSensingConfig,
    ReleaseDetector,
    ReleaseSensingConfig,
)
from handoverkit.core.effector import EffectorCommand, EffectorKind, SetClosure
from handoverkit.core.errors import (
    ConfigError,
    HandoverkitError,
    PerceptionError,
    PlanningError,
    SensorError,
)
from handoverkit.core.geometry import Pose, axis_angle_to_quat, matrix_to_quat, quat_to_matrix
from handoverkit.core.outcomes import EpisodeStatus
from handoverkit.core.unreachable import UnreachableError

YIELD_BEFORE_ABORT_S = 0.1  # yielding this long, the force still above yield_fraction, before the grasp: the try ends


class Phase(str, Enum):
    PERCEIVE = "perceive"
    REACH = "reach"
    SETTLE = "settle"
    APPROACH = "approach"
    CLOSE = "close"
    LIFT = "lift"
    CONFIRM_HOLD = "confirm_hold"
    WAIT_RELEASE = "wait_release"
    LET_GO = "let_go"
    RETREAT = "retreat"
    HOLD_HOME = "hold_home"
    CARRY = "carry"
    DELIVER = "deliver"
    PRESENT = "present"
    WAIT_TAKE = "wait_take"
    OPEN = "open"
    HAND_IN = "hand_in"
    BACK_OFF = "back_off"
    RETRY = "retry"
    ENDED = "ended"


INDICATOR = {Phase.PERCEIVE: Indicator.READY, Phase.WAIT_RELEASE: Indicator.WAITING_FOR_HUMAN,
             Phase.WAIT_TAKE: Indicator.WAITING_FOR_HUMAN,
             Phase.HAND_IN: Indicator.WAITING_FOR_HUMAN, Phase.BACK_OFF: Indicator.STOPPED,
             Phase.ENDED: Indicator.STOPPED}


@dataclass(frozen=True, kw_only=True)
class SpineConfig:
    """The shared phases' parameters; each pipeline sets its seed's values."""

    perception_period_s: float = 0.05  # time between frames
    perception_timeout_s: float = 6.0  # no plan by then: perception failure
    transit_speed_mps: float = 0.45
    angular_speed_rps: float = 2.5
    settle_s: float = 0.25  # still at the pre-grasp pose before the approach; the wrist is tared here
    lift_m: float = 0.0  # after closing, move this far along the plan's lift direction (0: none)
    lift_speed_mps: float = 0.10
    confirm_timeout_s: float = 0.1  # the hold must be sensed within this after the closure (and lift)
    release_timeout_s: float = 3.0
    let_go_wait_s: float = 0.0  # after the release, wait this long (the giver's fingers open)
    retreat: str = "home"  # "home": back to the start position, palm kept; "back_out": along the approach
    back_out_m: float = 0.08
    back_out_speed_mps: float = 0.12
    carry_speed_mps: float = 0.2
    home_hold_s: float = 0.0  # hold at the retreat pose this long before carrying
    safety_fraction: float = 0.5  # motions pause above this fraction of the force limit
    # Above this fraction the arm yields (gravity-compensated and damped: it gives way to the
    # person within the period) and the phase's commands are skipped, until the force is back
    # under `safety_fraction`; the tool move in progress then restarts from where the arm is.
    yield_fraction: float = 0.6
    # ISO/TS 15066 power and force limiting: a tool move of the reach or the hand-in wait that
    # comes within `near_person_m` of the perceived object (in the giver's hand; human-to-robot
    # strategies only) runs at most at `near_person_speed_mps` (its peak speed; the motion clock
    # runs slower). 0 m: off.
    near_person_m: float = 0.15
    near_person_speed_mps: float = 0.12
    back_off_m: float = 0.05
    back_off_speed_mps: float = 0.05
    hand_in: bool = False  # an unreachable grasp waits for the object to be handed in
    hand_in_trigger_n: float = 3.0  # tared wrist force that says the object was pushed into the hand
    hand_in_timeout_s: float = 10.0
    # Robot-to-human: carrying the object to the receiver, gently (a heavy head held at one end
    # creeps in the jaws): along a straight tool line, or in joint space where it cannot be followed.
    present_speed_mps: float = 0.25
    present_angular_speed_rps: float = 0.6
    present_joint_speed_rps: float = 0.4
    planning_budget_s: float = 1.0  # RRT-Connect's time for a joint path (the dexterous seed's 1 s)
    take_trigger_n: float = 2.5  # robot-to-human: tared wrist force that says the receiver pulls
    take_confirm_s: float = 0.05  # ... held this long (one noisy sample is not a pull)
    take_timeout_s: float = 10.0
    open_wait_s: float = 0.4  # after the jaws open, before backing out: the receiver's hand takes the load
    sensor_timeout_s: float = 1.0  # a sensor read failing this long, outside PERCEIVE: perception failure
    # Tries per delivery (the dexterous seed counts 1.26-1.94 approaches per delivery): a grasp that
    # holds nothing, one lost before the release or too loose for the giver to let go, or a plan
    # that finds no grasp is tried again from perception (the hand opened, backed out and home
    # first), up to this many tries in all.
    max_attempts: int = 1
    hold: HoldSensingConfig = field(default_factory=HoldSensingConfig)
    release: ReleaseSensingConfig = field(default_factory=ReleaseSensingConfig)

    def __post_init__(self) -> None:
        for name in ("perception_period_s", "perception_timeout_s", "transit_speed_mps", "angular_speed_rps",
                     "lift_speed_mps", "confirm_timeout_s", "release_timeout_s", "back_out_m", "back_out_speed_mps",
                     "carry_speed_mps", "back_off_m", "back_off_speed_mps", "hand_in_trigger_n", "hand_in_timeout_s",
                     "present_speed_mps", "present_angular_speed_rps", "present_joint_speed_rps", "planning_budget_s",
                     "take_trigger_n", "take_timeout_s", "sensor_timeout_s"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and value > 0):
                raise ConfigError(f"{name} must be a positive number, got {value!r}")
        for name in ("settle_s", "lift_m", "let_go_wait_s", "home_hold_s", "take_confirm_s", "open_wait_s"):
            if not getattr(self, name) >= 0:
                raise ConfigError(f"{name} must be at least 0, got {getattr(self, name)!r}")
        if not (isinstance(self.max_attempts, int) and self.max_attempts >= 1):
            raise ConfigError(f"max_attempts must be an integer >= 1, got {self.max_attempts!r}")
        if self.retreat not in ("home", "back_out"):
            raise ConfigError(f"retreat must be 'home' or 'back_out', got {self.retreat!r}")
        if not 0.0 < self.safety_fraction <= 1.0:
            raise ConfigError(f"safety_fraction must be in (0, 1], got {self.safety_fraction}")
        if not 0.0 < self.yield_fraction <= 1.0:
            raise ConfigError(f"yield_fraction must be in (0, 1] (below safety_fraction it acts at "
                              f"safety_fraction), got {self.yield_fraction}")
        if not (self.near_person_m >= 0 and self.near_person_speed_mps > 0):
            raise ConfigError(f"near_person_m must be >= 0 and near_person_speed_mps > 0, got "
                              f"{self.near_person_m}, {self.near_person_speed_mps}")


@dataclass(frozen=True, kw_only=True)
class GraspPlan:
    """What a pipeline decided, in the world frame."""

    pregrasp: Pose  # where the reach ends and the approach starts
    preshape: EffectorCommand  # the hand's shape during the reach
    object_center_m: tuple[float, float, float]  # the object's estimated centre, to carry it to the goal
    lift_direction: tuple[float, float, float] = (0.0, 0.0, 1.0)  # unit: the LIFT phase's direction


@dataclass
class PolicyReport:
    """What a policy says about itself while it runs; the episode runner reads it every period."""

    failure: EpisodeStatus | None = None
    reason: str = ""
    finished: bool = False  # the object is delivered and held still
    perception_s: float = 0.0
    planning_s: float = 0.0
    phase: str = "start"
    events: list[tuple[float, str]] = field(default_factory=list)

    def enter(self, t_s: float, phase: str) -> None:
        self.phase = phase
        self.events.append((round(t_s, 4), phase))

    def fail(self, status: EpisodeStatus, reason: str) -> None:
        if self.failure is None:
            self.failure, self.reason = status, reason


class Motion:
    """The spine's motion clock and the one tool move in progress, shared with the strategy."""

    def __init__(self, robot: Robot, config: SpineConfig, report: PolicyReport) -> None:
        self.robot, self.config, self.report = robot, config, report
        self.clock_s = 0.0  # stops while the force on the person is above the safety fraction
        self.phase_t0_s = 0.0
        self.move: CartesianMove | JointMove | None = None

    @property
    def elapsed_s(self) -> float:
        """Motion-clock time in the current phase."""
        return self.clock_s - self.phase_t0_s

    def start(self, goal: Pose, speed_mps: float, start: Pose | None = None, angular_speed_rps: float | None = None) -> None:
        start = start or self.robot.tool_pose()
        turn = self.config.angular_speed_rps if angular_speed_rps is None else angular_speed_rps
        self.move = CartesianMove(start=start, goal=goal, t0_s=self.clock_s,
                                  duration_s=duration_for(start, goal, speed_mps, turn))

    def start_joints(self, goal: Pose, path_rad: NDArray[np.float64], speed_rps: float) -> None:
        """Along a joint path (first row: where the arm is), no joint faster than `speed_rps`."""
        from handoverkit.control.planning import time_parameterize

        self.move = JointMove(trajectory=time_parameterize(path_rad, velocity_limit_rps=speed_rps), t0_s=self.clock_s,
                              goal=goal)

    def follow(self) -> bool:
        """Track the move at the motion clock; True once it has arrived."""
        move = self.move
        if isinstance(move, JointMove):
            self.robot.servo_joints(move.q_at(self.clock_s))
            return move.done(self.clock_s)
        move = cast(CartesianMove, move)  # set by start()
        self.robot.track_tool(move.pose_at(self.clock_s))
        return move.done(self.clock_s)

    def note(self, text: str) -> None:
        """An event in the episode's log, at the robot's time."""
        self.report.events.append((round(self.robot.time_s, 4), text))

    def rebase(self) -> None:
        """After the arm yielded to a person: the tool move in progress goes on from where the arm
        is now, at its own speed, instead of jumping back to the set-point it was pushed from."""
        move = self.move
        if not isinstance(move, CartesianMove) or move.done(self.clock_s):
            return
        start = self.robot.tool_pose()
        length = float(np.linalg.norm(np.subtract(move.goal.position_m, move.start.position_m)))
        speed = length / move.duration_s if length > 1e-6 and move.duration_s > 0 else self.config.transit_speed_mps
        self.start(move.goal, speed, start=start)

    def hold(self) -> None:
        """Keep the tool at the goal of the last move (or where it is)."""
        if isinstance(self.move, JointMove):
            self.robot.servo_joints(self.move.goal_rad)
            return
        self.robot.track_tool(self.move.goal if self.move is not None else self.robot.tool_pose())


class HandoverStrategy(ABC):
    """What a pipeline supplies to the spine. Subclasses set `name`, `effector_kind`, `spine`."""

    name: str = "strategy"
    effector_kind: EffectorKind | None = None
    spine: SpineConfig = SpineConfig()
    approach_label = "approach"  # the seed's name for its approach, for the event log
    last_perception: tuple[Any, ...] | None = None  # (frame, chain result) the plan came from, for reports
    last_failure: str = "no frame yet"  # why the last observation gave nothing to plan from
    reads_ground_truth = False  # True only for bench baselines (the oracle), never for a pipeline
    robot_to_human = False  # True: the robot picks the object and presents it (`presentation_pose`)
    # What the strategy decided, one JSON-able entry per decision (e.g. each box it saw): written
    # into recordings and compared on replay. Reset it in `start`.
    trace: list[Any]


    def start(self, robot: Robot, task: HandoverTask) -> None:  # noqa: B027  (optional hook)
        """Called once per episode before the first period (build detectors here)."""

    @abstractmethod
    def observe(self, robot: Robot) -> bool:
        """Take one observation; True once the pipeline is ready to plan."""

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


class HandoverSpine:
    """Drives one `HandoverStrategy` on a `Robot`: the Policy the episode runner steps."""

    def __init__(self, strategy: HandoverStrategy, config: SpineConfig | None = None) -> None:
        self.strategy = strategy
        self.config = config or strategy.spine
        self.name = strategy.name
        self.report = PolicyReport()

    @property
    def last_perception(self) -> tuple[Any, ...] | None:
        return self.strategy.last_perception

    # ---- the Policy protocol ------------------------------------------------------------------
    def reset(self, robot: Robot, task: HandoverTask) -> None:
        kind = self.strategy.effector_kind
        if kind is not None and robot.effector.kind is not kind:
            raise ConfigError(f"policy {self.name!r} needs a {kind.value.replace('_', '-')} end-effector; the robot "
                              f"has {robot.effector.name!r} (swap it with --effector)")
        self.robot, self.task = robot, task
        self.report = PolicyReport()
        self.motion = Motion(robot, self.config, self.report)
        self.hold_sensor = HoldEstimator(robot.effector.kind, self.config.hold)
        self.release_sensor = ReleaseDetector(self.config.release, lifted=self.config.lift_m > 0)
        self.home_pose = robot.tool_pose()
        self.plan: GraspPlan | None = None
        self.object_in_tool = np.zeros(3)
        self._next_frame_s = 0.0
        self._tare_samples: list[NDArray[np.float64]] = []
        self._back_off_to: Pose | None = None
        self.believed_held: bool | None = None  # what the robot believes, for the judge to compare
        self.believed_released: bool | None = None
        self._pull = Debounced(self.config.take_confirm_s)  # robot-to-human: the receiver's pull
        self._sensor_failing_since: float | None = None
        self.tries = 0  # failed tries so far (max_attempts)
        self._perceive_since_s = robot.time_s
        self._retry_stage = ""
        self._yielding, self._yield_since_s = False, 0.0
        self.yields = 0  # times the arm yielded to a person (yield_fraction)
        self.phase = Phase.PERCEIVE
        self.report.enter(robot.time_s, Phase.PERCEIVE.value)
        robot.show(Indicator.READY)
        try:
            self.strategy.start(robot, task)
        except HandoverkitError as exc:
            self._fail(EpisodeStatus.PERCEPTION_FAILURE, str(exc))

    def act(self, robot: Robot) -> None:
        m, cfg = self.motion, self.config
        force = robot.contact_force_n()
        limit = self.task.contact_force_limit_n
        if force > limit and self.phase not in (Phase.BACK_OFF, Phase.ENDED):
            self._start_back_off(robot, force, limit)
        if force <= cfg.safety_fraction * limit:
            m.clock_s += robot.control_period_s * self._near_person_rate(robot)
        if self.phase is Phase.ENDED:
            return  # the robot keeps the stop it was given when the run ended
        self._sense(robot)
        if self.phase is not Phase.BACK_OFF and self._yield_to_person(robot, force, limit):
            return
        try:
            getattr(self, f"_on_{self.phase.value}")(robot)
            self._sensor_failing_since = None
        except SensorError as exc:
            self._sensor_failed(robot, exc)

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
        peak = MIN_JERK_PEAK_RATIO * float(np.linalg.norm(np.subtract(move.goal.position_m, move.start.position_m))) / move.duration_s
        return min(1.0, cfg.near_person_speed_mps / peak) if peak > 0 else 1.0

    def _yield_to_person(self, robot: Robot, force: float, limit: float) -> bool:
        """Power and force limiting: above `yield_fraction` of the limit the arm gives way at once
        and no phase commands it; the yield lasts until the force is under `safety_fraction`.
        True while yielding (this period's phase step is skipped)."""
        cfg = self.config
        high = max(cfg.yield_fraction, cfg.safety_fraction) * limit
        if force > high or (self._yielding and force > cfg.safety_fraction * limit):
            if not self._yielding:
                self._yielding, self._yield_since_s = True, robot.time_s
                self.yields += 1
                self._event(f"yield: contact force on the person {force:.0f} N")
            if (force > high and robot.time_s - self._yield_since_s > YIELD_BEFORE_ABORT_S
                    and self.phase in (Phase.REACH, Phase.SETTLE, Phase.APPROACH, Phase.HAND_IN)):
                # Still pressed after giving way: the arm is held against the person (a joint at its
                # limit, the tool caught in the giver's hand). This try ends here, the arm stopped
                # (with tries left: open, back out, home, perceive again).
                self._retry_or_fail(robot, EpisodeStatus.GRASP_FAILURE,
                                    f"the {self.phase.value} was blocked by the person: {force:.0f} N held after "
                                    f"the arm gave way")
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
            self._event(f"sensor error: {exc}")
        if self.phase is not Phase.PERCEIVE and t - self._sensor_failing_since > self.config.sensor_timeout_s:
            self._fail(EpisodeStatus.PERCEPTION_FAILURE, f"a sensor failed for {self.config.sensor_timeout_s:.1f} s: {exc}")

    def stop(self, robot: Robot) -> None:
        """A stop from outside (the judge's safety stop): hold still, nothing more."""
        robot.stop()
        self.report.finished = True
        self.phase = Phase.ENDED

    def close(self) -> None:
        self.strategy.shutdown()

    # ---- helpers ------------------------------------------------------------------------------
    def _enter(self, phase: Phase, label: str | None = None) -> None:
        self.phase = phase
        self.report.enter(self.robot.time_s, label or phase.value)
        self.motion.phase_t0_s = self.motion.clock_s
        self.motion.move = None
        self.robot.show(INDICATOR.get(phase, Indicator.MOVING))

    def _fail(self, status: EpisodeStatus, reason: str) -> None:
        self.report.fail(status, reason)
        self.phase = Phase.ENDED
        self.robot.stop()
        self.robot.show(Indicator.STOPPED)

    def _event(self, text: str) -> None:
        self.motion.note(text)

    def _sense(self, robot: Robot) -> None:
        """Hold and release beliefs, from the hand's state and the wrist force only."""
        if self.phase in (Phase.CONFIRM_HOLD, Phase.WAIT_RELEASE, Phase.LET_GO, Phase.RETREAT, Phase.HOLD_HOME,
                          Phase.CARRY, Phase.DELIVER, Phase.PRESENT, Phase.WAIT_TAKE) and not self._handed_over():
            self.believed_held = self.hold_sensor.update(robot.effector_state(), robot.time_s)
        if self.phase is Phase.WAIT_RELEASE:
            self.believed_released = self.release_sensor.update(robot.wrist_wrench().force_n, robot.time_s)

    # ---- the phases ------------------------------------------------------------------------------
    def _on_perceive(self, robot: Robot) -> None:
        cfg, r, s = self.config, self.report, self.strategy
        robot.servo_joints(robot.home_joints_rad)
        t = robot.time_s
        if t - self._perceive_since_s > cfg.perception_timeout_s:
            self._fail(EpisodeStatus.PERCEPTION_FAILURE, f"nothing to plan from within {cfg.perception_timeout_s:.1f} s "
                                                         f"(last frame: {s.last_failure})")
            return
        if t + 1e-9 < self._next_frame_s:
            return
        self._next_frame_s = t + cfg.perception_period_s
        t0 = time.perf_counter()
        try:
            ready = s.observe(robot)
        finally:
            r.perception_s += time.perf_counter() - t0
        if ready:
            self._plan(robot)

    def _plan(self, robot: Robot) -> None:
        t0 = time.perf_counter()
        try:
            self.plan = self.strategy.plan(robot)
        except UnreachableError as exc:
            self.report.planning_s += time.perf_counter() - t0
            if self.config.hand_in and exc.closest is not None:
                self._enter(Phase.HAND_IN)
                preshape = cast(EffectorCommand, exc.preshape)  # given with `closest`
                robot.command_effector(preshape)
                # Toward the person's hand all the way: at the near-person speed (its peak).
                speed = min(self.config.transit_speed_mps, self.config.near_person_speed_mps / MIN_JERK_PEAK_RATIO)
                self.motion.start(exc.closest, speed)
                self.plan = GraspPlan(pregrasp=exc.closest, preshape=preshape, object_center_m=exc.closest.position_m)
            else:
                self._fail(EpisodeStatus.PLANNING_FAILURE, str(exc))
            return
        except PlanningError as exc:
            self.report.planning_s += time.perf_counter() - t0
            self._retry_or_fail(robot, EpisodeStatus.PLANNING_FAILURE, str(exc))
            return
        self.report.planning_s += time.perf_counter() - t0
        self._enter(Phase.REACH)
        robot.command_effector(self.plan.preshape)
        self.motion.start(self.plan.pregrasp, self.config.transit_speed_mps)

    def _on_reach(self, robot: Robot) -> None:
        if self.motion.follow():
            self._tare_samples = []
            self._enter(Phase.SETTLE)

    def _on_settle(self, robot: Robot) -> None:
        cfg, plan = self.config, cast(GraspPlan, self.plan)  # planned before the reach
        robot.track_tool(plan.pregrasp)
        if self.motion.elapsed_s > cfg.settle_s - 0.1:
            self._tare_samples.append(robot.raw_wrist_force_n())
        if self.motion.elapsed_s >= cfg.settle_s:
            robot.set_wrist_tare(np.mean(self._tare_samples, axis=0) if self._tare_samples else robot.raw_wrist_force_n())
            self._enter(Phase.APPROACH, self.strategy.approach_label)
            self.strategy.begin_approach(robot, self.motion)

    def _on_approach(self, robot: Robot) -> None:
        if self.strategy.approach(robot, self.motion):
            self._enter(Phase.CLOSE)

    def _on_close(self, robot: Robot) -> None:
        if self.strategy.close_hand(robot, self.motion):
            tcp, plan = robot.tool_pose(), cast(GraspPlan, self.plan)  # planned before the reach
            self.object_in_tool = tcp.rotation.T @ (np.asarray(plan.object_center_m) - np.asarray(tcp.position_m))
            if self.config.lift_m > 0:
                self._enter(Phase.LIFT)
                p = np.asarray(tcp.position_m) + self.config.lift_m * np.asarray(plan.lift_direction)
                self.motion.start(Pose(position_m=tuple(p), quat_wxyz=tcp.quat_wxyz), self.config.lift_speed_mps)
            else:
                self._enter(Phase.CONFIRM_HOLD)

    def _on_lift(self, robot: Robot) -> None:
        if self.motion.follow():
            self._enter(Phase.CONFIRM_HOLD)

    def _on_confirm_hold(self, robot: Robot) -> None:
        if self.motion.move is not None:
            self.motion.hold()
        if self.believed_held:
            if self.strategy.robot_to_human:
                self._start_present(robot)
                return
            self.release_sensor.reset()
            self._enter(Phase.WAIT_RELEASE)
        elif self.motion.elapsed_s > self.config.confirm_timeout_s:
            self._retry_or_fail(robot, EpisodeStatus.GRASP_FAILURE, "the hand closed but senses no object in it")

    def _on_wait_release(self, robot: Robot) -> None:
        cfg = self.config
        if self.motion.move is not None:
            self.motion.hold()
        if self.believed_held is False:
            self._retry_or_fail(robot, EpisodeStatus.GRASP_FAILURE, "the grasp was lost before the giver let go")
        elif self.believed_released:
            self._event("release sensed")
            self._enter(Phase.LET_GO)
        elif self.motion.elapsed_s > cfg.release_timeout_s:
            self._retry_or_fail(robot, EpisodeStatus.GRASP_FAILURE,
                                f"the giver did not let go within {cfg.release_timeout_s:.0f} s: the grasp did not feel firm")

    def _on_let_go(self, robot: Robot) -> None:
        if self.motion.move is not None:
            self.motion.hold()
        if self.motion.elapsed_s >= self.config.let_go_wait_s:
            self._enter(Phase.RETREAT, "home" if self.config.retreat == "home" else "back_out")
            tcp = robot.tool_pose()
            if self.config.retreat == "home":
                # Back to the start position with the grasp's orientation kept: turning a caged
                # object over on the way would pour it out.
                goal = Pose(position_m=self.home_pose.position_m, quat_wxyz=tcp.quat_wxyz)
                self.motion.start(goal, self.config.carry_speed_mps)
            else:
                self._start_back_out(robot)

    def _start_back_out(self, robot: Robot) -> None:
        """Out of the grasp along the strategy's direction (by default the tool axis reversed)."""
        tcp = robot.tool_pose()
        away = np.asarray(self.strategy.back_out_direction(robot), dtype=float)
        p = np.asarray(tcp.position_m) + away / np.linalg.norm(away) * self.config.back_out_m
        self.motion.start(Pose(position_m=tuple(p), quat_wxyz=tcp.quat_wxyz), self.config.back_out_speed_mps)

    # ---- another try ------------------------------------------------------------------------------
    def _retry_or_fail(self, robot: Robot, status: EpisodeStatus, reason: str) -> None:
        """A failed try ends the run once `max_attempts` tries are spent; before that the robot
        opens, backs out of the grasp, goes home and perceives again."""
        self.tries += 1
        if self.tries >= self.config.max_attempts:
            self._fail(status, reason if self.tries == 1 else f"{reason} (try {self.tries} of {self.config.max_attempts})")
            return
        self._event(f"try {self.tries} failed: {reason}")
        if self.phase is Phase.PERCEIVE:  # nothing was moved: look again
            self._perceive_again(robot)
            return
        self._enter(Phase.RETRY)
        self.believed_held = None
        self._retry_stage = "open"
        robot.command_effector(cast(GraspPlan, self.plan).preshape)  # a plan led to the grasp

    def _on_retry(self, robot: Robot) -> None:
        m = self.motion
        if self._retry_stage == "open":
            m.hold()
            if m.elapsed_s >= self.config.open_wait_s:
                self._retry_stage = "back_out"
                self._start_back_out(robot)
        elif self._retry_stage == "back_out":
            if m.follow():
                self._retry_stage = "home"
                m.start(self.home_pose, self.config.transit_speed_mps)
        elif m.follow():
            self._perceive_again(robot)

    def _perceive_again(self, robot: Robot) -> None:
        self.plan = None
        self._perceive_since_s = robot.time_s
        self._next_frame_s = robot.time_s
        self._enter(Phase.PERCEIVE)

    # ---- robot-to-human ---------------------------------------------------------------------------
    def _start_present(self, robot: Robot) -> None:
        t0 = time.perf_counter()
        try:
            pose = self.strategy.presentation_pose(robot, self.object_in_tool)
        except PerceptionError as exc:
            self._fail(EpisodeStatus.PERCEPTION_FAILURE, str(exc))
            return
        except PlanningError as exc:
            self._fail(EpisodeStatus.PLANNING_FAILURE, str(exc))
            return
        finally:
            self.report.planning_s += time.perf_counter() - t0
        self._enter(Phase.PRESENT)
        # A straight tool line where IK follows it step by step; else in joint space (the object
        # may turn by half a turn on the way, which a straight line cannot always pass within the
        # joint limits).
        q_now = robot.joint_positions_rad()
        if line_followable(robot, robot.tool_pose(), pose, q_now):
            self._event("present along a straight tool line")
            self.motion.start(pose, self.config.present_speed_mps, angular_speed_rps=self.config.present_angular_speed_rps)
            return
        for seed in (q_now, robot.home_joints_rad):
            ik = robot.solve_ik(pose, seed)
            if not ik.converged:
                continue
            try:
                path = robot.plan_joint_path(ik.q_rad, time_budget_s=self.config.planning_budget_s)
            except PlanningError as exc:
                self._event(f"no joint path to the presentation pose from this IK branch: {exc}")
                continue
            self._event(f"present along a joint path of {len(path)} waypoints")
            self.motion.start_joints(pose, path, self.config.present_joint_speed_rps)
            return
        self._fail(EpisodeStatus.PLANNING_FAILURE, "the presentation pose is out of the arm's reach along any "
                                                   "collision-free joint path")

    def _on_present(self, robot: Robot) -> None:
        move = cast(CartesianMove | JointMove, self.motion.move)  # started with PRESENT
        if self.believed_held is False and self.motion.elapsed_s >= 0.9 * move.duration_s:
            # A receiver who takes the object as the arm slows to its stop: let go, as in WAIT_TAKE.
            self._event("the hold is no longer sensed at the end of the presentation: opening")
            self._open(robot)
        elif self.believed_held is False:
            self._fail(EpisodeStatus.GRASP_FAILURE, "the object slipped out of the hand on the way to the receiver")
        elif self.motion.follow():
            self._tare_samples = []
            self._pull = Debounced(self.config.take_confirm_s)
            self._enter(Phase.WAIT_TAKE)

    def _on_wait_take(self, robot: Robot) -> None:
        cfg = self.config
        self.motion.hold()
        if self.believed_held is False:
            # Taken with a twist, or slipping: either way the jaws have nothing left to keep, and
            # opening cannot hurt the receiver. The judge tells a take from a drop.
            self._event("the hold is no longer sensed: opening")
            self._open(robot)
            return
        if len(self._tare_samples) < 10:  # tared once still, so only the receiver's pull counts
            self._tare_samples.append(robot.raw_wrist_force_n())
            if len(self._tare_samples) == 10:
                robot.set_wrist_tare(np.mean(self._tare_samples, axis=0))
                self._pull.update(False, robot.time_s)  # tared: no pull yet
            return
        pulling = float(np.linalg.norm(robot.wrist_wrench().force_n)) > cfg.take_trigger_n
        if self._pull.update(pulling, robot.time_s):
            self._event("the receiver pulls")
            self._open(robot)
        elif self.motion.elapsed_s > cfg.take_timeout_s:
            self._fail(EpisodeStatus.TIMEOUT, f"the receiver did not take the object within {cfg.take_timeout_s:.0f} s")

    def _handed_over(self) -> bool:
        """Robot-to-human, once the jaws have opened for the receiver: nothing is held any more."""
        return self.strategy.robot_to_human and self.phase in (Phase.OPEN, Phase.RETREAT, Phase.HOLD_HOME)

    def _open(self, robot: Robot) -> None:
        self._enter(Phase.OPEN)
        self.believed_held = False
        robot.command_effector(SetClosure(closure=0.0))

    def _on_open(self, robot: Robot) -> None:
        self.motion.hold()
        if self.motion.elapsed_s >= self.config.open_wait_s:
            self._enter(Phase.RETREAT, "back_out")
            self._start_back_out(robot)

    def _on_retreat(self, robot: Robot) -> None:
        if self.strategy.robot_to_human:
            if self.motion.follow():
                self.report.finished = True
                self._enter(Phase.HOLD_HOME, "home")
                goal = Pose(position_m=self.home_pose.position_m, quat_wxyz=self.home_pose.quat_wxyz)
                self.motion.start(goal, self.config.transit_speed_mps)
            return
        if self.motion.follow():
            goal = cast(CartesianMove, self.motion.move).goal
            self._enter(Phase.HOLD_HOME)
            self.motion.move = CartesianMove(start=goal, goal=goal, t0_s=self.motion.clock_s, duration_s=0.0)

    def _on_hold_home(self, robot: Robot) -> None:
        if self.strategy.robot_to_human:  # the object is handed over: go home and stay there
            self.motion.follow()
            return
        self.motion.hold()
        if self.motion.elapsed_s >= self.config.home_hold_s:
            self.object_in_tool = self.strategy.object_in_tool_m(robot, self.object_in_tool)
            self._enter(Phase.CARRY)
            self.motion.start(self._delivery_pose(robot), self.config.carry_speed_mps)

    def _on_carry(self, robot: Robot) -> None:
        if self.motion.follow():
            self._enter(Phase.DELIVER)
            self.report.finished = True

    def _on_deliver(self, robot: Robot) -> None:
        self.motion.hold()
        if self.believed_held is False and not self.report.failure:
            self._event("the hold is no longer sensed at the goal")

    def _on_hand_in(self, robot: Robot) -> None:
        cfg = self.config
        arrived = self.motion.follow()
        if arrived and not self._tare_samples:
            # Tared once still at the waiting pose, so that only a push by the person counts.
            self._tare_samples = [robot.raw_wrist_force_n()]
            robot.set_wrist_tare(self._tare_samples[0])
        pushed = bool(self._tare_samples) and float(np.linalg.norm(robot.wrist_wrench().force_n)) > cfg.hand_in_trigger_n
        if pushed:
            self._event("the person put the object into the hand")
            self._enter(Phase.CLOSE)
            self.strategy.begin_approach(robot, self.motion)
        elif self.motion.elapsed_s > cfg.hand_in_timeout_s + cast(CartesianMove, self.motion.move).duration_s:
            self._fail(EpisodeStatus.PLANNING_FAILURE, f"the grasp is out of reach and nothing was handed in within "
                                                       f"{cfg.hand_in_timeout_s:.0f} s")

    def _start_back_off(self, robot: Robot, force: float, limit: float) -> None:
        robot.stop()
        robot.yield_to_contact()  # the arm gives way to the push at once
        tcp = robot.tool_pose()
        p = np.asarray(tcp.position_m) - tcp.rotation[:, 2] * self.config.back_off_m
        self._back_off_to = Pose(position_m=tuple(p), quat_wxyz=tcp.quat_wxyz)
        self.report.fail(EpisodeStatus.HUMAN_CONTACT, f"contact force on the human {force:.0f} N > {limit:.0f} N")
        self._enter(Phase.BACK_OFF)

    def _on_back_off(self, robot: Robot) -> None:
        if robot.contact_force_n() > self.task.contact_force_limit_n:
            robot.yield_to_contact()
            self.motion.move = None
            return
        if self.motion.move is None:
            self.motion.start(cast(Pose, self._back_off_to), self.config.back_off_speed_mps)  # set with BACK_OFF
        if self.motion.follow():
            self._event("backed off after excessive contact force on the human")
            self.phase = Phase.ENDED
            robot.stop()

    def _delivery_pose(self, robot: Robot) -> Pose:
        """A tool pose that puts the held object's estimated centre at the goal, in a wrist
        orientation the arm reaches: the present one first, then turned about the vertical."""
        start = robot.tool_pose()
        goal = np.asarray(self.task.goal_position_m)
        q_now = robot.joint_positions_rad()
        for deg in (0, 45, -45, 90, -90, 135, -135, 180):
            R = quat_to_matrix(axis_angle_to_quat(np.array([0.0, 0.0, 1.0]), np.radians(deg))) @ start.rotation
            pose = Pose(position_m=tuple(goal - R @ self.object_in_tool), quat_wxyz=tuple(matrix_to_quat(R)))
            if robot.solve_ik(pose, q_now).converged:
                return pose
        return Pose(position_m=tuple(goal - start.rotation @ self.object_in_tool), quat_wxyz=start.quat_wxyz)


__all__ = ["GraspPlan", "HandoverSpine", "HandoverStrategy", "Motion", "Phase", "PolicyReport", "SpineConfig"]
