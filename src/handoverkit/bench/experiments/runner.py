"""Every registered experiment by name: its plan (the trials, with the command line's settings),
one trial run, and its report from the results file (never re-running episodes)."""
from __future__ import annotations

import json
from collections import defaultdict
from dataclasses import replace
from pathlib import Path

from handoverkit.bench.benchmark import route_settings
from handoverkit.bench.experiments.base import Trial
from handoverkit.bench.experiments.registry import EXPERIMENTS, OFFLINE_EXPERIMENTS
from handoverkit.bench.provenance import measured_line
from handoverkit.core.errors import ConfigError, UnknownNameError
from handoverkit.core.outcomes import EpisodeOutcome, read_outcomes, warn_skipped


def plan(name: str, trials: int | None = None, segmenter: str = "model-free", effector: str = "",
         overrides: tuple[str, ...] = ()) -> list[Trial]:
    from handoverkit.perception.segmenter import SEGMENTERS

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
        if experiment.check_effector is None:
            raise ConfigError(f"--effector swaps the soft hand of the soft seed's experiments, not of {name}")
        experiment.check_effector(effector)
    n = experiment.default_trials if trials is None else trials
    if n < 1:
        raise ConfigError(f"trials must be at least 1, got {n}")
    return [replace(t, segmenter=segmenter, effector=effector, experiment=name, overrides=routed.get(t.policy, ()))
            for t in experiment.trials(n)]


def run_trial(trial: Trial, max_sim_s: float = 25.0) -> EpisodeOutcome:
    """One planned trial (picklable: a worker process imports every experiment with this module)."""
    return EXPERIMENTS.get(trial.experiment).run(trial, max_sim_s)


def write_report(name: str, results: Path, out: Path) -> Path:
    """Markdown tables and a figure from the results file (never re-runs episodes)."""
    experiment = EXPERIMENTS.get(name)
    outcomes = read_outcomes(results, skip_bad=True, warn=warn_skipped) if results.exists() else []
    lines = [f"# Experiment {name}", "", f"{len(outcomes)} episodes, from `{results}`.", "", measured_line(out=out), ""]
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


__all__ = ["plan", "run_trial", "write_report"]
