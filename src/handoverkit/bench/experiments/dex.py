"""The dexterous seed's handover test (002, Sec. VII-E, Table II) as `handoverkit experiment dex-1`:
the 15 novel objects (sim/procedural_objects.py `novel_objects`, never drawn for training), each
handed over N times (the seed: 20) from the frontal and from the lateral position by the
`dexterous-ahg` pipeline on the two-camera UR5e scenes; the giver's pose varies by seed
(bench/episode.py `jitter_giver`: +-3-4 cm, +-10 deg roll, +-8 deg pitch).

Per object and position the report gives the success rate, the time to the handover (simulated
seconds from the start to the sensed release, successes only) and the attempts (approaches per
episode, the seed's count: a failed try is tried again up to `spine.max_attempts`, default 3; 0 when
no approach started), beside the seed's 83 % (frontal) and 84 % (lateral).

The novel objects are registered as scene objects under their `novel-*` names when a trial runs
(not on import: the object registry's own tests expect only the built-in objects). Each is held
with the first of the giver's holds it fits at the start (multi-finger, pinch, open palm: a large
flat object cannot be gripped by the giver's fingertips without intersecting them); the hold used
is recorded with each trial.
"""
from __future__ import annotations

from collections import defaultdict
from dataclasses import replace

import numpy as np

from handoverkit.bench.experiments.base import Experiment, Trial, run_trial_episode, trial_outcome
from handoverkit.bench.experiments.figures import report_figure
from handoverkit.bench.experiments.registry import register_experiment
from handoverkit.bench.policies import POLICIES
from handoverkit.bench.rates import count_cell, spread_cell, statuses_cell, success_pct, successes
from handoverkit.core.errors import SceneError
from handoverkit.core.outcomes import EpisodeOutcome, EpisodeStatus
from handoverkit.sim.config import SceneConfig
from handoverkit.sim.objects import OBJECTS
from handoverkit.sim.procedural_objects import novel_objects
from handoverkit.sim.scene import build_scene
from handoverkit.sim.scenes import compose

POLICY = "dexterous-ahg"
SCENES_BY_POSITION = {"frontal": "dexterous-ur5e-tennis-ball", "lateral": "dexterous-ur5e-lateral-tennis-ball"}
HOLDS = ("multi-finger", "pinch", "open-palm")
SEED_TABLE2 = {"frontal": 0.83, "lateral": 0.84}  # the seed's overall success rates (15 objects x 20)


def register_novel_objects() -> tuple[str, ...]:
    """The 15 novel objects' names, registered as scene objects if they are not yet."""
    names = []
    for model in novel_objects():
        if model.name not in OBJECTS:
            OBJECTS.add(model.name, model)
        names.append(model.name)
    return tuple(names)


NOVEL = tuple(model.name for model in novel_objects())  # registered only when a trial runs


def hold_for(obj: str, position: str) -> str | None:
    """The first giver hold the object fits at the start of the scene, None if none does."""
    register_novel_objects()
    for hold in HOLDS:
        try:
            build_scene(compose(SCENES_BY_POSITION[position], object=obj, hold=hold))
        except SceneError:
            continue
        return hold
    return None


def _trials(n: int):
    for obj in NOVEL:
        for position in SCENES_BY_POSITION:
            for seed in range(n):
                yield Trial(f"{POLICY}/{obj}/{position}/{seed}", POLICY, obj, seed, condition=position)


def trial_scene(obj: str, position: str) -> tuple[SceneConfig, str]:
    """The scene of a delivery of `obj` from `position`, and the giver's hold. On the open palm an
    object that would stand on end lies on its largest face instead: the box and the book stood on
    end fell off the palm before the robot moved (every seed's offer failed the offer check,
    bench/offers.py)."""
    hold = hold_for(obj, position)  # registers the novel objects in this (worker) process
    if hold is None:
        raise SceneError(f"{obj} fits none of the giver's holds ({', '.join(HOLDS)}) at the {position} position")
    config = compose(SCENES_BY_POSITION[position], object=obj, hold=hold)
    size = OBJECTS.get(obj).size_m
    if config.giver is not None and hold == "open-palm" and size[2] > min(size):  # it would stand on end
        config = replace(config, giver=replace(config.giver, lay_flat=True))
    return config, hold


def run_dex_trial(trial: Trial, max_sim_s: float) -> EpisodeOutcome:
    position = trial.condition
    config, hold = trial_scene(trial.object, position)
    entry = POLICIES.get(trial.policy)
    outcome = run_trial_episode(trial, SCENES_BY_POSITION[position], config,
                                lambda: entry.build(overrides=trial.overrides), max(max_sim_s, 30.0))
    attempts = sum(e == "approach" for _, e in outcome.events)  # the seed's count: approaches per delivery
    return trial_outcome(outcome, trial, position=position, hold=hold, time_to_handover_s=release_sensed_s(outcome),
                         attempts=attempts, settings=list(trial.overrides))


def release_sensed_s(outcome: EpisodeOutcome) -> float | None:
    """The simulated time the robot sensed the giver's release (the seed's time to the handover), or None."""
    return next((t for t, e in outcome.events if e == "release sensed"), None)


def _cell(sel: list[EpisodeOutcome]) -> str:
    if not sel:
        return "- | - | -"
    attempts = np.mean([o.metrics.get("attempts", 0) for o in sel])
    return f"{count_cell(successes(sel), len(sel))} | {spread_cell(handover_times(sel))} | {attempts:.2f}"


def handover_times(outcomes: list[EpisodeOutcome]) -> list[float]:
    """The successes' times to the handover (`metrics["time_to_handover_s"]`), where recorded."""
    return [float(o.metrics["time_to_handover_s"]) for o in outcomes
            if o.status is EpisodeStatus.SUCCESS and o.metrics.get("time_to_handover_s") is not None]


def table(outcomes: list[EpisodeOutcome]) -> list[str]:
    by: defaultdict[tuple[str, str], list[EpisodeOutcome]] = defaultdict(list)
    for o in outcomes:
        by[(o.metrics.get("object", ""), o.metrics.get("position", ""))].append(o)
    lines = ["| object | frontal: success | time (s) | attempts | lateral: success | time (s) | attempts |",
             "|---|---|---|---|---|---|---|"]
    for obj in NOVEL:
        lines.append(f"| {obj} | {_cell(by[(obj, 'frontal')])} | {_cell(by[(obj, 'lateral')])} |")
    overall = [_cell([o for o in outcomes if o.metrics.get("position") == p]) for p in SCENES_BY_POSITION]
    lines.append(f"| **overall** | {overall[0]} | {overall[1]} |")
    lines.append(f"| seed, Table II (15 x 20) | {100 * SEED_TABLE2['frontal']:.0f} % | 18.2-19.5 | 1.26-1.94 | "
                 f"{100 * SEED_TABLE2['lateral']:.0f} % | 19.5-21.2 | 1.26-1.94 |")
    lines += ["", "Statuses: " + statuses_cell(outcomes)]
    fell = [o for o in outcomes if o.status is EpisodeStatus.OBJECT_DROP and not o.metrics.get("attempts")]
    if fell:  # the giver's hold, not the robot: no approach had begun
        lines.append(f"Of the drops, {len(fell)} fell before the robot's first approach (the simulated giver's offer did "
                     f"not hold: {', '.join(sorted({str(o.metrics.get('object', '')) for o in fell}))}).")
    return lines


def _draw(fig, ax, outcomes: list[EpisodeOutcome]) -> None:
    for k, position in enumerate(SCENES_BY_POSITION):
        sel = [o for o in outcomes if o.metrics.get("position") == position]
        rate = success_pct(sel)
        ax.bar(k, rate, width=0.5, color="tab:blue", label="measured" if k == 0 else None)
        ax.scatter([k], [100 * SEED_TABLE2[position]], marker="_", s=600, c="k", label="seed, Table II" if k == 0 else None)
    ax.set_xticks(range(len(SCENES_BY_POSITION)), list(SCENES_BY_POSITION))
    ax.set_ylabel("% success")
    ax.set_ylim(0, 105)
    ax.legend(fontsize=7)


figure = report_figure(_draw, figsize=(4, 3))


register_experiment(Experiment("dex-1", "dexterous seed, Table II: 15 novel objects x frontal / lateral by dexterous-ahg",
                               _trials, 20, table, figure, run=run_dex_trial, settable=(POLICY,)))

__all__ = ["HOLDS", "NOVEL", "SCENES_BY_POSITION", "handover_times", "hold_for", "register_novel_objects",
           "release_sensed_s", "run_dex_trial", "trial_scene"]
