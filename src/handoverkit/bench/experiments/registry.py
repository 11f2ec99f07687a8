"""The experiments of `handoverkit experiment`, by name: each seed's module adds its own on import
(bench/experiments/__init__.py imports them all, in the order every listing shows)."""
from __future__ import annotations

from handoverkit.bench.experiments.base import Experiment, OfflineExperiment
from handoverkit.core.registry import Registry

EXPERIMENTS: Registry[Experiment] = Registry("experiment")
OFFLINE_EXPERIMENTS: Registry[OfflineExperiment] = Registry("offline experiment")


def register_experiment(experiment: Experiment) -> Experiment:
    return EXPERIMENTS.add(experiment.name, experiment)


def register_offline_experiment(experiment: OfflineExperiment) -> OfflineExperiment:
    return OFFLINE_EXPERIMENTS.add(experiment.name, experiment)


__all__ = ["EXPERIMENTS", "OFFLINE_EXPERIMENTS", "register_experiment", "register_offline_experiment"]
