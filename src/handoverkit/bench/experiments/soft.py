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

from collections import defaultdict
from collections.abc import Iterator
from dataclasses import dataclass, field, replace
from typing import Any, cast

from handoverkit.bench.experiments.base import Experiment, Trial, run_trial_episode, trial_outcome
from handoverkit.bench.experiments.figures import Figure, report_figure
from handoverkit.bench.experiments.registry import register_experiment
from handoverkit.bench.perturbations import with_center_error
from handoverkit.bench.policies import POLICIES
from handoverkit.bench.rates import success_cell, success_pct
from handoverkit.core.errors import ConfigError
from handoverkit.core.outcomes import EpisodeOutcome, EpisodeStatus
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
class SoftSetup:
    """A soft trial's own settings (`Trial.setup`): the giver's changes and the error added to the box centre."""

    giver_changes: dict[str, Any] = field(default_factory=dict)  # GiverConfig fields (soft-givers)
    center_error_m: tuple[float, float] = (0.0, 0.0)  # along the box's l and L sides, metres (soft-2)
    cell: tuple[int, int] | None = None  # the error's cell of GRID, in sixths of l and L (soft-2)


def _exp1(trials: int) -> Iterator[Trial]:
    for obj in EXP1_OBJECTS:
        for policy in STRATEGIES:
            for seed in range(trials):
                yield Trial(f"{policy}/{obj}/{seed}", policy, obj, seed)


def _exp2(trials: int) -> Iterator[Trial]:
    for obj in EXP2_OBJECTS:
        size = sorted(OBJECTS.get(obj).size_m, reverse=True)  # L, then l (the box's in-plane sides)
        L, l = size[0], size[1]  # noqa: E741  (the paper's L and l)
        for policy in STRATEGIES:
            for i, j in GRID:
                for seed in range(trials):
                    yield Trial(f"{policy}/{obj}/{i},{j}/{seed}", policy, obj, seed,
                                setup=SoftSetup(center_error_m=(i * l / 6, j * L / 6), cell=(i, j)))


def _givers(trials: int) -> Iterator[Trial]:
    for condition, changes in GIVERS.items():
        for obj in EXP2_OBJECTS:
            for policy in STRATEGIES:
                for seed in range(trials):
                    yield Trial(f"{policy}/{obj}/{condition}/{seed}", policy, obj, seed, condition=condition,
                                setup=SoftSetup(giver_changes=changes))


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
        lines.append(f"| {r} | " + " | ".join(success_cell(by[(r, p)]) for p in STRATEGIES) + " |")
    return lines


def _table_exp1(outcomes: list[EpisodeOutcome]) -> list[str]:
    lines = _per_strategy(outcomes, "object", "object", EXP1_OBJECTS)
    overall = {p: [o for o in outcomes if o.policy == p] for p in STRATEGIES}
    lines.append(f"| **overall** | {success_cell(overall[STRATEGIES[0]])} | {success_cell(overall[STRATEGIES[1]])} |")
    lines.append(f"| seed (published) | {100 * SEED_EXP1[STRATEGIES[0]]:.1f} % | {100 * SEED_EXP1[STRATEGIES[1]]:.1f} % |")
    return lines


def _table_exp2(outcomes: list[EpisodeOutcome]) -> list[str]:
    by = _by(outcomes, lambda o: (o.metrics.get("object"), o.policy))
    lines = ["| object | strategy | measured | seed (published) |", "|---|---|---|---|"]
    for obj in EXP2_OBJECTS:
        for p in STRATEGIES:
            lines.append(f"| {obj} | {p} | {success_cell(by[(obj, p)])} | {100 * SEED_EXP2[(obj, p)]:.0f} % |")
    return lines


def _table_givers(outcomes: list[EpisodeOutcome]) -> list[str]:
    return _per_strategy(outcomes, "giver", "condition", GIVERS)


def _policy(trial: Trial):
    setup = trial.setup or SoftSetup()
    entry = with_center_error(POLICIES.get(trial.policy), setup.center_error_m)
    config = replace(entry.default_config(), segmenter=trial.segmenter)
    return lambda: entry.build(config, overrides=trial.overrides)


def run_soft_trial(trial: Trial, max_sim_s: float = 25.0) -> EpisodeOutcome:
    """One trial on the soft seed's scene with its strategies."""
    setup = trial.setup or SoftSetup()
    config = compose(SCENE, object=trial.object, effector=trial.effector or None)
    if setup.giver_changes:
        config = replace(config, giver=replace(cast(GiverConfig, config.giver), **setup.giver_changes))  # the scene has a giver
    outcome = run_trial_episode(trial, SCENE, config, _policy(trial), max_sim_s)
    return trial_outcome(outcome, trial, center_error_m=list(setup.center_error_m),
                         cell=list(setup.cell) if setup.cell else None, condition=trial.condition,
                         segmenter=trial.segmenter, effector=config.effector, settings=list(trial.overrides))


def check_soft_effector(effector: str) -> None:
    """`--effector`: a registered soft hand in place of the scene's."""
    from handoverkit.sim.effectors import EFFECTORS, EffectorKind

    if EFFECTORS.get(effector).kind is not EffectorKind.SOFT:
        soft = [e for e in EFFECTORS.names() if EFFECTORS.get(e).kind is EffectorKind.SOFT]
        raise ConfigError(f"{effector} is not a soft hand; the soft experiments take one of: {', '.join(soft)}")


def _draw_grid(fig, axes, outcomes: list[EpisodeOutcome]) -> None:
    """soft-2: per strategy and object, each cell of the error grid by how many of its attempts succeeded."""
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


def _bars(groups: tuple[str, ...], metric: str) -> Figure:
    """soft-1, soft-givers: the success rate per group (`metrics[metric]`: the object, the giver) and strategy."""
    def draw(fig, ax, outcomes: list[EpisodeOutcome]) -> None:
        for k, p in enumerate(STRATEGIES):
            rates = []
            for g in groups:
                sel = [o for o in outcomes if o.policy == p and o.metrics.get(metric) == g]
                rates.append(success_pct(sel))
            ax.bar([x + 0.4 * k for x in range(len(groups))], rates, width=0.4, label=p)
        ax.set_xticks([x + 0.2 for x in range(len(groups))], groups, rotation=45, ha="right", fontsize=7)
        ax.set_ylabel("grasp success (%)")
        ax.set_ylim(0, 100)
        ax.legend(fontsize=7)
    return report_figure(draw, figsize=(max(6, 0.6 * len(groups)), 3.5))


def _register(name: str, summary: str, trials, default_trials: int, table, figure: Figure) -> None:
    register_experiment(Experiment(name, summary, trials, default_trials, table, figure, run=run_soft_trial,
                                   settable=STRATEGIES, check_effector=check_soft_effector))


_register("soft-1", "soft seed, Experiment 1: 15 objects, both strategies", _exp1, 10, _table_exp1,
          _bars(EXP1_OBJECTS, "object"))
_register("soft-2", "soft seed, Experiment 2: box-centre error grid on 3 objects", _exp2, 2, _table_exp2,
          report_figure(_draw_grid, len(STRATEGIES), len(EXP2_OBJECTS), figsize=(3 * len(EXP2_OBJECTS), 6),
                        squeeze=False))
_register("soft-givers", "in place of the soft seed's user study: givers who tilt, roll, drift, move", _givers, 3,
          _table_givers, _bars(tuple(GIVERS), "condition"))

__all__ = ["EXP1_OBJECTS", "EXP2_OBJECTS", "GIVERS", "GRID", "SCENE", "SEED_EXP1", "SEED_EXP2", "STRATEGIES",
           "SoftSetup", "check_soft_effector", "run_soft_trial"]
