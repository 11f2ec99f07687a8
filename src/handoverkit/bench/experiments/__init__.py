"""Every experiment of `handoverkit experiment`, planned and run by name.

- base.py: what a trial and an experiment are, and the steps every experiment shares;
- figures.py: an experiment's report figure;
- registry.py: `EXPERIMENTS` (sets of episodes) and `OFFLINE_EXPERIMENTS` (training, evaluation);
- runner.py: `plan`, `run_trial` and `write_report` over whatever is registered;
- one module per seed, each registering its own: soft.py (004), dex.py, dex_ablation.py and
  dex_sim.py (002), fed_handover.py and fed.py (001), r2h.py (000); estimate.py: `--list`'s
  estimate and the ETA.

Importing this package imports every seed's module, so `EXPERIMENTS` holds them all, in the order
imported here (every listing's order); a worker process that runs a pickled `run_trial` gets the same.
"""
from __future__ import annotations

# isort: off
# The order of registration is the order of every listing.
from handoverkit.bench.experiments import soft, dex, dex_ablation, fed_handover, r2h, fed, dex_sim  # noqa: F401
# isort: on
from handoverkit.bench.experiments.base import (
    Experiment,
    OfflineExperiment,
    Trial,
    done_keys,
    record,
)
from handoverkit.bench.experiments.figures import new_figure, report_figure, save_figure
from handoverkit.bench.experiments.registry import (
    EXPERIMENTS,
    OFFLINE_EXPERIMENTS,
    register_experiment,
    register_offline_experiment,
)
from handoverkit.bench.experiments.runner import plan, run_trial, write_report

__all__ = ["EXPERIMENTS", "OFFLINE_EXPERIMENTS", "Experiment", "OfflineExperiment", "Trial", "done_keys", "new_figure",
           "plan", "record", "register_experiment", "register_offline_experiment", "report_figure", "run_trial",
           "save_figure", "write_report"]
