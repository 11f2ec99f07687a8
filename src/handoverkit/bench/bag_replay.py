"""Run a pipeline's perception and decisions on a real robot's ROS bag (control/robots/bag.py), and
keep what it saw and decided for a report (bench/bag_report.py).

The handover spine runs as on a robot, one control period at a time on the bag's clock: each
period every sensor reads the nearest earlier message of its topic. It runs until the bag ends
or the run ends (a plan that cannot be carried out, a perception timeout, ...). A bag records a
robot that did not follow these commands, so everything after the first plan is what the
pipeline would decide on these readings; the report says so. With `record_dir`, what the
pipeline read is also written as a handoverkit robot recording (`handoverkit replay DIR`
replays it again, bit for bit, without the bag).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from handoverkit.bench.oracle_robot import GroundTruthBaseline
from handoverkit.control.handover import GraspPlan, PerceptionSnapshot, Phase
from handoverkit.control.robots.bag import ArmKinematics, BagRobot
from handoverkit.control.robots.base import HandoverTask, Robot
from handoverkit.core.effector import EffectorInfo, EffectorKind
from handoverkit.core.errors import ConfigError, SensorError
from handoverkit.sensors.bag_stream import BagStream, BagTopics

# What a bag cannot say about the task: the robot file's task when there is one, else these.
DEFAULT_TASK = HandoverTask(goal_position_m=(0.4, -0.3, 0.3), goal_radius_m=0.15, contact_force_limit_n=140.0)
DEFAULT_APERTURE_M = {EffectorKind.PARALLEL_JAW: 0.08, EffectorKind.SOFT: 0.12, EffectorKind.DEXTEROUS: 0.12}


@dataclass
class BagReplayResult:
    """What a replay of a bag saw and decided; times are seconds since the bag's first message."""

    bag: str
    policy: str
    topics: BagTopics
    start_s: float
    end_s: float
    control_period_s: float
    notes: list[str]
    cameras: dict[str, Any] = field(default_factory=dict)  # name -> the first RGBDFrame read
    periods: int = 0
    ended: str = ""  # how the run ended
    events: list[tuple[float, str]] = field(default_factory=list)
    decisions: list[tuple[float, Any]] = field(default_factory=list)  # (time, the strategy's trace entry)
    why_not: list[tuple[float, str]] = field(default_factory=list)  # (time, the strategy's last_failure) as it changed
    plan: GraspPlan | None = None
    plan_s: float | None = None
    snapshots: dict[str, tuple[float, PerceptionSnapshot]] = field(default_factory=dict)  # first, at plan, last
    rows: dict[str, list[float]] = field(default_factory=lambda: {"t": [], "force": []})
    phases: list[tuple[float, str]] = field(default_factory=list)  # (time, phase) at every phase change
    perception_s: float = 0.0
    planning_s: float = 0.0


def effector_for(policy_kind: EffectorKind | None, given: EffectorInfo | None) -> EffectorInfo:
    """The robot file's hand, else a hand of the kind the pipeline needs."""
    if given is not None:
        return given
    kind = policy_kind or EffectorKind.PARALLEL_JAW
    return EffectorInfo(name=f"bag-{kind.value.replace('_', '-')}", kind=kind, max_aperture_m=DEFAULT_APERTURE_M[kind])


def replay_bag(bag: str | Path, topics: BagTopics, *, policy: str, overrides: tuple[str, ...] = (),
               task: HandoverTask | None = None, effector: EffectorInfo | None = None,
               kinematics: ArmKinematics | None = None, control_period_s: float = 0.01, max_s: float | None = None,
               record_dir: Path | None = None) -> BagReplayResult:
    """Run `policy` on the bag until it ends, the run ends, or `max_s` seconds of it have been replayed."""
    from handoverkit.bench.policies import POLICIES

    entry = POLICIES.get(policy)
    if issubclass(entry.strategy, GroundTruthBaseline):
        raise ConfigError(f"{policy} reads the simulator's ground truth: it cannot run on a bag; pick a pipeline")
    if max_s is not None and not max_s > 0:
        raise ConfigError(f"--max-s must be positive, got {max_s}")
    spine = entry.build(overrides=overrides)
    hand = effector_for(entry.effector_kind, effector)
    if entry.effector_kind is not None and hand.kind is not entry.effector_kind:
        raise ConfigError(f"policy {policy!r} needs a {entry.effector_kind.value.replace('_', '-')} hand; the robot "
                          f"file's effector {hand.name!r} is {hand.kind.value.replace('_', '-')}")
    task = task or DEFAULT_TASK
    stream = BagStream(bag, topics)
    bag_robot = BagRobot(stream, effector=hand, control_period_s=control_period_s, kinematics=kinematics)
    robot: Robot = bag_robot
    recorder = None
    if record_dir is not None:
        from handoverkit.control.robots.recorded import RobotRecorder

        robot = recorder = RobotRecorder(bag_robot, record_dir)
    res = BagReplayResult(bag=str(bag), policy=policy, topics=topics, start_s=stream.start_s, end_s=stream.end_s,
                          control_period_s=control_period_s, notes=stream.notes)
    try:
        res.cameras = {name: stream.frame(name) for name in stream.cameras}
        spine.reset(robot, task)
        if spine.report.failure is not None:  # the strategy could not start: a missing camera, a bad setting
            raise ConfigError(f"{policy} cannot start on this bag: {spine.report.reason} (name the cameras the "
                              f"pipeline uses with --camera NAME=/topic; this bag's: {', '.join(stream.cameras)})")
        _run(spine, bag_robot, robot, res, max_s)
    finally:
        if recorder is not None:
            recorder.extra = {"policy": spine.name, "overrides": list(overrides), "task": dataclasses.asdict(task),
                              "source_bag": str(bag)}
            recorder.trace = list(getattr(spine.strategy, "trace", []))
        spine.close()
        robot.close()
    return res


def _run(spine: Any, bag_robot: BagRobot, robot: Robot, res: BagReplayResult, max_s: float | None) -> None:
    strategy = spine.strategy
    t_stop = bag_robot.time_s + max_s if max_s is not None else np.inf
    seen_trace, last_phase, last_why, last_snap = 0, None, None, None
    # the loop of bench/replay.py, so that a recording made with record_dir replays to the same decisions
    while not bag_robot.finished and spine.phase is not Phase.ENDED and spine.report.failure is None:
        if bag_robot.time_s > t_stop:
            res.ended = f"stopped after {max_s:g} s of the bag (--max-s), in phase {spine.phase.value}"
            break
        try:
            spine.act(robot)
        except SensorError as exc:  # a sensor read outside the spine's guard (the wrench before any phase)
            raise SensorError(f"at {bag_robot.time_s:.3f} s: {exc}") from None
        t = bag_robot.time_s
        trace = getattr(strategy, "trace", [])
        res.decisions += [(t, entry) for entry in trace[seen_trace:]]
        seen_trace = len(trace)
        if spine.phase is not last_phase:
            res.phases.append((t, spine.phase.value))
            last_phase = spine.phase
        why = strategy.last_failure
        if why != last_why:
            res.why_not.append((t, why))
            last_why = why
        snap = strategy.last_perception
        if snap is not None and snap is not last_snap:
            res.snapshots.setdefault("first", (t, snap))
            res.snapshots["last"] = (t, snap)
            last_snap = snap
        if spine.plan is not None and res.plan is None:
            res.plan, res.plan_s = spine.plan, t
            if snap is not None:
                res.snapshots["at plan"] = (t, snap)
        res.rows["t"].append(t)
        res.rows["force"].append(float(np.linalg.norm(bag_robot.wrist_wrench().force_n)))
        robot.tick()
        res.periods += 1
    r = spine.report
    res.events, res.perception_s, res.planning_s = list(r.events), r.perception_s, r.planning_s
    if r.failure is not None:
        res.ended = f"{r.failure.value}: {r.reason}"
    elif spine.phase is Phase.ENDED:
        res.ended = "the run ended"
    elif not res.ended:
        res.ended = f"the bag ended at {bag_robot.time_s:.2f} s, in phase {spine.phase.value}"


__all__ = ["DEFAULT_TASK", "BagReplayResult", "effector_for", "replay_bag"]
