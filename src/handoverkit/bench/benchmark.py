"""`handoverkit bench`: every registered pipeline on a fixed suite, under one protocol, with a leaderboard.

The protocol follows HandoverSim's: a time limit per episode (`max_sim_s`), a goal region the
object must reach in the robot's hand, and one status per episode: success, human contact (force
on the human above the limit), object drop, timeout, and this project's grasp, planning,
perception failures and (robot-to-human) wrong orientation. Episodes are appended to
`episodes.jsonl` as they end; a rerun with `--resume` runs only what is missing, so the same
seeds give the same table whether a run was interrupted or not. A report never re-runs episodes.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from handoverkit.bench.episode import EpisodeJob, EpisodeSpec
from handoverkit.bench.policies import POLICIES
from handoverkit.bench.suite import SUITE_VERSION, BenchScene, suite_scenes
from handoverkit.core.errors import ConfigError
from handoverkit.core.outcomes import EpisodeOutcome, read_outcomes
from handoverkit.pipelines import PIPELINES
from handoverkit.sim.effectors import EFFECTORS


@dataclass(frozen=True)
class BenchPlan:
    suite: str
    jobs: tuple[EpisodeJob, ...]  # every episode of the suite for the chosen pipelines
    skipped: tuple[str, ...]  # pipelines that have no scene in this suite, with the reason


def eligible(policy: str, scene: BenchScene) -> bool:
    """A pipeline runs on the scenes with an end-effector of its kind, in its direction."""
    entry = POLICIES.get(policy)
    kind_ok = entry.effector_kind is None or EFFECTORS.get(scene.config.effector).kind is entry.effector_kind
    return kind_ok and bool(entry.strategy.robot_to_human) == (scene.config.giver is None)


def plan_bench(suite: str, pipelines: list[str] | None = None, seeds: int = 2, max_sim_s: float = 30.0) -> BenchPlan:
    if seeds < 1:
        raise ConfigError(f"--seeds must be at least 1, got {seeds}")
    if max_sim_s <= 0:
        raise ConfigError(f"--max-sim-s must be positive, got {max_sim_s}")
    names = pipelines or PIPELINES.names()
    for name in names:
        POLICIES.get(name)  # an unknown name fails here, listing the accepted ones
    scenes = suite_scenes(suite)
    jobs, skipped = [], []
    for name in names:
        mine = [s for s in scenes if eligible(name, s)]
        if not mine:
            skipped.append(f"{name} (no scene of suite {suite!r} has its end-effector and direction)")
        # A robot-to-human episode picks, carries and presents: it needs a longer limit than a take.
        limit = max(max_sim_s, 40.0) if POLICIES.get(name).strategy.robot_to_human else max_sim_s
        jobs += [EpisodeJob(spec=EpisodeSpec(scene_name=s.key, scene=s.config, seed=seed, max_sim_s=limit), policy=name)
                 for s in mine for seed in (range(seeds) if s.seeds is None else s.seeds[:seeds])]
    return BenchPlan(suite, tuple(jobs), tuple(skipped))


def job_key(scene: str, policy: str, seed: int) -> tuple[str, str, int]:
    return scene, policy, seed


def stamp(outcome: EpisodeOutcome, suite: str) -> EpisodeOutcome:
    """The outcome with the suite and its version, so results of two versions are never mixed."""
    from dataclasses import replace

    return replace(outcome, metrics={**outcome.metrics, "bench_suite": suite, "bench_version": SUITE_VERSION,
                                     "family": outcome.scene.split("/", 1)[0]})


def finished(results: Path, suite: str, warn=None) -> tuple[list[EpisodeOutcome], set[tuple[str, str, int]]]:
    """The episodes already in a results file, refusing one from another suite or version."""
    if not results.exists():
        return [], set()
    outcomes = read_outcomes(results, skip_bad=True, warn=warn)
    for o in outcomes:
        if (o.metrics.get("bench_suite"), o.metrics.get("bench_version")) != (suite, SUITE_VERSION):
            raise ConfigError(f"{results} holds episodes of suite {o.metrics.get('bench_suite')!r} version "
                              f"{o.metrics.get('bench_version')!r}, not {suite!r} version {SUITE_VERSION!r}: "
                              "use another --out")
    return outcomes, {job_key(o.scene, o.policy, o.seed) for o in outcomes}


__all__ = ["BenchPlan", "eligible", "finished", "job_key", "plan_bench", "stamp"]
