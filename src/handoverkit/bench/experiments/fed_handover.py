"""The parallel-jaw seed's handover user study (001, Sec. IV-D) as `handoverkit experiment fed-handover`.

The seed: 12 participants x 16 objects (YCB objects and six boxes graspable from one side only)
x FPP and MV modes x 2 handovers each, holds chosen by the participant (pinch, several fingers,
open palm), held anywhere, at any direction and orientation; FPP 96.5 % in 48.2 s, MV 86.9 % in
24.8 s, hand-in mode in 29.9 % / 25.7 % of the trials, no finger pinched in all 768.

Here a simulated giver stands in for the participants: 16 objects x two holds in the fingers
(pinch, several fingers; the boxes and the clamps held by one end) x both modes x N trials (the
seed's 2 per participant), each trial with a seeded offer (place, roll and pitch of the hand) so
that some targets fall outside the arm's reach and need the hand-in mode. Per mode
the report gives success, the time to completion (simulated seconds from the start to the end of
the episode, as the seed's stopwatch), the hand-in share and its success, and "no finger
pinched" (the judge's largest contact force on the giver under `PINCH_FORCE_N`).
"""
from __future__ import annotations

from collections import defaultdict
from dataclasses import asdict, dataclass, replace
from functools import partial
from typing import cast

import numpy as np

from handoverkit.bench.experiments.base import Experiment, Trial, run_trial_episode, trial_outcome
from handoverkit.bench.experiments.figures import report_figure
from handoverkit.bench.experiments.registry import register_experiment
from handoverkit.bench.policies import POLICIES
from handoverkit.bench.rates import count_cell, success_pct, successes
from handoverkit.bench.suite import OPEN_PALM_ONLY
from handoverkit.core.errors import SceneError
from handoverkit.core.outcomes import EpisodeOutcome, EpisodeStatus
from handoverkit.sim.config import GiverConfig
from handoverkit.sim.scenes import compose

_pct = partial(count_cell, digits=1)  # this report's shares, with one decimal

SCENE = "pinch-banana"  # the parallel-jaw arm with its wrist and two scene cameras
MODES = ("fed-hanet-fpp", "fed-hanet-mv")
# The bench's ground-truth grasp on the same offers: the upper bound of what the arm, gripper and
# spine can do here, so that a low rate can be told apart as the network's or the system's.
METHODS = (*MODES, "oracle-parallel-jaw")
EVERYDAY = ("banana", "tennis-ball", "marker", "box", "orange", "bottle", "mug", "lime", "foam-brick", "clamps")
ONE_SIDE = ("side-box-long", "side-box-flat", "side-box-tall", "side-box-thin", "side-box-wide", "side-box-slim")
OBJECTS = EVERYDAY + ONE_SIDE
# The seed's participants also balanced objects on an open palm. The simulated palm cannot resist
# a closing jaw as a person's does (the oracle took 4 of 32 open-palm offers, the boxes none), so
# here every object is held in the fingers, which keep holding until the robot has it.
HOLDS = ("pinch", "multi-finger")
# Objects too wide for the fingertips (bench/suite.py's open-palm-only ones: the one-side boxes and
# the clamps) are held by one end, their thin side between thumb and fingers (GiverConfig.lay_flat).
HELD_BY_ONE_END = OPEN_PALM_ONLY


# The participants let go when they felt the robot pull (the seed's robot heads home once its jaws
# close); the seed gives no force, a light tug is taken here.
RELEASE_PULL_N = 2.0
REDRAWS = 5  # offers drawn again when the hold cannot make one; both modes redraw the same way
# Sec. IV-D: success (mean over participants) and time to completion, hand-in share and its success.
SEED = {"fed-hanet-fpp": {"success": 0.965, "time_s": 48.2, "hand_in": 0.299, "hand_in_success": 0.963},
        "fed-hanet-mv": {"success": 0.869, "time_s": 24.8, "hand_in": 0.257, "hand_in_success": 0.983}}


@dataclass(frozen=True)
class Offer:
    """A trial's own settings (`Trial.setup`): the giver's offer, as GiverConfig fields."""

    object_position_m: tuple[float, float, float]  # where the object is held, world frame
    roll_deg: float  # the hand's roll
    pitch_deg: float  # the hand's pitch


def offer(seed: int, attempt: int = 0) -> Offer:
    """The seeded offer of one trial: where the object is held and how the hand is turned.

    The seed did not ask its participants to hold the object in a zone; the range here reaches past
    the arm's 0.5-0.6 m from home at its far corners, so some trials need the hand-in mode. An
    offer that a hold cannot make (the object would sit inside a finger) is drawn again
    (`attempt`), as a participant would shift the grip."""
    rng = np.random.default_rng([11, seed, attempt])
    return Offer(object_position_m=(round(float(rng.uniform(0.45, 0.68)), 3), round(float(rng.uniform(-0.15, 0.15)), 3),
                                    round(float(rng.uniform(0.95, 1.15)), 3)),
                 roll_deg=round(float(rng.uniform(-45, 45)), 1), pitch_deg=round(float(rng.uniform(-20, 20)), 1))


def _trials(n: int):
    for obj in OBJECTS:
        for hold in HOLDS:
            for policy in METHODS:
                for k in range(n):
                    seed = 1000 * OBJECTS.index(obj) + 10 * HOLDS.index(hold) + k  # every method sees the same offer
                    yield Trial(f"{policy}/{obj}/{hold}/{k}", policy, obj, seed, condition=hold, setup=offer(seed))


def used_hand_in(outcome: EpisodeOutcome) -> bool:
    return any("hand_in" in str(name) for _, name in outcome.events)


def run_fed_trial(trial: Trial, max_sim_s: float) -> EpisodeOutcome:
    from handoverkit.pipelines.fed_hanet.report import finger_pinch_report

    base = compose(SCENE, object=trial.object, hold=trial.condition)
    entry = POLICIES.get(trial.policy)
    the_offer: Offer = trial.setup
    for attempt in range(1, REDRAWS + 2):
        config = replace(base, giver=replace(cast(GiverConfig, base.giver), **asdict(the_offer),
                                             lay_flat=trial.object in HELD_BY_ONE_END, release_pull_n=RELEASE_PULL_N))
        try:
            outcome = run_trial_episode(trial, SCENE, config, lambda: entry.build(overrides=trial.overrides),
                                        max(max_sim_s, 40.0))
            break
        except SceneError:
            if attempt > REDRAWS:
                raise
            the_offer = offer(trial.seed, attempt)
    return trial_outcome(outcome, trial, object=trial.object, hold=trial.condition, offer=asdict(the_offer),
                         offer_redraws=attempt - 1, hand_in=used_hand_in(outcome), settings=list(trial.overrides),
                         **finger_pinch_report(outcome))


def _ok(o: EpisodeOutcome) -> bool:
    return o.status is EpisodeStatus.SUCCESS


def table(outcomes: list[EpisodeOutcome]) -> list[str]:
    lines = ["| mode | success | seed | time to completion (mean s, sim) | seed | hand-in share | seed | "
             "hand-in success | seed | no finger pinched |", "|---" * 10 + "|"]
    for m in METHODS:
        sel = [o for o in outcomes if o.policy == m]
        hin = [o for o in sel if o.metrics.get("hand_in")]
        times = [o.timings.sim_time_s for o in sel if _ok(o)]
        s = {k: f"{100 * v:.1f} %" if k != "time_s" else f"{v}" for k, v in SEED[m].items()} if m in SEED else {}
        lines.append(f"| {m} | {_pct(successes(sel), len(sel))} | {s.get('success', '-')} | "
                     f"{np.mean(times) if times else float('nan'):.1f} | {s.get('time_s', '-')} | {_pct(len(hin), len(sel))} | "
                     f"{s.get('hand_in', '-')} | {_pct(successes(hin), len(hin))} | {s.get('hand_in_success', '-')} | "
                     f"{_pct(sum(bool(o.metrics.get('no_finger_pinched')) for o in sel), len(sel))} |")
    lines += ["", "Per object and hold (success; the one-side boxes last):", "",
              "| object | " + " | ".join(METHODS) + " |", "|---" * (len(METHODS) + 1) + "|"]
    by: defaultdict[tuple[str, str], list[EpisodeOutcome]] = defaultdict(list)
    for o in outcomes:
        by[(o.metrics.get("object", ""), o.policy)].append(o)
        by[("hold:" + str(o.metrics.get("hold", "")), o.policy)].append(o)
    for key in (*OBJECTS, *(f"hold:{h}" for h in HOLDS)):
        if any(by[(key, m)] for m in METHODS):
            lines.append(f"| {key} | " + " | ".join(_pct(successes(by[(key, m)]), len(by[(key, m)]))
                                                   for m in METHODS) + " |")
    for label, group in (("everyday objects", EVERYDAY), ("one-side boxes", ONE_SIDE)):
        cells = [_pct(successes(o for o in outcomes if o.policy == m and o.metrics.get("object") in group),
                      sum(o.policy == m and o.metrics.get("object") in group for o in outcomes)) for m in METHODS]
        lines.append(f"| **{label}** | " + " | ".join(cells) + " |")
    return lines


def _draw(fig, axes, outcomes: list[EpisodeOutcome]) -> None:
    for k, m in enumerate(MODES):
        sel = [o for o in outcomes if o.policy == m]
        rate = success_pct(sel)
        times = [o.timings.sim_time_s for o in sel if _ok(o)]
        axes[0].bar(k, rate, color="tab:blue", label="here" if k == 0 else None)
        axes[0].scatter([k], [100 * SEED[m]["success"]], marker="_", s=600, c="k", label="seed" if k == 0 else None)
        axes[1].bar(k, float(np.mean(times)) if times else 0.0, color="tab:orange")
        axes[1].scatter([k], [SEED[m]["time_s"]], marker="_", s=600, c="k")
    axes[0].set_ylabel("success (%)")
    axes[0].set_ylim(0, 105)
    axes[0].legend(fontsize=7, loc="lower left")
    axes[1].set_ylabel("time to completion (s)")
    for ax in axes:
        ax.set_xticks(range(len(MODES)), ["FPP", "MV"])


figure = report_figure(_draw, 1, 2, figsize=(8, 3.2))


register_experiment(Experiment("fed-handover", "parallel-jaw seed, Sec. IV: 16 objects x holds x FPP / MV (and the oracle) handovers",
                               _trials, 2, table, figure, run=run_fed_trial, settable=MODES))

__all__ = ["HOLDS", "METHODS", "OBJECTS", "Offer", "offer", "run_fed_trial", "used_hand_in"]
