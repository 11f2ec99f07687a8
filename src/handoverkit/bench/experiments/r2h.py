"""The affordance seed's system test (000, Sec. IV-B, Table III) and its extension to all twelve
categories, as experiments of `handoverkit experiment`:

- r2h: 6 objects (mallet, ladle, spatula, knife, bowl, mug) x N trials (the seed: 10) x the
  rule-based, observation-based and random orientation methods, and the oracle (the rule-based
  pipeline given the object's true pose and model: what perception costs); the receiver stands at a seeded
  position around the robot (0.8-0.95 m from the base, within 25 degrees of the table's axis,
  inside the laser's pass-through window) and
  the object lies at a seeded place and yaw on the table;
- r2h-all: the same for one object of each of the twelve categories.

Per object and method the report gives the handover success rate (the receiver holds the object:
statuses success and wrong_orientation) and the success rate with the correct orientation
(success), beside the seed's Table III, and the mean orientation error against the category's
rule (the handle's direction to the receiver; a container's tilt).

`--set FIELD=VALUE` reaches the methods whose config has FIELD (`orientations=FILE`: only
r2h-observation; the oracle has no settings); `PIPELINE:FIELD=VALUE` one of them.
"""
from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import asdict, dataclass, replace

import numpy as np

from handoverkit.bench.experiments.base import Experiment, Trial, run_trial_episode, trial_outcome
from handoverkit.bench.experiments.figures import report_figure
from handoverkit.bench.experiments.registry import register_experiment
from handoverkit.bench.policies import POLICIES
from handoverkit.bench.rates import count_cell, success_cell, success_pct
from handoverkit.core.outcomes import EpisodeOutcome, EpisodeStatus
from handoverkit.sim.receiver import ReceiverConfig
from handoverkit.sim.scenes import compose

SCENE = "robot-to-human-hammer"
METHODS = ("r2h-rule", "r2h-observation", "r2h-random", "oracle-r2h")  # the oracle: r2h-rule on the true pose
SEED_OBJECTS = ("mallet", "ladle", "spatula", "knife", "bowl", "mug")
ALL_OBJECTS = ("bottle", "bowl", "paper-cup", "hammer", "knife", "ladle", "mallet", "mug", "scissors", "scoop",
               "spatula", "spoon")
# Table III of the seed (60 handovers per method; the random method was in the user study only).
SEED_TABLE3 = {"r2h-rule": (0.9167, 0.75), "r2h-observation": (0.7833, 0.50)}
HANDED = (EpisodeStatus.SUCCESS, EpisodeStatus.WRONG_ORIENTATION)


@dataclass(frozen=True)
class Layout:
    """A trial's own settings (`Trial.setup`): where the receiver stands and the object lies."""

    receiver_xy_m: tuple[float, float]  # the receiver's position on the floor, world frame
    object_xy_m: tuple[float, float]  # the object's place on the table, world frame
    object_yaw_rad: float  # the object's yaw on the table


def layout(seed: int) -> Layout:
    """The seeded receiver position and object placement of one trial."""
    rng = np.random.default_rng([7, seed])
    dist, bearing = rng.uniform(0.8, 0.95), math.radians(rng.uniform(-25, 25))
    return Layout(receiver_xy_m=(round(dist * math.cos(bearing), 3), round(dist * math.sin(bearing), 3)),
                  object_xy_m=(round(float(rng.uniform(0.2, 0.3)), 3), round(float(rng.uniform(-0.28, -0.16)), 3)),
                  object_yaw_rad=round(float(rng.uniform(-math.pi, math.pi)), 3))


def _trials(objects: tuple[str, ...]):
    def make(n: int):
        for obj in objects:
            for policy in METHODS:
                for seed in range(n):
                    yield Trial(f"{policy}/{obj}/{seed}", policy, obj, seed, setup=layout(seed))
    return make


def run_r2h_trial(trial: Trial, max_sim_s: float) -> EpisodeOutcome:
    lay: Layout = trial.setup
    config = replace(compose(SCENE, object=trial.object), receiver=ReceiverConfig(position_m=lay.receiver_xy_m),
                     table_object_xy_m=lay.object_xy_m, table_object_yaw_rad=lay.object_yaw_rad)
    entry = POLICIES.get(trial.policy)
    outcome = run_trial_episode(trial, SCENE, config, lambda: entry.build(overrides=trial.overrides),
                                max(max_sim_s, 40.0))
    return trial_outcome(outcome, trial, layout=asdict(lay), settings=list(trial.overrides))


def _error(o: EpisodeOutcome) -> float | None:
    ori = (o.metrics.get("r2h") or {}).get("orientation") or {}
    return ori.get("handle_deg", ori.get("tilt_deg"))


def _table(objects: tuple[str, ...]):
    def table(outcomes: list[EpisodeOutcome]) -> list[str]:
        by: defaultdict[tuple[str, str], list[EpisodeOutcome]] = defaultdict(list)
        for o in outcomes:
            by[(o.metrics.get("object", ""), o.policy)].append(o)
        head = " | ".join(f"{m}: handed / correct" for m in METHODS)
        lines = [f"| object | {head} |", "|---" * (len(METHODS) + 1) + "|"]
        for obj in objects:
            cells = []
            for m in METHODS:
                sel = by[(obj, m)]
                cells.append(f"{count_cell(sum(o.status in HANDED for o in sel), len(sel))} / {success_cell(sel)}")
            lines.append(f"| {obj} | " + " | ".join(cells) + " |")
        cells = []
        for m in METHODS:
            sel = [o for o in outcomes if o.policy == m]
            cells.append(f"**{count_cell(sum(o.status in HANDED for o in sel), len(sel))} / {success_cell(sel)}**")
        lines.append("| **overall** | " + " | ".join(cells) + " |")
        seed = [f"{100 * SEED_TABLE3[m][0]:.2f} % / {100 * SEED_TABLE3[m][1]:.2f} %" if m in SEED_TABLE3 else "(not run)"
                for m in METHODS]
        lines.append("| seed, Table III (6 objects x 10) | " + " | ".join(seed) + " |")
        lines += ["", "Orientation error against the category's rule, at the moment the receiver took the object "
                  "(handle: degrees between the handle's direction and the direction to the receiver; "
                  "container: tilt from upright), mean over the handovers:", "",
                  "| method | mean error (deg) | handovers | time to handover (median s) | largest force on the receiver (max N) |",
                  "|---|---|---|---|---|"]
        for m in METHODS:
            sel = [o for o in outcomes if o.policy == m]
            errs = [e for e in (_error(o) for o in sel) if e is not None]
            times = [t for t in ((o.metrics.get("r2h") or {}).get("time_to_handover_s") for o in sel) if t is not None]
            force = max((o.max_human_force_n for o in sel), default=0.0)
            lines.append(f"| {m} | {np.mean(errs):.1f} | {len(errs)} | {np.median(times) if times else float('nan'):.1f} | "
                         f"{force:.1f} |" if errs else f"| {m} | - | 0 | - | {force:.1f} |")
        return lines
    return table


def _draw(fig, ax, outcomes: list[EpisodeOutcome]) -> None:
    for k, m in enumerate(METHODS):
        sel = [o for o in outcomes if o.policy == m]
        n = max(len(sel), 1)
        handed = 100 * sum(o.status in HANDED for o in sel) / n
        correct = success_pct(sel)
        ax.bar(k - 0.2, handed, width=0.4, color="tab:blue", label="handed over" if k == 0 else None)
        ax.bar(k + 0.2, correct, width=0.4, color="tab:green", label="with correct orientation" if k == 0 else None)
        if m in SEED_TABLE3:
            ax.scatter([k - 0.2, k + 0.2], [100 * v for v in SEED_TABLE3[m]], marker="_", s=400, c="k",
                       label="seed, Table III" if k == 0 else None)
    ax.set_xticks(range(len(METHODS)), METHODS)
    ax.set_ylabel("% of trials")
    ax.set_ylim(0, 105)
    ax.legend(fontsize=7, loc="lower left")


_figure = report_figure(_draw, figsize=(6, 3.2))


register_experiment(Experiment("r2h", "affordance seed, Table III: 6 objects x rule / observation / random orientation",
                               _trials(SEED_OBJECTS), 10, _table(SEED_OBJECTS), _figure, run=run_r2h_trial,
                               settable=METHODS))
register_experiment(Experiment("r2h-all", "affordance seed's system test over all twelve categories",
                               _trials(ALL_OBJECTS), 3, _table(ALL_OBJECTS), _figure, run=run_r2h_trial,
                               settable=METHODS))

__all__ = ["ALL_OBJECTS", "METHODS", "SEED_OBJECTS", "Layout", "layout", "run_r2h_trial"]
