"""The dexterous seed's system ablation (002, Sec. VII-F, Table IV) and grasp-planner comparison
(Sec. VII-G, Table V) as `handoverkit experiment dex-ablation` and `dex-compare`: the novel objects
of dex-1 (bench/experiments/dex.py) handed over N times (the seed: 6) from the frontal position by
variants of the `dexterous-ahg` pipeline, everything else unchanged.

dex-ablation rows (DexterousAhgConfig changes):
  full        both cameras, AHG-Net, five taxonomies, RRT-Connect (the reference)
  low-camera  the low-precision camera only: its frame replaces the high camera's for the object
              points (the seed's Azure-Kinect-only set-up)
  3-tax       the grasps of parallel-extension, pen-pinch and precision-sphere only: the seed's
              AHG-Net (3-tax) drops palmar-pinch and large-wrap, which behave like pen-pinch and
              precision-sphere in some cases; the seed retrains, here the five-taxonomy net's
              candidates are restricted (the question asked is the same: do the two extra
              taxonomies add successes)
  w-noise     AHG-Net trained on noisy clouds (`model=ahg-small-noise`: ahg-small's data with the
              points jittered by 2 mm, scripts/train_ahg.py --preset noise)
  low-camera-w-noise  both changes: the seed's best Kinect-only row
  rrt-star    RRT* in place of RRT-Connect (`joint_planner=rrt-star`, OMPL's RRTstar through
              Robot.plan_joint_path's `algorithm`)
dex-compare rows: AHG-Net (`planner=ahg`; also with the weights trained on simulated grasps,
`ahg-sim` and `ahg-sim200`) against the analytic planner (`planner=analytic`,
grasping/dex_analytic.py) and a small DVGG-like conditional VAE (`planner=cvae`, grasping/dex_cvae.py:
no point completion; the seed's DVGG row); the seed's HGC-Net has no counterpart here.

A smaller run than the CLI's (a subset of the objects): `python -c "from
handoverkit.bench.experiments.dex_ablation import main; main()" dex-ablation --objects novel-apple,novel-can
--trials 1`.
"""
from __future__ import annotations

import argparse
from collections import defaultdict
from dataclasses import replace
from pathlib import Path
from typing import Any

from handoverkit.bench.experiments import dex
from handoverkit.bench.experiments.base import Experiment, Trial, run_trial_episode, trial_outcome
from handoverkit.bench.experiments.registry import register_experiment
from handoverkit.bench.policies import POLICIES
from handoverkit.bench.provenance import note_run_start
from handoverkit.bench.rates import count_cell, spread_cell, statuses_cell, successes
from handoverkit.core.errors import ConfigError
from handoverkit.core.outcomes import EpisodeOutcome

POLICY = "dexterous-ahg"
POSITION = "frontal"  # the seed's ablation and comparison: frontal deliveries only
THREE_TAX = ("parallel-extension", "pen-pinch", "precision-sphere")
# Every row starts from the pipeline's defaults with these weights: ahg-small, whose training data
# the noise-trained ahg-small-noise shares (the w-noise rows then differ from `full` by the noise
# alone), and which these tables were first measured with. The pipeline's default is ahg-sim.
BASE_CHANGES: dict[str, Any] = {"model": "ahg-small"}
# name -> (DexterousAhgConfig changes, or None when it cannot run here, why; the seed's success, time)
ABLATION: dict[str, tuple[dict[str, Any] | None, str, float, float]] = {
    "full": ({}, "both cameras, AHG-Net, 5 taxonomies, RRT-Connect", 0.8333, 19.42),
    "low-camera": ({"object_cloud": "low"}, "low-precision camera only", 0.6444, 19.82),
    "3-tax": ({"taxonomies": THREE_TAX}, "3 taxonomies (no palmar-pinch, large-wrap)", 0.7222, 19.22),
    "w-noise": ({"model": "ahg-small-noise"}, "AHG-Net trained with noise (ahg-small-noise)", 0.8222, 19.66),
    "low-camera-w-noise": ({"object_cloud": "low", "model": "ahg-small-noise"},
                           "low-precision camera only, AHG-Net trained with noise", 0.7667, 19.79),
    "rrt-star": ({"joint_planner": "rrt-star"}, "RRT* in place of RRT-Connect", 0.7000, 19.43),
}
COMPARE: dict[str, tuple[dict[str, Any] | None, str, float, float]] = {
    "ahg": ({}, "AHG-Net (the seed's method)", 0.8333, 19.42),
    "analytic": ({"planner": "analytic"}, "analytic: principal axes, approach sweep, contact score", float("nan"), float("nan")),
    "cvae": ({"planner": "cvae"}, "DVGG-like conditional VAE (grasping/dex_cvae.py, dvgg-small)", 0.2889, 19.62),
    # AHG-Net itself, trained on the simulator's hold-tested grasps instead of synthetic labels: the
    # 100-object set and the seed-sized one (200 objects, 5,000 scenes; docs/dexterous_data.md)
    "ahg-sim": ({"model": "ahg-sim"}, "AHG-Net trained on 90 simulated objects (ahg-sim)", float("nan"), float("nan")),
    "ahg-sim200": ({"model": "ahg-sim200"}, "AHG-Net trained on 200 simulated objects, 5,000 scenes (ahg-sim200)",
                   float("nan"), float("nan")),
}
SEED_HGC = (0.70, 19.86)  # the seed's HGC-Net row of Table V, which has no counterpart here


def _trials_for(rows: dict[str, tuple[dict[str, Any] | None, str, float, float]]):
    def trials(n: int):
        for variant, (changes, *_rest) in rows.items():
            if changes is None:
                continue
            for obj in dex.NOVEL:
                for seed in range(n):
                    yield Trial(f"{variant}/{obj}/{seed}", POLICY, obj, seed, condition=variant)
    return trials


def run_variant_trial(trial: Trial, max_sim_s: float) -> EpisodeOutcome:
    rows = {**ABLATION, **COMPARE}
    changes = rows[trial.condition][0]
    if changes is None:
        raise ConfigError(f"the {trial.condition} variant cannot run here: {rows[trial.condition][1]}")
    scene_config, hold = dex.trial_scene(trial.object, POSITION)
    scene = dex.SCENES_BY_POSITION[POSITION]
    entry = POLICIES.get(trial.policy)
    config = replace(entry.default_config(), **{**BASE_CHANGES, **changes})
    outcome = run_trial_episode(trial, scene, scene_config, lambda: entry.build(config), max(max_sim_s, 30.0))
    return trial_outcome(outcome, trial, variant=trial.condition, position=POSITION, hold=hold,
                         time_to_handover_s=dex.release_sensed_s(outcome))


def _with(outcomes: list[EpisodeOutcome], phase: str) -> int:
    """Episodes that reached a phase of the spine (approach: a grasp was planned; lift: it closed)."""
    return sum(any(e[1] == phase for e in o.events) for o in outcomes)


def _table_for(rows: dict[str, tuple[dict[str, Any] | None, str, float, float]], extra: list[str]):
    def table(outcomes: list[EpisodeOutcome]) -> list[str]:
        by: defaultdict[str, list[EpisodeOutcome]] = defaultdict(list)
        for o in outcomes:
            by[str(o.metrics.get("variant", ""))].append(o)
        lines = ["| variant | set-up | objects | success | time to handover (s) | approached | lifted | statuses | "
                 "seed: success | seed: time (s) |", "|---|---|---|---|---|---|---|---|---|---|"]
        for variant, (changes, what, seed_rate, seed_time) in rows.items():
            sel = by[variant]
            seed_cells = (f"{100 * seed_rate:.2f} %" if seed_rate == seed_rate else "-",
                          f"{seed_time:.2f}" if seed_time == seed_time else "-")
            if changes is None or not sel:
                lines.append(f"| {variant} | {what} | - | {'not run' if changes is None else '-'} | - | - | - | - | "
                             f"{seed_cells[0]} | {seed_cells[1]} |")
                continue
            objects = len({o.metrics.get("object") or o.metrics.get("trial", "").split("/")[1] for o in sel})
            lines.append(f"| {variant} | {what} | {objects} | {count_cell(successes(sel), len(sel))} | "
                         f"{spread_cell(dex.handover_times(sel))} | "
                         f"{_with(sel, 'approach')}/{len(sel)} | {_with(sel, 'lift')}/{len(sel)} | "
                         f"{statuses_cell(sel)} | {seed_cells[0]} | {seed_cells[1]} |")
        return lines + extra
    return table


def _no_figure(name: str, outcomes: list[EpisodeOutcome], out: Path) -> Path | None:
    return None


register_experiment(Experiment("dex-ablation", "dexterous seed, Table IV: dexterous-ahg variants (cameras, taxonomies, "
                               "planner), novel objects, frontal", _trials_for(ABLATION), 6,
                               _table_for(ABLATION, []), _no_figure, run=run_variant_trial))
register_experiment(Experiment("dex-compare", "dexterous seed, Table V: AHG-Net against an analytic grasp planner, "
                               "novel objects, frontal", _trials_for(COMPARE), 6,
                               _table_for(COMPARE, ["", f"The seed's HGC-Net row: {100 * SEED_HGC[0]:.2f} %, "
                                                    f"{SEED_HGC[1]:.2f} s (no counterpart here)."]),
                               _no_figure, run=run_variant_trial))


def main(argv: list[str] | None = None) -> int:
    """Runs one of the two experiments on the first `--objects` novel objects (the CLI runs all)."""
    from handoverkit.bench.batch import run_batch
    from handoverkit.bench.experiments.base import done_keys, record
    from handoverkit.bench.experiments.registry import EXPERIMENTS
    from handoverkit.bench.experiments.runner import write_report

    p = argparse.ArgumentParser(prog="experiment_dex_ablation")
    p.add_argument("name", choices=("dex-ablation", "dex-compare"))
    p.add_argument("--trials", type=int, default=1)
    p.add_argument("--objects", default="", help="comma-separated novel objects (default: all 15)")
    p.add_argument("--variants", default="", help="comma-separated rows (default: every runnable one)")
    p.add_argument("--out")
    p.add_argument("--jobs", type=int, default=1)
    args = p.parse_args(argv)
    objects = tuple(o for o in args.objects.split(",") if o) or dex.NOVEL
    if args.trials < 1 or not set(objects) <= set(dex.NOVEL):
        raise SystemExit(f"error: --trials must be >= 1 and --objects among {', '.join(dex.NOVEL)}")
    variants = tuple(v for v in args.variants.split(",") if v)
    trials = [replace(t, experiment=args.name) for t in EXPERIMENTS.get(args.name).trials(args.trials)
              if t.object in objects and (not variants or t.condition in variants)]
    out = Path(args.out or f"runs/experiments/{args.name}")
    results = out / "episodes.jsonl"
    done = done_keys(results)
    # Seed by seed over every variant: a run stopped early still compares the rows on equal counts.
    todo = sorted((t for t in trials if t.key not in done), key=lambda t: t.seed)
    print(f"{args.name}: {len(trials)} episodes, {len(trials) - len(todo)} already in {results}", flush=True)
    if todo:
        note_run_start(out)
    for outcome in run_batch(run_variant_trial, todo, workers=args.jobs, desc=args.name, kwargs={"max_sim_s": 30.0}):
        record(results, outcome)
        print(f"{outcome.metrics.get('trial')}: {outcome.status.value} ({outcome.reason})", flush=True)
    print(f"report: {write_report(args.name, results, out)}")
    return 0


__all__ = ["ABLATION", "COMPARE", "THREE_TAX", "main", "run_variant_trial"]
