"""What an experiment is, the registries experiment modules add theirs to, and the steps every
experiment shares: resuming from the results file, recording, the report and its figure.

An experiment module (bench/experiment_*.py) imports this module and registers its experiments on
import; bench/experiments.py imports every experiment module, so a caller that needs them all
(the command line, a worker process) imports that one. Nothing here imports an experiment module.
"""
from __future__ import annotations

import json
from collections import defaultdict
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

from handoverkit.core.errors import ConfigError
from handoverkit.core.outcomes import EpisodeOutcome, append_outcome, read_outcomes
from handoverkit.core.registry import Registry


@dataclass(frozen=True)
class Trial:
    key: str  # unique within the experiment, for resuming
    policy: str
    object: str
    seed: int
    giver_changes: dict
    center_error_m: tuple[float, float] = (0.0, 0.0)
    cell: tuple[int, int] | None = None
    condition: str = ""
    segmenter: str = "model-free"  # the pipelines' object mask (perception.segmenter.SEGMENTERS)
    effector: str = ""  # a soft hand in place of the scene's (sim.effectors.EFFECTORS); "" keeps it
    experiment: str = ""  # set by `plan`: whose `run` runs the trial
    extra: tuple[tuple[str, Any], ...] = ()  # experiment-specific settings (the robot-to-human scene's layout)
    overrides: tuple[str, ...] = ()  # FIELD=VALUE settings of this trial's pipeline config (--set, routed by `plan`)


@dataclass(frozen=True)
class Experiment:
    """One of a seed's experiments: its trials, how many by default, its report table and figure."""

    name: str
    summary: str
    trials: Callable[[int], Iterator[Trial]]
    default_trials: int
    table: Callable[[list[EpisodeOutcome]], list[str]]
    figure: Callable[[str, list[EpisodeOutcome], Path], Path | None]
    run: Callable[[Trial, float], EpisodeOutcome] | None = None  # None: the soft seed's scene and strategies
    # The pipelines `--set` reaches (their trials' `run` builds them with `Trial.overrides`); empty: no --set.
    settable: tuple[str, ...] = ()


EXPERIMENTS: Registry[Experiment] = Registry("experiment")


def register_experiment(experiment: Experiment) -> Experiment:
    return EXPERIMENTS.add(experiment.name, experiment)




@dataclass(frozen=True)
class OfflineExperiment:
    """An experiment that is not a set of episodes (training schedules, a grasp network's evaluation):
    `handoverkit experiment NAME ...` hands the rest of its command line to `entry` ("module:function",
    a `main(argv, prog) -> int` imported only when it runs, so listing experiments stays fast)."""

    name: str
    summary: str
    entry: str

    def run(self, argv: list[str]) -> int:
        import importlib

        module, function = self.entry.split(":")
        return int(getattr(importlib.import_module(module), function)(argv, prog=f"handoverkit experiment {self.name}"))


OFFLINE_EXPERIMENTS: Registry[OfflineExperiment] = Registry("offline experiment")


def done_keys(results: Path, trials: list[Trial] | None = None) -> set[str]:
    """The trials on record; with `trials`, a trial on record under other settings than its
    planned ones is refused (an `--out` shared by two settings must not mix them)."""
    outcomes = read_outcomes(results, skip_bad=True, warn=_warn) if results.exists() else []
    planned = {t.key: t.overrides for t in trials or ()}
    for o in outcomes:
        key = o.metrics.get("trial")
        # An outcome recorded without settings predates --set for its experiment: it ran with none.
        if key in planned and tuple(o.metrics.get("settings") or ()) != planned[key]:
            ran = " ".join(f"--set {kv}" for kv in o.metrics.get("settings") or []) or "no --set"
            raise ConfigError(f"{results} holds {key} run with {ran}, not with "
                              f"{' '.join(f'--set {kv}' for kv in planned[key]) or 'no --set'}: use another --out")
    return cast(set[str], {o.metrics.get("trial") for o in outcomes})  # every trial's outcome has its key


def _warn(message: str) -> None:
    import sys

    print(f"warning: {message}; skipped", file=sys.stderr)


def record(results: Path, outcome: EpisodeOutcome) -> None:
    append_outcome(results, outcome)


def write_report(name: str, results: Path, out: Path) -> Path:
    """Markdown tables and a figure from the results file (never re-runs episodes)."""
    experiment = EXPERIMENTS.get(name)
    outcomes = read_outcomes(results, skip_bad=True, warn=_warn) if results.exists() else []
    lines = [f"# Experiment {name}", "", f"{len(outcomes)} episodes, from `{results}`.", ""]
    lines += experiment.table(outcomes)
    statuses: defaultdict[tuple[str, str], int] = defaultdict(int)
    for o in outcomes:
        statuses[(o.policy, o.status.value)] += 1
    lines += ["", "Statuses: " + ", ".join(f"{p} {s} {n}" for (p, s), n in sorted(statuses.items())), ""]
    figure = experiment.figure(name, outcomes, out)
    if figure is not None:
        lines += [f"![{name}]({figure.name})", ""]
    out.mkdir(parents=True, exist_ok=True)
    report = out / "report.md"
    report.write_text("\n".join(lines))
    (out / "summary.json").write_text(json.dumps({"experiment": name, "episodes": len(outcomes)}, indent=2))
    return report


def new_figure(name: str, outcomes: list[EpisodeOutcome], out: Path, *grid: int, **kw: Any):
    """(figure, axes, path) for an experiment's report figure, or None when there is nothing to plot."""
    if not outcomes:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(*grid, **kw)
    return fig, axes, out / f"{name}.png"


def save_figure(fig: Any, path: Path) -> Path:
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


__all__ = ["EXPERIMENTS", "OFFLINE_EXPERIMENTS", "Experiment", "OfflineExperiment", "Trial", "done_keys", "new_figure",
           "record", "register_experiment", "save_figure", "write_report"]
