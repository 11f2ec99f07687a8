"""Re-run a recorded episode's pipeline offline on its recording and compare what it decided."""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from handoverkit.bench.oracle_robot import GroundTruthBaseline
from handoverkit.control.handover import Phase
from handoverkit.control.robots.base import HandoverTask, Robot
from handoverkit.control.robots.recorded import RecordedRobot
from handoverkit.core.errors import HandoverkitError, SensorError


@dataclass(frozen=True, kw_only=True)
class ReplayResult:
    recorded: list
    replayed: list
    periods: int
    first_difference: int | None  # index of the first entry that differs, None when equal

    @property
    def equal(self) -> bool:
        return self.first_difference is None


def replay(folder: str | Path, *, on_robot: Callable[[Robot], Robot] | None = None,
           on_step: Callable[[float, Any], None] | None = None) -> ReplayResult:
    """The recorded policy re-run on its recording. `on_robot` may wrap the replayed robot (the
    policy drives what it returns); `on_step(t_s, policy)` is called after every period."""
    from handoverkit.bench.policies import POLICIES

    robot = RecordedRobot(folder)
    driven = robot if on_robot is None else on_robot(robot)
    meta = robot.meta
    if "policy" not in meta or "task" not in meta:
        raise SensorError(f"{folder}: the recording names no policy or task (record it with `handoverkit episode --record`)")
    entry = POLICIES.get(meta["policy"])
    if issubclass(entry.strategy, GroundTruthBaseline):
        raise SensorError(f"{meta['policy']} reads the simulator's ground truth: it cannot be replayed from a recording")
    try:
        policy = entry.build(overrides=tuple(meta.get("overrides", ())))
    except HandoverkitError as exc:  # the recorded overrides, which a user never typed as --set
        raise SensorError(f"{Path(folder) / 'robot.json'}: overrides: {exc}") from None
    task_fields: dict[str, Any] = {k: tuple(v) if isinstance(v, list) else v for k, v in meta["task"].items()}
    task = HandoverTask(**task_fields)
    try:
        policy.reset(driven, task)
        while not robot.finished and policy.phase is not Phase.ENDED and policy.report.failure is None:
            policy.act(driven)
            driven.tick()
            if on_step is not None:
                on_step(robot.time_s, policy)
    finally:
        policy.close()
    # A strategy makes its trace when it first perceives: a recording that ends before has none.
    recorded, replayed = meta.get("trace", []), list(getattr(policy.strategy, "trace", []))
    diff = next((i for i, (a, b) in enumerate(zip(recorded, replayed)) if a != b), None)
    if diff is None and len(recorded) != len(replayed):
        diff = min(len(recorded), len(replayed))
    return ReplayResult(recorded=recorded, replayed=replayed, periods=robot.periods, first_difference=diff)


__all__ = ["ReplayResult", "replay"]
