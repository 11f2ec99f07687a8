"""The soft-handover seed's experiments, each one command, resumable, with a report beside the
seed's published figures (004, section IV-V).

- soft-1: Experiment 1, the seed's 15 objects, both strategies, N trials each (the seed: 10).
- soft-2: Experiment 2, golf ball, pink Lego and green cup; an error added to the estimated box
  centre on a grid along the object's shortest (l) and longest (L) sides, up to a third of each,
  two attempts per cell (13 cells: the diamond |i| + |j| <= 2 of a 5 x 5 grid in steps of a sixth,
  which is 26 attempts per object as the seed's green-cup count 19/26 implies).
- soft-givers: in place of the seed's user study, the same objects offered by givers who tilt
  the hand, roll it, drift slowly or move during the approach.

Every episode is appended to `episodes.jsonl` in the output folder as it ends; a rerun skips
what is there, so a stopped experiment resumes.
"""
from __future__ import annotations

import json
from collections import defaultdict
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, cast

from handoverkit.bench.benchmark import route_settings
from handoverkit.bench.episode import EpisodeSpec, run_episode
from handoverkit.bench.policies import POLICIES
from handoverkit.core.errors import ConfigError, UnknownNameError
from handoverkit.core.outcomes import EpisodeOutcome, EpisodeStatus, append_outcome, read_outcomes
from handoverkit.core.registry import Registry
from handoverkit.sim.config import GiverConfig, MotionConfig, MotionKind
from handoverkit.sim.objects import OBJECTS
from handoverkit.sim.scenes import compose

SCENE = "open-palm-golf-ball"
STRATEGIES = ("soft-open-palm", "soft-baseline-pinch")
# Table I of the seed, IDs 1-15: the objects of Experiment 1 (the text names its results for some).
EXP1_OBJECTS = ("banana", "yellow-lego", "blue-lego", "clamps", "tennis-ball", "badge-holder", "soft-dice",
                "smarties", "toy-plush", "plastic-chain", "golf-ball", "green-cup", "pink-lego", "marker", "foam-brick")
EXP2_OBJECTS = ("golf-ball", "pink-lego", "green-cup")
# Published figures (success rates) quoted in the seed's text.
SEED_EXP1 = {"soft-open-palm": 0.893, "soft-baseline-pinch": 0.773}
SEED_EXP2 = {("golf-ball", "soft-open-palm"): 0.81, ("golf-ball", "soft-baseline-pinch"): 0.38,
             ("pink-lego", "soft-open-palm"): 0.96, ("pink-lego", "soft-baseline-pinch"): 0.73,
             ("green-cup", "soft-open-palm"): 19 / 26, ("green-cup", "soft-baseline-pinch"): 20 / 26}
GRID = [(i, j) for i in range(-2, 3) for j in range(-2, 3) if abs(i) + abs(j) <= 2]
GIVERS: dict[str, dict[str, Any]] = {
    "still": {},
    "pitched +15 deg": {"pitch_deg": 15.0},
    "rolled -20 deg": {"roll_deg": -20.0},
    "drifting 1 cm/s": {"motion": MotionConfig(kind=MotionKind.DRIFT, speed_mps=0.01, direction=(1.0, 0.5, 0.0))},
    "moving 2 cm": {"motion": MotionConfig(kind=MotionKind.TRAJECTORY, amplitude_m=0.02, period_s=6.0)},
}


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


def _exp1(trials: int) -> Iterator[Trial]:
    for obj in EXP1_OBJECTS:
        for policy in STRATEGIES:
            for seed in range(trials):
                yield Trial(f"{policy}/{obj}/{seed}", policy, obj, seed, {})


def _exp2(trials: int) -> Iterator[Trial]:
    for obj in EXP2_OBJECTS:
        size = sorted(OBJECTS.get(obj).size_m, reverse=True)  # L, then l (the box's in-plane sides)
        L, l = size[0], size[1]  # noqa: E741  (the paper's L and l)
        for policy in STRATEGIES:
            for i, j in GRID:
                for seed in range(trials):
                    yield Trial(f"{policy}/{obj}/{i},{j}/{seed}", policy, obj, seed, {},
                                center_error_m=(i * l / 6, j * L / 6), cell=(i, j))


def _givers(trials: int) -> Iterator[Trial]:
    for condition, changes in GIVERS.items():
        for obj in EXP2_OBJECTS:
            for policy in STRATEGIES:
                for seed in range(trials):
                    yield Trial(f"{policy}/{obj}/{condition}/{seed}", policy, obj, seed, changes, condition=condition)


def _by(outcomes: list[EpisodeOutcome], key) -> dict:
    out = defaultdict(list)
    for o in outcomes:
        out[key(o)].append(o)
    return out


def _per_strategy(outcomes: list[EpisodeOutcome], label: str, metric: str, rows) -> list[str]:
    """A table with one row per value of `metrics[metric]` and one column per strategy."""
    by = _by(outcomes, lambda o: (o.metrics.get(metric), o.policy))
    lines = [f"| {label} | {' | '.join(STRATEGIES)} |", "|---" * (len(STRATEGIES) + 1) + "|"]
    for r in rows:
        lines.append(f"| {r} | " + " | ".join(_rate(by[(r, p)]) for p in STRATEGIES) + " |")
    return lines


def _table_exp1(outcomes: list[EpisodeOutcome]) -> list[str]:
    lines = _per_strategy(outcomes, "object", "object", EXP1_OBJECTS)
    overall = {p: [o for o in outcomes if o.policy == p] for p in STRATEGIES}
    lines.append(f"| **overall** | {_rate(overall[STRATEGIES[0]])} | {_rate(overall[STRATEGIES[1]])} |")
    lines.append(f"| seed (published) | {100 * SEED_EXP1[STRATEGIES[0]]:.1f} % | {100 * SEED_EXP1[STRATEGIES[1]]:.1f} % |")
    return lines


def _table_exp2(outcomes: list[EpisodeOutcome]) -> list[str]:
    by = _by(outcomes, lambda o: (o.metrics.get("object"), o.policy))
    lines = ["| object | strategy | measured | seed (published) |", "|---|---|---|---|"]
    for obj in EXP2_OBJECTS:
        for p in STRATEGIES:
            lines.append(f"| {obj} | {p} | {_rate(by[(obj, p)])} | {100 * SEED_EXP2[(obj, p)]:.0f} % |")
    return lines


def _table_givers(outcomes: list[EpisodeOutcome]) -> list[str]:
    return _per_strategy(outcomes, "giver", "condition", GIVERS)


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


register_experiment(Experiment("soft-1", "soft seed, Experiment 1: 15 objects, both strategies", _exp1, 10,
                               _table_exp1, lambda n, o, out: _figure(n, o, out), settable=STRATEGIES))
register_experiment(Experiment("soft-2", "soft seed, Experiment 2: box-centre error grid on 3 objects", _exp2, 2,
                               _table_exp2, lambda n, o, out: _figure(n, o, out), settable=STRATEGIES))
register_experiment(Experiment("soft-givers", "in place of the soft seed's user study: givers who tilt, roll, drift, move",
                               _givers, 3, _table_givers, lambda n, o, out: _figure(n, o, out), settable=STRATEGIES))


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
for _offline in (
        OfflineExperiment("fed-train", "parallel-jaw seed, Fig. 4: FedAvg schedules, centralised, fine-tuning orders, depth-only",
                          "handoverkit.bench.experiment_fed:main_fed_train"),
        OfflineExperiment("fed-compare", "parallel-jaw seed, Table III: trained HANets and a geometric baseline per test set",
                          "handoverkit.bench.experiment_fed:main_fed_compare"),
        OfflineExperiment("dex-sim", "dexterous seed, Table I: AHG-Net's grasps hold-tested in MuJoCo per taxonomy",
                          "handoverkit.bench.experiment_dex_sim:main")):
    OFFLINE_EXPERIMENTS.add(_offline.name, _offline)


def _policy(trial: Trial):
    entry = POLICIES.get(trial.policy)
    config = replace(entry.default_config(), center_error_m=trial.center_error_m, segmenter=trial.segmenter)
    return lambda: entry.build(config, overrides=trial.overrides)


SOFT_EXPERIMENTS = ("soft-1", "soft-2", "soft-givers")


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
    config = compose(SCENE, object=trial.object, effector=trial.effector or None)
    if trial.giver_changes:
        config = replace(config, giver=replace(cast(GiverConfig, config.giver), **trial.giver_changes))  # the scene has a giver
    outcome = run_episode(EpisodeSpec(scene_name=SCENE, scene=config, seed=trial.seed, max_sim_s=max_sim_s),
                          _policy(trial))
    metrics = {**outcome.metrics, "trial": trial.key, "center_error_m": list(trial.center_error_m),
               "cell": list(trial.cell) if trial.cell else None, "condition": trial.condition,
               "segmenter": trial.segmenter, "effector": config.effector, "settings": list(trial.overrides)}
    return replace(outcome, metrics=metrics)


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


# ---- reports ------------------------------------------------------------------------------

def _rate(outcomes: list[EpisodeOutcome]) -> str:
    n = len(outcomes)
    k = sum(o.status is EpisodeStatus.SUCCESS for o in outcomes)
    return f"{k}/{n} ({100 * k / n:.0f} %)" if n else "-"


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


def _figure(name: str, outcomes: list[EpisodeOutcome], out: Path) -> Path | None:
    if name == "soft-2":
        made = new_figure(name, outcomes, out, len(STRATEGIES), len(EXP2_OBJECTS), figsize=(3 * len(EXP2_OBJECTS), 6),
                          squeeze=False)
        if made is None:
            return None
        fig, axes, path = made
        for r, p in enumerate(STRATEGIES):
            for c, obj in enumerate(EXP2_OBJECTS):
                ax = axes[r][c]
                wins: defaultdict[tuple[int, ...], int]
                tries: defaultdict[tuple[int, ...], int]
                wins, tries = defaultdict(int), defaultdict(int)
                for o in outcomes:
                    if o.policy == p and o.metrics.get("object") == obj and o.metrics.get("cell"):
                        wins[tuple(o.metrics["cell"])] += o.status is EpisodeStatus.SUCCESS
                        tries[tuple(o.metrics["cell"])] += 1
                for (i, j) in GRID:
                    if not tries[(i, j)]:
                        continue
                    frac = wins[(i, j)] / tries[(i, j)]
                    colour = "tab:green" if frac == 1 else "tab:red" if frac == 0 else "gold"
                    ax.scatter(j, i, s=220, c=colour, edgecolors="k")
                ax.set_title(f"{obj}\n{p}", fontsize=8)
                ax.set_xlabel("error along L (sixths)", fontsize=7)
                ax.set_ylabel("error along l (sixths)", fontsize=7)
                ax.set_aspect("equal")
        fig.suptitle("green: every attempt succeeded, yellow: some, red: none (the seed's Fig. 5b: two attempts)",
                     fontsize=8)
    else:
        groups = EXP1_OBJECTS if name == "soft-1" else tuple(GIVERS)
        key = (lambda o: o.metrics.get("object")) if name == "soft-1" else (lambda o: o.metrics.get("condition"))
        made = new_figure(name, outcomes, out, figsize=(max(6, 0.6 * len(groups)), 3.5))
        if made is None:
            return None
        fig, ax, path = made
        for k, p in enumerate(STRATEGIES):
            rates = []
            for g in groups:
                sel = [o for o in outcomes if o.policy == p and key(o) == g]
                rates.append(100 * sum(o.status is EpisodeStatus.SUCCESS for o in sel) / len(sel) if sel else 0)
            ax.bar([x + 0.4 * k for x in range(len(groups))], rates, width=0.4, label=p)
        ax.set_xticks([x + 0.2 for x in range(len(groups))], groups, rotation=45, ha="right", fontsize=7)
        ax.set_ylabel("grasp success (%)")
        ax.set_ylim(0, 100)
        ax.legend(fontsize=7)
    return save_figure(fig, path)


# These modules register their experiments; each imports this module.
from handoverkit.bench import experiment_dex, experiment_dex_ablation, experiment_fed_handover, experiment_r2h  # noqa: E402, F401, I001
