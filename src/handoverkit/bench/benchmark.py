"""`handoverkit bench`: every registered pipeline on a fixed suite, under one protocol, with a leaderboard.

The protocol follows HandoverSim's: a time limit per episode (`max_sim_s`), a goal region the
object must reach in the robot's hand, and one status per episode: success, human contact (force
on the human above the limit), object drop, timeout, and this project's grasp, planning,
perception failures and (robot-to-human) wrong orientation. Episodes are appended to
`episodes.jsonl` as they end; a rerun with `--resume` runs only what is missing, so the same
seeds give the same table whether a run was interrupted or not. A report never re-runs episodes.

`--set [PIPELINE:]FIELD=VALUE` changes a setting of the pipelines' configs (the experiments of
`handoverkit experiment` route theirs the same way, `route_settings`); the settings are stamped on
every episode and a results file run under other settings is refused, as one of another suite is.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from handoverkit.bench.episode import EpisodeJob, EpisodeSpec
from handoverkit.bench.policies import POLICIES
from handoverkit.bench.suite import SUITE_VERSION, BenchScene, suite_scenes
from handoverkit.core.errors import ConfigError
from handoverkit.core.giver_motion import GiverMotion
from handoverkit.core.outcomes import EpisodeOutcome, read_outcomes
from handoverkit.pipelines import PIPELINES
from handoverkit.sim.config import SceneConfig
from handoverkit.sim.effectors import EFFECTORS
from handoverkit.sim.scenes import with_recorded_giver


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


def _fields(policy: str) -> list[str]:
    config = POLICIES.get(policy).config
    return sorted(f.name for f in dataclasses.fields(config)) if config is not None else []


def route_settings(policies: Sequence[str], settings: Sequence[str], where: str) -> dict[str, tuple[str, ...]]:
    """Each `--set` to the policies it is for, as `FIELD=VALUE` for `apply_overrides`:
    `PIPELINE:FIELD=VALUE` to that one, `FIELD=VALUE` to every one of `policies` whose config has
    FIELD. Each policy is built with its settings here, so that a bad field, value or file fails
    before any episode rather than in a worker an hour in."""
    routed: dict[str, list[str]] = {p: [] for p in policies}
    for item in settings:
        key, eq, value = item.partition("=")
        if not eq:
            raise ConfigError(f"--set takes [PIPELINE:]FIELD=VALUE, got {item!r}")
        target, colon, field = key.strip().rpartition(":")
        if colon:
            POLICIES.get(target)  # an unknown name fails listing the accepted ones
            if target not in routed:
                raise ConfigError(f"--set {item}: {target} is not among the pipelines of {where} ({', '.join(policies)})")
            routed[target].append(f"{field}={value}")
            continue
        takers = [p for p in policies if field.split(".")[0] in _fields(p)]
        if not takers:
            accepted = sorted({f for p in policies for f in _fields(p)})
            raise ConfigError(f"--set {item}: no pipeline of {where} has a field {field!r}; accepted: "
                              f"{', '.join(accepted) or 'none'} (PIPELINE:FIELD=VALUE for one pipeline)")
        for p in takers:
            routed[p].append(f"{field}={value}")
    for p, mine in routed.items():
        if mine:
            try:
                POLICIES.get(p).build(overrides=tuple(mine)).close()
            except ConfigError as exc:
                message = str(exc)  # which pipeline refused it, unless the message says so already
                raise ConfigError(message if message.startswith(p) else f"{p}: {message}") from None
    return {p: tuple(mine) for p, mine in routed.items()}


def settings_suffix(settings: Sequence[str]) -> str:
    """The default results folder's suffix for these settings: resuming must never mix settings."""
    return "".join("-" + "".join(c if c.isalnum() or c in "._" else "-" for c in kv) for kv in settings)


def plan_bench(suite: str, pipelines: list[str] | None = None, seeds: int = 2, max_sim_s: float = 30.0,
               settings: Sequence[str] = (), giver_motion: GiverMotion | None = None) -> BenchPlan:
    """The suite's episodes for these pipelines; with `giver_motion`, every scene's giver follows
    that recorded motion (robot-to-human scenes, which have none, as they are)."""
    if seeds < 1:
        raise ConfigError(f"--seeds must be at least 1, got {seeds}")
    if max_sim_s <= 0:
        raise ConfigError(f"--max-sim-s must be positive, got {max_sim_s}")
    names = pipelines or PIPELINES.names()
    for name in names:
        POLICIES.get(name)  # an unknown name fails here, listing the accepted ones
    scenes = suite_scenes(suite)
    runs = [name for name in names if any(eligible(name, s) for s in scenes)]
    routed = route_settings(runs, settings, f"bench {suite}")
    jobs, skipped = [], []
    for name in names:
        mine = [s for s in scenes if eligible(name, s)]
        if not mine:
            skipped.append(f"{name} (no scene of suite {suite!r} has its end-effector and direction)")
        # A robot-to-human episode picks, carries and presents: it needs a longer limit than a take.
        limit = max(max_sim_s, 40.0) if POLICIES.get(name).strategy.robot_to_human else max_sim_s
        jobs += [EpisodeJob(spec=EpisodeSpec(scene_name=s.key, scene=_with_giver(s.config, giver_motion, s.key), seed=seed,
                                             max_sim_s=limit), policy=name,
                            overrides=routed.get(name, ()))
                 for s in mine for seed in (range(seeds) if s.seeds is None else s.seeds[:seeds])]
    return BenchPlan(suite, tuple(jobs), tuple(skipped))


def _with_giver(config: SceneConfig, motion: GiverMotion | None, name: str) -> SceneConfig:
    if motion is None or config.giver is None:
        return config
    return with_recorded_giver(config, motion, f"suite scene {name!r}")


def job_key(scene: str, policy: str, seed: int) -> tuple[str, str, int]:
    return scene, policy, seed


def stamp(outcome: EpisodeOutcome, suite: str, settings: Sequence[str] = ()) -> EpisodeOutcome:
    """The outcome with the suite, its version and the run's `--set`s, so that results of two
    versions or two settings are never mixed."""
    from dataclasses import replace

    return replace(outcome, metrics={**outcome.metrics, "bench_suite": suite, "bench_version": SUITE_VERSION,
                                     "bench_settings": list(settings), "family": outcome.scene.split("/", 1)[0]})


def finished(results: Path, suite: str, warn=None,
             settings: Sequence[str] = ()) -> tuple[list[EpisodeOutcome], set[tuple[str, str, int]]]:
    """The episodes already in a results file, refusing one from another suite, version or settings."""
    if not results.exists():
        return [], set()
    outcomes = read_outcomes(results, skip_bad=True, warn=warn)
    for o in outcomes:
        if (o.metrics.get("bench_suite"), o.metrics.get("bench_version")) != (suite, SUITE_VERSION):
            raise ConfigError(f"{results} holds episodes of suite {o.metrics.get('bench_suite')!r} version "
                              f"{o.metrics.get('bench_version')!r}, not {suite!r} version {SUITE_VERSION!r}: "
                              "use another --out")
        # Episodes stamped before bench took --set ran under no settings.
        if list(o.metrics.get("bench_settings") or []) != list(settings):
            given = " ".join(f"--set {kv}" for kv in o.metrics.get("bench_settings") or []) or "no --set"
            raise ConfigError(f"{results} holds episodes run with {given}, not with "
                              f"{' '.join(f'--set {kv}' for kv in settings) or 'no --set'}: use another --out")
    return outcomes, {job_key(o.scene, o.policy, o.seed) for o in outcomes}


__all__ = ["BenchPlan", "eligible", "finished", "job_key", "plan_bench", "route_settings", "settings_suffix", "stamp"]
