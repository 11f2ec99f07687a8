"""What an experiment is and the steps every experiment shares: running a trial's episode and
recording the trial with its outcome, resuming from the results file (the report's figure:
figures.py).

A seed's experiment module (bench/experiments/soft.py, dex.py, ...) plans its `Trial`s, runs each
with `run_trial_episode` and `trial_outcome`, and registers its `Experiment` (or its
`OfflineExperiment`) in bench/experiments/registry.py on import. Nothing here imports an
experiment module or the registry.
"""
from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, cast

from handoverkit.bench.episode import EpisodeSpec, Policy, run_episode
from handoverkit.control.handover import HandoverStrategy
from handoverkit.core.errors import ConfigError
from handoverkit.core.outcomes import EpisodeOutcome, append_outcome, read_outcomes, warn_skipped
from handoverkit.sim.config import SceneConfig


@dataclass(frozen=True)
class Trial:
    key: str  # unique within the experiment, for resuming
    policy: str
    object: str
    seed: int
    condition: str = ""  # the experiment's cell the trial belongs to (a giver, a position, a variant, a hold)
    # The experiment's own settings of this trial, a frozen dataclass of its module (soft.SoftSetup,
    # r2h.Layout, fed_handover.Offer), read only by that experiment's `run`; None: it has none.
    setup: Any = None
    segmenter: str = "model-free"  # the pipelines' object mask (perception.segmenter.SEGMENTERS)
    effector: str = ""  # a soft hand in place of the scene's (sim.effectors.EFFECTORS); "" keeps it
    experiment: str = ""  # set by `plan`: whose `run` runs the trial
    overrides: tuple[str, ...] = ()  # FIELD=VALUE settings of this trial's pipeline config (--set, routed by `plan`)


@dataclass(frozen=True)
class Experiment:
    """One of a seed's experiments: its trials, how many by default, how one runs, its report table and figure."""

    name: str
    summary: str
    trials: Callable[[int], Iterator[Trial]]
    default_trials: int
    table: Callable[[list[EpisodeOutcome]], list[str]]
    figure: Callable[[str, list[EpisodeOutcome], Path], Path | None]
    run: Callable[[Trial, float], EpisodeOutcome]  # one trial, at most that many simulated seconds
    # The pipelines `--set` reaches (their trials' `run` builds them with `Trial.overrides`); empty: no --set.
    settable: tuple[str, ...] = ()
    # Checks a `--effector` for this experiment's trials (raises ConfigError); None: it takes none.
    check_effector: Callable[[str], None] | None = None


@dataclass(frozen=True)
class OfflineExperiment:
    """An experiment that is not a set of episodes (training schedules, a grasp network's evaluation):
    `handoverkit experiment NAME ...` hands the rest of its command line to `main(argv, prog) -> int`."""

    name: str
    summary: str
    main: Callable[..., int]

    def run(self, argv: list[str]) -> int:
        return int(self.main(argv, prog=f"handoverkit experiment {self.name}"))


def run_trial_episode(trial: Trial, scene_name: str, scene: SceneConfig,
                      build: Callable[[], Policy | HandoverStrategy], max_sim_s: float) -> EpisodeOutcome:
    """The episode of a trial: `scene` (registered as `scene_name`, with the trial's changes) with the trial's seed."""
    return run_episode(EpisodeSpec(scene_name=scene_name, scene=scene, seed=trial.seed, max_sim_s=max_sim_s), build)


def trial_outcome(outcome: EpisodeOutcome, trial: Trial, **metrics: Any) -> EpisodeOutcome:
    """The outcome as the results file records it: its metrics, then the trial's key, then the experiment's own."""
    return replace(outcome, metrics={**outcome.metrics, "trial": trial.key, **metrics})


def done_keys(results: Path, trials: list[Trial] | None = None) -> set[str]:
    """The trials on record; with `trials`, a trial on record under other settings than its
    planned ones is refused (an `--out` shared by two settings must not mix them)."""
    outcomes = read_outcomes(results, skip_bad=True, warn=warn_skipped) if results.exists() else []
    planned = {t.key: t.overrides for t in trials or ()}
    for o in outcomes:
        key = o.metrics.get("trial")
        # An outcome recorded without settings predates --set for its experiment: it ran with none.
        if key in planned and tuple(o.metrics.get("settings") or ()) != planned[key]:
            ran = " ".join(f"--set {kv}" for kv in o.metrics.get("settings") or []) or "no --set"
            raise ConfigError(f"{results} holds {key} run with {ran}, not with "
                              f"{' '.join(f'--set {kv}' for kv in planned[key]) or 'no --set'}: use another --out")
    return cast(set[str], {o.metrics.get("trial") for o in outcomes})  # every trial's outcome has its key


def record(results: Path, outcome: EpisodeOutcome) -> None:
    append_outcome(results, outcome)


__all__ = ["Experiment", "OfflineExperiment", "Trial", "done_keys", "record", "run_trial_episode", "trial_outcome"]
