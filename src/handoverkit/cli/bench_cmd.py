"""`handoverkit bench`: every registered pipeline on a versioned suite of scenes, with a leaderboard."""
from __future__ import annotations

import argparse
import json
from pathlib import Path

from handoverkit.cli.backend_args import add_backend_args
from handoverkit.cli.scene_options import add_scene_options, giver_motion, part_swaps


def cmd_faults(args: argparse.Namespace) -> int:
    from handoverkit.bench.batch import WorkerDied, note, run_batch
    from handoverkit.bench.fault_suite import KILL, append_record, plan_faults, read_records, run_fault_job, table
    from handoverkit.core.errors import ConfigError

    out = Path(args.out or "runs/bench/faults")
    results = out / "faults.jsonl"
    if results.exists() and not args.resume:
        raise ConfigError(f"{results} exists: add --resume to finish it, or choose another --out")
    pipelines = [p for p in (args.pipelines or "").split(",") if p] or None
    faults = [f for f in (args.fault or "").split(",") if f] or None
    jobs = plan_faults(pipelines, faults, seeds=args.seeds or 10, max_sim_s=args.max_sim_s, out=out)
    done = {r["key"] for r in read_records(results)}
    todo = [j for j in jobs if j.key not in done]
    print(f"bench --faults: {len(jobs)} episodes, {len(jobs) - len(todo)} already in {results}")
    if args.list:
        for j in todo:
            print(f"  {j.key}")
        return 0
    out.mkdir(parents=True, exist_ok=True)
    # The killed worker needs a process of its own (workers=2 always spawns): run it, report the
    # death, then finish what it left, as `--resume` would.
    batches = [([j for j in todo if j.fault != KILL], args.jobs), ([j for j in todo if j.fault == KILL], 2)]
    for batch, workers in batches:
        for attempt in range(2):
            left = [j for j in batch if j.key not in {r["key"] for r in read_records(results)}]
            try:
                for record in run_batch(run_fault_job, left, workers=workers, desc="bench --faults"):
                    append_record(results, record)
                    note(f"{record['key']}: {record['status']}")
                break
            except WorkerDied as exc:
                with (out / "worker_events.jsonl").open("a") as f:
                    f.write(json.dumps({"event": "worker_died", "jobs_left": [j.key for j in left], "message": str(exc)}) + "\n")
                note(f"reported: {exc}")
                if attempt == 1:
                    raise
    lines = table(read_records(results))
    report = out / "faults.md"
    report.write_text("\n".join(["# handoverkit bench --faults", "", *lines, ""]))
    print("\n".join(lines))
    print(f"report: {report}")
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    from handoverkit.core.errors import ConfigError

    parts = part_swaps(args)
    if args.faults:
        if args.set or args.giver or parts:
            raise ConfigError("--set, --giver and the scene parts (--arm, --effector, ...) change the benchmark's "
                              "episodes, not the fault suite's (--faults)")
        return cmd_faults(args)
    from handoverkit.bench.batch import note, run_batch
    from handoverkit.bench.benchmark import finished, job_key, parts_given, plan_bench, settings_suffix, stamp
    from handoverkit.bench.episode import run_job
    from handoverkit.bench.leaderboard import write_leaderboard
    from handoverkit.core.outcomes import append_outcome

    pipelines = [p for p in (args.pipelines or "").split(",") if p] or None
    settings, swapped = tuple(args.set), parts_given(parts)
    plan = plan_bench(args.suite, pipelines, seeds=args.seeds or 2, max_sim_s=args.max_sim_s, settings=settings,
                      giver_motion=giver_motion(args), parts=parts)
    giver_suffix = f"_giver-{Path(args.giver).stem}" if args.giver else ""
    out = Path(args.out or f"runs/bench/{args.suite}{settings_suffix(settings)}{settings_suffix(swapped)}{giver_suffix}")
    results = out / "episodes.jsonl"
    if results.exists() and not args.resume:
        raise ConfigError(f"{results} exists: add --resume to finish it, or choose another --out")
    for reason in plan.skipped:
        print(f"skipped: {reason}")
    for line in plan.notes:
        print(f"note: {line}")
    _, done = finished(results, args.suite, warn=lambda m: note(f"warning: {m}; skipped"), settings=settings,
                       parts=swapped)
    todo = [j for j in plan.jobs if job_key(j.spec.scene_name, j.policy, j.spec.seed) not in done]
    print(f"bench {args.suite}: {len(plan.jobs)} episodes, {len(plan.jobs) - len(todo)} already in {results}")
    if args.list:
        for j in todo:  # the suite's scene key names its own parts: the parts this episode has in their place
            print(f"  {j.policy} {j.spec.scene_name} seed {j.spec.seed}{_parts_of(j.spec.scene, swapped)}")
        return 0
    scene_of = {job_key(j.spec.scene_name, j.policy, j.spec.seed): j.spec.scene for j in todo}
    for outcome in run_batch(run_job, todo, workers=args.jobs, desc=f"bench {args.suite}", backend=args.backend,
                             address=args.address):
        append_outcome(results, stamp(outcome, args.suite, settings, swapped))
        scene = scene_of.get(job_key(outcome.scene, outcome.policy, outcome.seed))
        note(f"{outcome.episode_id}: {outcome.status.value}{_parts_of(scene, swapped) if scene is not None else ''}")
    outcomes, _ = finished(results, args.suite, settings=settings, parts=swapped)
    # the suite's scene names name their own parts: the title says what every episode had instead
    given = [f"{k} {v}" for k, v in parts.items()] + ([f"giver {Path(args.giver).stem}"] if args.giver else [])
    title = (f"handoverkit bench, suite {args.suite}" + (f", with {', '.join(given)}" if given else "")
             + "".join(f", --set {kv}" for kv in settings))
    report = write_leaderboard(outcomes, out, title)
    print(report.read_text().split("\n\n", 2)[2].split("\n\nOther")[0])
    print(f"leaderboard: {report} (and leaderboard.csv, leaderboard.png)")
    return 0


def _parts_of(scene, swapped: tuple[str, ...]) -> str:
    """' (object tube, hold pinch)': what an episode has of the swapped parts (a robot-to-human
    scene keeps its own hold and presentation: it has none)."""
    from handoverkit.sim.scenes import part_names

    names = part_names(scene)
    have = [f"{part} {names[part]}" for part in (p.split("=", 1)[0] for p in swapped) if names[part] is not None]
    return f" ({', '.join(have)})" if have else ""


def add_bench_parser(sub: argparse._SubParsersAction) -> None:
    from handoverkit.bench.suite import SUITES
    from handoverkit.sim.arms import ARMS

    p = sub.add_parser("bench", help="every registered pipeline on a fixed suite of scenes: a leaderboard",
                       description=__doc__)
    p.add_argument("--suite", default="smoke", choices=SUITES.names(),
                   help="v1: 155 scenes (objects x holds x giver poses, both directions); v2: v1 with only the offers "
                        "that hold (seeds per scene from bench/suite_offers.json); smoke: 5 (default)")
    p.add_argument("--pipelines", help="comma-separated names (default every registered pipeline; "
                                      "baselines such as oracle-parallel-jaw may be named)")
    p.add_argument("--seeds", type=int, help="seeds per scene (default 2; with --faults 10)")
    p.add_argument("--faults", action="store_true",
                   help="the fault-injection suite: every pipeline under every fault (sensors, planner, giver, object, "
                        "a killed worker), with the pass rule checked per episode")
    p.add_argument("--fault", help="with --faults: comma-separated fault names (default all)")
    p.add_argument("--max-sim-s", type=float, default=30.0,
                   help="time limit per episode, simulated seconds (default 30; robot-to-human at least 40)")
    add_scene_options(p, scene=None, settings="pipelines", helps={
        "set": "a setting of every benchmarked pipeline whose config has FIELD, or of PIPELINE only (repeatable), e.g. "
               "--set r2h-observation:orientations=FILE; checked before any episode; the default output folder is "
               "named after it",
        "giver": "every human-to-robot scene's giver follows this recorded motion (`handoverkit giver from-video`); "
                 "the default output folder is named after it",
        "arm": "swap the arm of every suite scene (" + ", ".join(ARMS.names()) + "); the default output folder is "
               "named after each swapped part",
        "effector": "swap the end-effector of the suite scenes whose end-effector is of its kind (soft-hand-19 for "
                    "soft-hand; the others keep theirs)",
        "object": "swap the object of every suite scene",
        "hold": "swap the giver's hold in every human-to-robot scene (robot-to-human ones have no giver)",
        "presentation": "where the giver offers, in every human-to-robot scene (frontal, lateral)"})
    p.add_argument("--out", help="output folder (default runs/bench/SUITE, plus the --set settings, swapped parts and "
                                 "--giver)")
    p.add_argument("--resume", action="store_true", help="finish the episodes missing from --out's results")
    p.add_argument("--list", action="store_true", help="print the episodes that would run, run nothing")
    p.add_argument("--jobs", type=int, default=1, help="episodes in parallel (default 1)")
    add_backend_args(p)
    p.set_defaults(func=cmd_bench)


__all__ = ["add_bench_parser"]
