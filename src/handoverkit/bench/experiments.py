"""Every experiment of `handoverkit experiment`, planned and run by name.

Importing this module imports every experiment module (each registers its experiments into
bench/experiment_registry.py), so `EXPERIMENTS` here holds them all; a worker process that runs a
pickled `run_trial` gets the same. The soft seed's experiments are in bench/experiment_soft.py,
the framework in bench/experiment_registry.py (its names are re-exported here).
"""
from __future__ import annotations

from dataclasses import replace

from handoverkit.bench.benchmark import route_settings
from handoverkit.bench.experiment_registry import (
    EXPERIMENTS,
    OFFLINE_EXPERIMENTS,
    Experiment,
    OfflineExperiment,
    Trial,
    done_keys,
    new_figure,
    record,
    register_experiment,
    save_figure,
    write_report,
)
from handoverkit.bench.experiment_soft import SOFT_EXPERIMENTS, run_soft_trial
from handoverkit.core.errors import ConfigError, UnknownNameError
from handoverkit.core.outcomes import EpisodeOutcome

# isort: split
# After the soft seed's (imported above): registration order is the order of every listing.
from handoverkit.bench import experiment_dex, experiment_dex_ablation, experiment_fed_handover, experiment_r2h  # noqa: F401

for _offline in (
        OfflineExperiment("fed-train", "parallel-jaw seed, Fig. 4: FedAvg schedules, centralised, fine-tuning orders, depth-only",
                          "handoverkit.bench.experiment_fed:main_fed_train"),
        OfflineExperiment("fed-compare", "parallel-jaw seed, Table III: trained HANets and a geometric baseline per test set",
                          "handoverkit.bench.experiment_fed:main_fed_compare"),
        OfflineExperiment("dex-sim", "dexterous seed, Table I: AHG-Net's grasps hold-tested in MuJoCo per taxonomy",
                          "handoverkit.bench.experiment_dex_sim:main")):
    OFFLINE_EXPERIMENTS.add(_offline.name, _offline)


def plan(name: str, trials: int | None = None, segmenter: str = "model-free", effector: str = "",
         overrides: tuple[str, ...] = ()) -> list[Trial]:
    from handoverkit.perception.segmenter import SEGMENTERS
    from handoverkit.sim.effectors import EFFECTORS, EffectorKind

    if name not in EXPERIMENTS:
        raise UnknownNameError("experiment", name, EXPERIMENTS.names() + OFFLINE_EXPERIMENTS.names())
    experiment = EXPERIMENTS.get(name)
    SEGMENTERS.get(segmenter)  # so does an unknown segmenter
    routed: dict[str, tuple[str, ...]] = {}
    if overrides:
        if not experiment.settable:
            takers = [e for e in EXPERIMENTS.names() if EXPERIMENTS.get(e).settable]
            raise ConfigError(f"--set changes pipeline settings in {', '.join(takers)}, not in {name}")
        routed = route_settings(experiment.settable, overrides, f"experiment {name}")  # checked before any episode
    if effector:
        if name not in SOFT_EXPERIMENTS:
            raise ConfigError(f"--effector swaps the soft hand of the soft seed's experiments, not of {name}")
        if EFFECTORS.get(effector).kind is not EffectorKind.SOFT:
            soft = [e for e in EFFECTORS.names() if EFFECTORS.get(e).kind is EffectorKind.SOFT]
            raise ConfigError(f"{effector} is not a soft hand; the soft experiments take one of: {', '.join(soft)}")
    n = experiment.default_trials if trials is None else trials
    if n < 1:
        raise ConfigError(f"trials must be at least 1, got {n}")
    return [replace(t, segmenter=segmenter, effector=effector, experiment=name, overrides=routed.get(t.policy, ()))
            for t in experiment.trials(n)]


def run_trial(trial: Trial, max_sim_s: float = 25.0) -> EpisodeOutcome:
    run = EXPERIMENTS.get(trial.experiment).run if trial.experiment else None
    if run is not None:
        return run(trial, max_sim_s)
    return run_soft_trial(trial, max_sim_s)


__all__ = ["EXPERIMENTS", "OFFLINE_EXPERIMENTS", "Experiment", "OfflineExperiment", "Trial", "done_keys", "new_figure",
           "plan", "record", "register_experiment", "run_trial", "save_figure", "write_report"]
