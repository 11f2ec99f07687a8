"""What an experiment would run and for how long: `handoverkit experiment NAME --list`, and the
ETA printed while it runs.

The wall time of an episode comes, per pipeline, from the first of:

1. a results file of an earlier run (the experiment's own `episodes.jsonl` when resuming, or the
   one named by `--speed-from`): the mean `timings.total_s` of that pipeline's episodes in it;
2. `DEFAULT_EPISODE_WALL_S`, one measured figure per family (below, with where it was measured).

Every listing says which source each pipeline's figure came from, since the two can differ by a
factor of several (a loaded machine, another experiment's shorter episodes).
"""
from __future__ import annotations

import time
from collections import defaultdict
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from handoverkit.bench.experiments.base import Trial
from handoverkit.core.outcomes import EpisodeOutcome, read_outcomes

# Mean wall seconds per episode (`timings.total_s`), by family, from `handoverkit bench --suite v2
# --seeds 10 --jobs 2` on the project's 2-core VM (runs/bench/v2-s10, 2026-12-23; 474 episodes, two
# workers sharing two cores, as a user's first run would): soft 12.1-13.2 s, dexterous 4.0 s,
# parallel jaw 7.1-10.0 s, robot to human 13.3-17.6 s. Experiments' episodes are often shorter than
# the benchmark's (fewer perception frames): these err on the long side.
DEFAULT_EPISODE_WALL_S: dict[str, float] = {"soft": 12.5, "dexterous": 4.0, "parallel-jaw": 8.5,
                                            "robot-to-human": 15.0}
DEFAULT_SOURCE = "default for its family (docs/results_format.md; bench v2 on a 2-core VM)"


def family_of(policy: str) -> str:
    """The family of a policy's scenes: robot-to-human, or its end-effector's kind (soft, dexterous, parallel-jaw)."""
    from handoverkit.bench.policies import POLICIES

    entry = POLICIES.get(policy)
    if entry.strategy.robot_to_human:
        return "robot-to-human"
    kind = entry.effector_kind
    return "parallel-jaw" if kind is None else kind.value.replace("_", "-")


@dataclass(frozen=True, kw_only=True)
class EpisodeSpeed:
    wall_s_per_episode: float  # mean wall-clock seconds of one episode on one worker
    source: str  # where the figure comes from (a results file and how many episodes, or the default)


def measured_speeds(policies: Iterable[str], results: Sequence[Path]) -> dict[str, EpisodeSpeed]:
    """Each policy's episode speed from the first of `results` that holds episodes of it, else its family's default."""
    seen: dict[Path, list[EpisodeOutcome]] = {
        p: read_outcomes(p, skip_bad=True) for p in results if p.is_file()}
    speeds = {}
    for policy in policies:
        for path, outcomes in seen.items():
            mine = [o.timings.total_s for o in outcomes if o.policy == policy]
            if mine:
                speeds[policy] = EpisodeSpeed(wall_s_per_episode=sum(mine) / len(mine),
                                              source=f"measured: mean of {len(mine)} episode(s) in {path}")
                break
        else:
            family = family_of(policy)
            speeds[policy] = EpisodeSpeed(wall_s_per_episode=DEFAULT_EPISODE_WALL_S[family],
                                          source=f"{DEFAULT_SOURCE}: {family}")
    return speeds


def duration(seconds: float) -> str:
    """A wall time as people read it: 45 s, 6.5 min, 2.3 h."""
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 90 * 60:
        return f"{seconds / 60:.1f} min"
    return f"{seconds / 3600:.1f} h"


def estimate_s(trials: Iterable[Trial], speeds: dict[str, EpisodeSpeed], jobs: int = 1) -> float:
    """Wall seconds to run `trials` on `jobs` workers (the figures already include sharing cores)."""
    return sum(speeds[t.policy].wall_s_per_episode for t in trials) / max(jobs, 1)


def listing(name: str, trials: Sequence[Trial], done: set[str], speeds: dict[str, EpisodeSpeed],
            jobs: int = 1) -> list[str]:
    """A table of the trials per pipeline and condition (planned, on record, to run, estimated wall
    time), the total, and where each pipeline's episode speed came from."""
    cells: defaultdict[tuple[str, str], list[Trial]] = defaultdict(list)
    for t in trials:
        cells[(t.policy, t.condition)].append(t)
    head = ["pipeline", "condition", "objects", "planned", "done", "to run", "s/episode", "est. wall"]
    body = []
    for (policy, condition), mine in cells.items():  # in the plan's order
        todo = [t for t in mine if t.key not in done]
        body.append([policy, condition or "-", str(len({t.object for t in mine})), str(len(mine)),
                     str(len(mine) - len(todo)), str(len(todo)), f"{speeds[policy].wall_s_per_episode:.1f}",
                     duration(estimate_s(todo, speeds, jobs)) if todo else "-"])
    todo = [t for t in trials if t.key not in done]
    body.append(["total", "", str(len({t.object for t in trials})), str(len(trials)), str(len(trials) - len(todo)),
                 str(len(todo)), "", duration(estimate_s(todo, speeds, jobs)) if todo else "-"])
    widths = [max(len(row[k]) for row in [head, *body]) for k in range(len(head))]

    def line(row: list[str]) -> str:
        return "  ".join(c.ljust(w) for c, w in zip(row, widths)).rstrip()

    lines = [f"experiment {name}: {len(trials)} episodes ({len(todo)} to run) on {jobs} worker(s)",
             line(head), line(["-" * w for w in widths]), *map(line, body[:-1]), line(["-" * w for w in widths]),
             line(body[-1]), "episode speed (wall s per episode):"]
    lines += [f"  {p}: {s.wall_s_per_episode:.1f} s, {s.source}" for p, s in speeds.items()]
    return lines


class Progress:
    """The ETA line printed after each finished episode of a run.

    Before any episode ends the estimate is the listing's; after, the listing's estimate of what is
    left is scaled by how the finished episodes' wall time compared with their estimate, so a slow
    machine or a mix of fast and slow pipelines is followed without waiting for a steady rate."""

    def __init__(self, todo: Sequence[Trial], speeds: dict[str, EpisodeSpeed], jobs: int = 1,
                 clock=time.monotonic) -> None:
        self.speeds, self.jobs, self.clock = speeds, jobs, clock
        self.total = len(todo)
        self.left = {t.key: t for t in todo}
        self.planned_done_s = 0.0  # the estimate of the episodes that finished
        self.started = clock()

    def expected_s(self) -> float:
        return estimate_s(self.left.values(), self.speeds, self.jobs)

    def done(self, key: str) -> str:
        """Mark the trial `key` finished; the progress line to print."""
        trial = self.left.pop(key, None)
        if trial is not None:
            self.planned_done_s += self.speeds[trial.policy].wall_s_per_episode / max(self.jobs, 1)
        elapsed = self.clock() - self.started
        ratio = elapsed / self.planned_done_s if self.planned_done_s > 0 else 1.0
        n = self.total - len(self.left)
        eta = duration(ratio * self.expected_s()) if self.left else "done"
        return f"[{n}/{self.total}, {duration(elapsed)} elapsed, ETA {eta}]"


__all__ = ["DEFAULT_EPISODE_WALL_S", "EpisodeSpeed", "Progress", "duration", "estimate_s", "family_of", "listing",
           "measured_speeds"]
