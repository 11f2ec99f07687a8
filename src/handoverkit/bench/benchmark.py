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
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from handoverkit.bench.episode import EpisodeJob, EpisodeSpec
from handoverkit.bench.policies import POLICIES, effector_mismatch
from handoverkit.bench.suite import SUITE_VERSION, BenchScene, suite_scenes
from handoverkit.core.errors import ConfigError
from handoverkit.core.giver_motion import GiverMotion
from handoverkit.core.outcomes import EpisodeOutcome, read_outcomes
from handoverkit.pipelines import PIPELINES
from handoverkit.sim.effectors import EFFECTORS
from handoverkit.sim.scenes import SCENE_PARTS, with_parts


@dataclass(frozen=True)
class BenchPlan:
    suite: str
    jobs: tuple[EpisodeJob, ...]  # every episode of the suite for the chosen pipelines
    skipped: tuple[str, ...]  # pipelines that have no scene in this suite, with the reason
    notes: tuple[str, ...] = ()  # scenes that swapped parts (plan_bench's `parts`) leave as they are, and why


def eligible(policy: str, scene: BenchScene) -> bool:
    """A pipeline runs on the scenes with an end-effector of its kind, in its direction."""
    return (effector_mismatch(policy, scene.config.effector) is None
            and bool(POLICIES.get(policy).strategy.robot_to_human) == (scene.config.giver is None))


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
               settings: Sequence[str] = (), giver_motion: GiverMotion | None = None,
               parts: Mapping[str, str] | None = None) -> BenchPlan:
    """The suite's episodes for these pipelines. `parts` swaps parts of the suite's scenes by name
    (arm, effector, object, hold, presentation: `sim.scenes.with_parts`) where they make sense: an
    arm and an object in every scene; an end-effector in the scenes whose end-effector is of its
    kind (every pipeline is made for one kind); a hold, a presentation and `giver_motion` (every
    giver follows that recorded motion) in the human-to-robot scenes. The scenes a swap leaves
    as they are are said in the plan's `notes`."""
    if seeds < 1:
        raise ConfigError(f"--seeds must be at least 1, got {seeds}")
    if max_sim_s <= 0:
        raise ConfigError(f"--max-sim-s must be positive, got {max_sim_s}")
    names = pipelines or PIPELINES.names()
    for name in names:
        POLICIES.get(name)  # an unknown name fails here, listing the accepted ones
    scenes, notes = _swapped(suite, suite_scenes(suite), dict(parts or {}), giver_motion)
    runs = [name for name in names if any(eligible(name, s) for s in scenes)]
    routed = route_settings(runs, settings, f"bench {suite}")
    jobs, skipped = [], []
    for name in names:
        mine = [s for s in scenes if eligible(name, s)]
        if not mine:
            skipped.append(f"{name} (no scene of suite {suite!r} has its end-effector and direction)")
        # A robot-to-human episode picks, carries and presents: it needs a longer limit than a take.
        limit = max(max_sim_s, 40.0) if POLICIES.get(name).strategy.robot_to_human else max_sim_s
        jobs += [EpisodeJob(spec=EpisodeSpec(scene_name=s.key, scene=s.config, seed=seed, max_sim_s=limit), policy=name,
                            overrides=routed.get(name, ()))
                 for s in mine for seed in (range(seeds) if s.seeds is None else s.seeds[:seeds])]
    return BenchPlan(suite, tuple(jobs), tuple(skipped), notes)


def _swapped(suite: str, scenes: Sequence[BenchScene], parts: dict[str, str],
             giver_motion: GiverMotion | None) -> tuple[list[BenchScene], tuple[str, ...]]:
    """The suite's scenes with `parts` swapped where they make sense (plan_bench), and what was left."""
    if not parts and giver_motion is None:
        return list(scenes), ()
    unknown = sorted(set(parts) - set(SCENE_PARTS))
    if unknown:
        raise ConfigError(f"unknown scene part(s) {', '.join(unknown)}; accepted: {', '.join(SCENE_PARTS)}")
    notes = []
    kind = EFFECTORS.get(parts["effector"]).kind if "effector" in parts else None
    if kind is not None:
        fitting = [s for s in scenes if EFFECTORS.get(s.config.effector).kind is kind]
        if not fitting:
            have = sorted({s.config.effector for s in scenes})
            raise ConfigError(f"--effector {parts['effector']} is a {kind.value.replace('_', '-')} end-effector and no "
                              f"scene of suite {suite!r} has one to swap (theirs: {', '.join(have)})")
        if len(fitting) < len(scenes):
            notes.append(f"--effector {parts['effector']}: in the {len(fitting)} scene(s) with a "
                         f"{kind.value.replace('_', '-')} end-effector; the other {len(scenes) - len(fitting)} keep theirs")
    giver_parts = [f"--{k}" for k in ("hold", "presentation") if k in parts] + (["--giver"] if giver_motion else [])
    receivers = sum(s.config.giver is None for s in scenes)
    if giver_parts and receivers:
        notes.append(f"{' and '.join(giver_parts)}: the {receivers} robot-to-human scene(s) have no giver and keep "
                     "their parts")
    out = []
    for s in scenes:
        mine = {k: v for k, v in parts.items()
                if not (k == "effector" and EFFECTORS.get(s.config.effector).kind is not kind)
                and not (k in ("hold", "presentation") and s.config.giver is None)}
        config = with_parts(s.config, arm=mine.get("arm"), effector=mine.get("effector"), object=mine.get("object"),
                            hold=mine.get("hold"), presentation=mine.get("presentation"),
                            giver_motion=giver_motion if s.config.giver is not None else None,
                            name=f"suite scene {s.key!r}")
        out.append(dataclasses.replace(s, config=config))
    return out, tuple(notes)


def job_key(scene: str, policy: str, seed: int) -> tuple[str, str, int]:
    return scene, policy, seed


def stamp(outcome: EpisodeOutcome, suite: str, settings: Sequence[str] = (), parts: Sequence[str] = ()) -> EpisodeOutcome:
    """The outcome with the suite, its version, the run's `--set`s and its swapped parts (as
    `parts_given`), so that results of two versions, settings or parts are never mixed."""
    from dataclasses import replace

    return replace(outcome, metrics={**outcome.metrics, "bench_suite": suite, "bench_version": SUITE_VERSION,
                                     "bench_settings": list(settings), "family": outcome.scene.split("/", 1)[0],
                                     **({"bench_parts": list(parts)} if parts else {})})


def parts_given(parts: Mapping[str, str] | None) -> tuple[str, ...]:
    """The swapped parts as PART=NAME: stamped on each episode and named in the default results folder."""
    return tuple(f"{k}={v}" for k, v in (parts or {}).items())


def finished(results: Path, suite: str, warn=None, settings: Sequence[str] = (),
             parts: Sequence[str] = ()) -> tuple[list[EpisodeOutcome], set[tuple[str, str, int]]]:
    """The episodes already in a results file, refusing one from another suite, version, settings
    or swapped parts."""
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
        if list(o.metrics.get("bench_parts") or []) != list(parts):
            own = "the suite's own parts"
            raise ConfigError(f"{results} holds episodes run with {', '.join(o.metrics.get('bench_parts') or []) or own}, "
                              f"not with {', '.join(parts) or own}: use another --out")
    return outcomes, {job_key(o.scene, o.policy, o.seed) for o in outcomes}


__all__ = ["BenchPlan", "eligible", "finished", "job_key", "parts_given", "plan_bench", "route_settings",
           "settings_suffix", "stamp"]
