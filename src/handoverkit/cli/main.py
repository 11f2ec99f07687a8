"""The one command line: `handoverkit <command> ...`. Errors print as one line, never a traceback."""
from __future__ import annotations

import argparse
import os
import sys
import traceback
from pathlib import Path
from typing import cast

from handoverkit.cli.backend_args import add_backend_args
from handoverkit.cli.scene_options import PLUGIN_HELP, add_scene_options, check_effector, scene_from, scene_stem
from handoverkit.core.errors import ConfigError, HandoverkitError


def cmd_scene_list(args: argparse.Namespace) -> int:
    from handoverkit.sim.arms import ARMS
    from handoverkit.sim.camera_models import CAMERA_MODELS
    from handoverkit.sim.config import HoldType
    from handoverkit.sim.effectors import EFFECTORS
    from handoverkit.sim.objects import OBJECTS
    from handoverkit.sim.scenes import SCENES

    print("scenes:")
    for name in SCENES:
        c = SCENES.get(name)
        who = f"giver {c.giver.hold.value}, {c.giver.presentation.value}" if c.giver else "receiver"
        cams = ", ".join(f"{m.name} ({m.model})" for m in c.cameras)
        print(f"  {name:28s} {c.arm} + {c.effector}, {c.object}, {who}; cameras: {cams or 'none'}")
    print("arms:          " + ", ".join(ARMS.names()))
    print("effectors:     " + ", ".join(EFFECTORS.names()))
    print("holds:         " + ", ".join(h.value for h in HoldType))
    print("camera models: " + ", ".join(CAMERA_MODELS.names()) + "  (sensor types; --camera takes a camera NAME "
          "of the scene, listed per scene above as name (model))")
    print(f"objects ({len(OBJECTS)}):")
    for name in OBJECTS:
        o = OBJECTS.get(name)
        size = " x ".join(f"{100 * v:.1f}" for v in o.size_m)
        print(f"  {name:16s} {o.category:10s} {size:>20s} cm  {1000 * o.mass_kg:6.1f} g  ({o.source})")
    return 0


def cmd_scene_render(args: argparse.Namespace) -> int:
    from handoverkit.bench.visuals import colorize_depth, colorize_entities, save_png
    from handoverkit.sim.scene import build_scene
    from handoverkit.sim.world import SimWorld, instance_mask

    config = scene_from(args)
    if args.randomize is not None:
        import numpy as np

        from handoverkit.sim.randomize import randomize_appearance, randomize_config

        rng = np.random.default_rng(args.randomize)
        config = randomize_config(config, rng)
    world = SimWorld(build_scene(config), seed=args.seed)
    if args.randomize is not None:
        randomize_appearance(world.model, rng)
    names = [c.mount.name for c in world.scene.cameras] if args.camera == "all" else [args.camera]
    out = Path(args.out)
    stem = scene_stem(args) + (f"-randomize{args.randomize}" if args.randomize is not None else "")
    for name in names:
        frame, seg = world.render(name, noise=not args.ideal, segmentation=True)
        save_png(out / f"{stem}_{name}_color.png", frame.rgb)
        save_png(out / f"{stem}_{name}_depth.png", colorize_depth(frame.depth_m))
        save_png(out / f"{stem}_{name}_segmentation.png", colorize_entities(instance_mask(world, seg)))
        print(f"{name}: {frame.intrinsics.width_px}x{frame.intrinsics.height_px} -> {out}/{stem}_{name}_*.png")
    world.close()
    return 0


def cmd_episode(args: argparse.Namespace) -> int:
    from handoverkit.bench.batch import note, run_batch
    from handoverkit.bench.episode import EpisodeJob, EpisodeSpec, run_job
    from handoverkit.bench.policies import POLICIES
    from handoverkit.bench.report import format_table, summarize
    from handoverkit.core.outcomes import append_outcome, read_outcomes, warn_skipped

    entry = POLICIES.get(args.policy)
    configs = {name: scene_from(args, name) for name in args.scenes}  # every name checked before a run starts
    for name, config in configs.items():
        check_effector(args, args.policy, config, name)
    entry.build(overrides=tuple(args.set)).close()  # --set values are checked before a run starts
    results = Path(args.out) / "episodes.jsonl"
    policy_name = entry.name
    done = ({(o.scene, o.metrics.get("object"), o.policy, o.seed) for o in read_outcomes(results, skip_bad=True, warn=warn_skipped)}
            if results.exists() and args.resume else set())
    jobs = [EpisodeJob(spec=EpisodeSpec(scene_name=name, scene=configs[name], seed=seed, max_sim_s=args.max_sim_s),
                       policy=args.policy, overrides=tuple(args.set),
                       record_dir=str(Path(args.record) / f"{name}_{configs[name].object}_{seed}") if args.record else None)
            for name in configs for seed in range(args.seed, args.seed + args.episodes)
            if (name, configs[name].object, policy_name, seed) not in done]
    recordings = {f: getattr(args, f) for f in ("rerun", "mcap") if getattr(args, f)}
    if recordings:  # one file per episode and format, run in this process
        from handoverkit.bench.recordings import run_jobs_recorded

        runs = run_jobs_recorded(jobs, recordings, workers=args.jobs)
    else:
        runs = run_batch(run_job, jobs, workers=args.jobs, desc=args.policy, backend=args.backend, address=args.address)
    for outcome in runs:
        append_outcome(results, outcome)
        note(f"{outcome.episode_id}: {outcome.status.value} ({outcome.reason})")
    if args.record:
        print(f"recordings: {args.record} (replay one with `handoverkit replay DIR`)")
    if recordings and jobs:
        from handoverkit.bench.recording import recording_paths
        from handoverkit.bench.recordings import RECORDING_FORMATS

        for f, path in recordings.items():
            form = RECORDING_FORMATS.get(f)
            print(f"{f} recordings: {', '.join(map(str, recording_paths(path, jobs, form.suffix)))} ({form.viewer})")
    outcomes = [o for o in read_outcomes(results, skip_bad=True, warn=warn_skipped) if o.scene in configs and o.policy == args.policy
                and o.metrics.get("object") == configs[o.scene].object]
    print(format_table(summarize(outcomes), reasons=True))
    print(f"results: {results}")
    return 0


def cmd_replay(args: argparse.Namespace) -> int:
    from handoverkit.bench.replay import replay
    from handoverkit.cli.bag_cmd import cmd_replay_bag, wants_bag

    if wants_bag(args):  # a real robot's ROS bag, not a folder written by `episode --record`
        return cmd_replay_bag(args)
    if args.mcap:
        from handoverkit.bench.mcap_log import replay_to_mcap

        res = replay_to_mcap(args.recording, args.mcap)
    else:
        res = replay(args.recording)
    print(f"{args.recording}: {res.periods} control periods replayed; {len(res.recorded)} recorded decisions, "
          f"{len(res.replayed)} replayed")
    if args.mcap:
        print(f"mcap recording: {args.mcap} (open in Foxglove, or `ros2 bag play {args.mcap}`)")
    if res.equal:
        print("every decision (perception box) is equal to the last digit")
        return 0
    k = cast(int, res.first_difference)  # set when not equal
    print(f"decision {k} differs: recorded {res.recorded[k] if k < len(res.recorded) else '(none)'}, "
          f"replayed {res.replayed[k] if k < len(res.replayed) else '(none)'}", file=sys.stderr)
    return 1


def cmd_demo(args: argparse.Namespace) -> int:
    from handoverkit.bench.demo import run_demo

    config = scene_from(args)
    check_effector(args, args.policy, config, args.scene)
    outcome = run_demo(Path(args.out), scene_name=args.scene, scene=config, policy=args.policy, seed=args.seed,
                       rerun_path=args.rerun, overrides=tuple(args.set), mcap_path=args.mcap, camera=args.camera)
    print(f"{outcome.episode_id}: {outcome.status.value} ({outcome.reason})")
    print(f"report: {Path(args.out) / 'report.md'}")
    if args.rerun:
        print(f"rerun recording: {args.rerun} (open with `rerun {args.rerun}`)")
    if args.mcap:
        print(f"mcap recording: {args.mcap} (open in Foxglove, or `ros2 bag play {args.mcap}`)")
    return 0


def _results_files(paths: list[str]) -> list[Path]:
    files: list[Path] = []
    for p in map(Path, paths):
        if p.is_dir():
            found = sorted(p.rglob("*.jsonl"))
            if not found:
                raise HandoverkitError(f"{p}: a folder without results files (*.jsonl)")
            files += found
        elif p.is_file():
            files.append(p)
        else:
            raise HandoverkitError(f"no results file or folder at {p}")
    return files


def cmd_report(args: argparse.Namespace) -> int:
    from handoverkit.bench.report import KEYS, format_table, plot_outcomes, summarize
    from handoverkit.core.outcomes import read_outcomes, warn_skipped

    keys = [k.strip() for k in args.by.split(",") if k.strip()]
    bad = [k for k in keys if k not in KEYS]
    if bad or not keys:
        raise ConfigError(f"--by takes comma-separated keys from {', '.join(KEYS)}; got {args.by!r}")
    outcomes = []
    files = _results_files(args.results)
    for path in files:
        outcomes += read_outcomes(path, skip_bad=args.skip_bad, warn=warn_skipped)
    if not outcomes:
        raise HandoverkitError(f"no episode results in {', '.join(map(str, files))} (empty, or only a torn last line)")
    key = ",".join(keys)
    rows = summarize(outcomes, key=key)
    print(format_table(rows, key=key, reasons=True))
    if args.plot:
        plot_outcomes(rows, Path(args.plot), key=key)
        print(f"figure: {args.plot}")
    return 0


def cmd_perceive(args: argparse.Namespace) -> int:
    import json

    from handoverkit.bench.visuals import save_png
    from handoverkit.perception.chain import ChainConfig, run_chain
    from handoverkit.perception.hands_mediapipe import MediaPipeHands
    from handoverkit.perception.overlay import draw_overlay
    from handoverkit.perception.segmenter import make_segmenter

    if [args.scene, args.recorded, args.bag].count(None) != 2:
        raise HandoverkitError("give exactly one of --scene NAME or --recorded FOLDER (or --bag BAG)")
    segmenter = make_segmenter(args.segmenter)
    if args.bag is not None:
        from handoverkit.cli.bag_cmd import bag_frame

        frame, name = bag_frame(args)
    elif args.recorded is not None:
        from handoverkit.sensors.recorded import read_recorded_frame

        frame = read_recorded_frame(args.recorded, args.index)
        name = f"{Path(args.recorded).name}_{frame.metadata['index']:04d}"
    else:
        frame, name = _settled_frame(args), f"{scene_stem(args)}_{args.camera}"
    with MediaPipeHands(max_num_hands=2) as hands:
        result = run_chain(frame, hands.detect, segmenter, ChainConfig(complete_hidden_side=args.complete_box))
    out = Path(args.out)
    save_png(out / f"{name}_overlay.png", draw_overlay(frame, result))
    summary = {"source": args.bag or args.recorded or args.scene, "camera": frame.camera_name, "segmenter": args.segmenter,
               "box_hidden_side_completed": args.complete_box, **result.summary()}
    (out / f"{name}_perception.json").write_text(json.dumps(summary, indent=2))
    if args.rerun:
        from handoverkit.bench.rerun_log import record_perception

        record_perception(args.rerun, frame, result, name=name)
        print(f"rerun recording: {args.rerun} (open with `rerun {args.rerun}`)")
    failure = cast(tuple[str, str], result.failure)  # None exactly when ok
    found = "found hand and object box" if result.ok else f"stopped at {failure[0]}: {failure[1]}"
    print(f"{name}: {found} ({result.timings_ms['total']:.0f} ms) -> {out}/{name}_overlay.png, {name}_perception.json")
    return 0


def _settled_frame(args: argparse.Namespace):
    """A scene's frame after the giver has settled its grip (0.5 s), as a camera would see it."""
    from handoverkit.sim.scene import build_scene
    from handoverkit.sim.world import SimWorld

    world = SimWorld(build_scene(scene_from(args)), seed=args.seed)
    q = world.data.qpos[world.arm_qpos].copy()
    for _ in range(int(0.5 / world.dt)):
        world.apply_joint_servo(q)
        world.step()
    frame, _ = world.render(args.camera)
    world.close()
    return frame


def cmd_pipeline_list(args: argparse.Namespace) -> int:
    from handoverkit.bench.policies import POLICIES
    from handoverkit.pipelines import PIPELINES

    print("pipelines (run them with `handoverkit episode SCENE --policy NAME [--set FIELD=VALUE]`):")
    for name in PIPELINES:
        print(f"  {name:22s} {PIPELINES.get(name).summary}")
    print("baselines:")
    for name in POLICIES:
        if name not in PIPELINES:
            print(f"  {name:22s} {POLICIES.get(name).summary}")
    return 0


def cmd_experiment(args: argparse.Namespace) -> int:
    from handoverkit.bench.benchmark import settings_suffix
    from handoverkit.bench.experiments import done_keys, plan, record, run_trial, write_report

    trials = plan(args.name, args.trials, args.segmenter, args.effector or "", tuple(args.set))
    suffix = ("" if args.segmenter == "model-free" else f"-{args.segmenter}") + (f"-{args.effector}" if args.effector else "")
    # results under other settings go to their own folder: resuming must never mix them
    suffix += settings_suffix(args.set)
    out = Path(args.out or f"runs/experiments/{args.name}{suffix}")
    results = out / "episodes.jsonl"
    done = done_keys(results, trials)
    todo = [t for t in trials if t.key not in done]
    from handoverkit.bench.experiments.estimate import Progress, duration, listing, measured_speeds

    # this run's own episodes first (resuming), then a previous run's, then each family's default
    speeds = measured_speeds(dict.fromkeys(t.policy for t in trials),
                             [results, *(Path(p) for p in args.speed_from)])
    if args.list:
        print("\n".join(listing(args.name, trials, done, speeds, args.jobs)))
        print(f"(list: nothing run; results would go to {results})")
        return 0
    print(f"experiment {args.name}: {len(trials)} episodes, {len(trials) - len(todo)} already in {results}")
    if args.dry_run:
        from collections import Counter

        for policy, n in sorted(Counter(t.policy for t in todo).items()):
            objects = sorted({t.object for t in todo if t.policy == policy})
            print(f"  {policy}: {n} to run over {len(objects)} object(s): {', '.join(objects)}")
        print(f"(dry run: nothing run; each episode simulates at most {args.max_sim_s:g} s, results would go to "
              f"{results})")
        return 0
    from handoverkit.bench.batch import note, run_batch

    progress = Progress(todo, speeds, args.jobs)
    if todo:
        from handoverkit.bench.provenance import note_run_start

        note_run_start(out)
        note(f"estimated wall time {duration(progress.expected_s())} for {len(todo)} episode(s) on {args.jobs} "
             "worker(s) (`--list` says from which episode speeds)")
    for outcome in run_batch(run_trial, todo, workers=args.jobs, desc=args.name, kwargs={"max_sim_s": args.max_sim_s},
                             backend=args.backend, address=args.address):
        record(results, outcome)
        key = str(outcome.metrics.get("trial"))
        note(f"{key}: {outcome.status.value} {progress.done(key)}")
    report = write_report(args.name, results, out)
    print(f"report: {report}")
    return 0


def _experiments():
    from handoverkit.bench.experiments import EXPERIMENTS

    return EXPERIMENTS


def _offline_experiments():
    from handoverkit.bench.experiments import OFFLINE_EXPERIMENTS

    return OFFLINE_EXPERIMENTS


def _policy_names() -> list[str]:
    from handoverkit.bench.policies import POLICIES

    return POLICIES.names()


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="handoverkit", description=__doc__.splitlines()[0])
    parser.add_argument("--plugin", action="append", default=[], metavar="MODULE", help=PLUGIN_HELP)
    sub = parser.add_subparsers(dest="command", required=True)
    from handoverkit.cli.robot_cmd import add_robot_parser

    add_robot_parser(sub)
    from handoverkit.cli.dataset_cmd import add_dataset_parser

    add_dataset_parser(sub)
    from handoverkit.cli.orientation_cmd import add_orientation_parser

    add_orientation_parser(sub)
    from handoverkit.cli.federated_cmd import add_federated_parser

    add_federated_parser(sub)
    from handoverkit.cli.grasp_cmd import add_grasp_parser

    add_grasp_parser(sub)
    from handoverkit.cli.affordance_cmd import add_affordance_parser

    add_affordance_parser(sub)
    from handoverkit.cli.train_cmd import add_parser as add_train_parser

    add_train_parser(sub)
    from handoverkit.cli.receiver_cmd import add_parser as add_receiver_parser

    add_receiver_parser(sub)
    from handoverkit.cli.giver_cmd import add_giver_parser

    add_giver_parser(sub)
    from handoverkit.cli.evaluate_cmd import add_evaluate_parser

    add_evaluate_parser(sub)
    from handoverkit.cli.bench_cmd import add_bench_parser

    add_bench_parser(sub)
    from handoverkit.cli.object_cmd import add_object_parser

    add_object_parser(sub)

    scene = sub.add_parser("scene", help="list and render simulated scenes").add_subparsers(dest="scene_cmd", required=True)
    p = scene.add_parser("list", help="registered scenes and parts")
    p.set_defaults(func=cmd_scene_list)
    p = scene.add_parser("render", help="PNG colour, colourised depth and segmentation of a scene")
    add_scene_options(p, camera="all", helps={"camera": "a camera of the scene, or all (default)"})
    p.add_argument("--out", default="renders", help="output folder (default: renders)")
    p.add_argument("--seed", type=int, default=0, help="seed of the sensor noise")
    p.add_argument("--ideal", action="store_true", help="depth without the camera model's noise")
    p.add_argument("--randomize", type=int, metavar="SEED",
                   help="domain-randomise textures, colours, lights, camera and hand pose with this seed")
    p.set_defaults(func=cmd_scene_render)

    p = sub.add_parser("episode", help="run seeded episodes of a policy on a set of scenes and summarise them")
    add_scene_options(p, scene="many", settings="policy")
    p.add_argument("--policy", default="oracle-parallel-jaw", metavar="POLICY",
                   help="a registered policy: " + ", ".join(_policy_names()))
    p.add_argument("--episodes", type=int, default=10, help="how many seeds (default 10)")
    p.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    p.add_argument("--out", default="runs/episodes", help="folder of the JSON-lines results")
    p.add_argument("--resume", action="store_true", help="skip seeds already in the results file")
    p.add_argument("--max-sim-s", type=float, default=25.0,
                   help="simulated seconds before an episode ends as a timeout (default 25)")
    p.add_argument("--jobs", type=int, default=1, help="episodes run in parallel processes (default 1)")
    add_backend_args(p)
    p.add_argument("--record", metavar="DIR",
                   help="record each episode's robot side (frames, joint states, wrench) under DIR for `replay`")
    p.add_argument("--rerun", metavar="FILE.rrd",
                   help="write a rerun recording of the episode (several episodes: FILE_SCENE_OBJECT_SEED.rrd each; "
                        "runs them in this process; needs the viewer extra)")
    p.add_argument("--mcap", metavar="FILE.mcap",
                   help="write a ROS 2 MCAP recording of the episode for Foxglove or `ros2 bag play` (several "
                        "episodes: FILE_SCENE_OBJECT_SEED.mcap each; runs them in this process; docs/viewer.md)")
    p.set_defaults(func=cmd_episode)

    p = sub.add_parser("replay", help="re-run a recorded episode's pipeline offline and compare its decisions")
    p.add_argument("recording", help="a folder written by `handoverkit episode --record`, or a ROS bag (.bag, .db3, "
                                     ".mcap, a bag folder) to run --policy on (docs/ros_bags.md)")
    p.add_argument("--mcap", metavar="FILE.mcap",
                   help="also write what the replayed robot sensed and the pipeline decided as ROS 2 MCAP")
    from handoverkit.cli.bag_cmd import add_perceive_bag_args, add_replay_bag_args

    add_replay_bag_args(p)
    p.set_defaults(func=cmd_replay)

    p = sub.add_parser("demo", help="the main job: one recorded handover and its report")
    add_scene_options(p, scene="option", scene_default="open-palm-tennis-ball", camera="", settings="policy",
                      helps={"set": "override a field of the policy's config (repeatable), as for `episode`",
                             "camera": "the camera of the report's phase images (default front, else the scene's "
                                       "last camera)"})
    p.add_argument("--policy", default="soft-open-palm",
                   help="a registered policy (default soft-open-palm; oracle-parallel-jaw on pinch-banana is the oracle)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="reports/demo", help="report folder (default reports/demo)")
    p.add_argument("--rerun", metavar="FILE.rrd", help="also write a rerun recording of the episode (needs the viewer extra)")
    p.add_argument("--mcap", metavar="FILE.mcap", help="also write a ROS 2 MCAP recording of the episode (Foxglove, ros2 bag play)")
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser("perceive", help="hand, object mask, points and box from one RGB-D frame, with overlays")
    add_scene_options(p, scene="option", camera="front", helps={
        "camera": "the scene camera to use (default front); with --bag, the bag's camera (see --bag)"})
    p.add_argument("--recorded", help="a recorded folder (see docs/recorded_format.md)")
    p.add_argument("--index", type=int, help="frame index in the recorded folder, or with --bag the camera topic's "
                                             "image index from 0 (default: the first frame present)")
    p.add_argument("--seed", type=int, default=0, help="seed of the sensor noise")
    p.add_argument("--segmenter", default="model-free", help="object mask: model-free (default) or learned")
    p.add_argument("--complete-box", action="store_true",
                   help="deepen the box on the side the camera cannot see (default: the seed's box of the visible points)")
    p.add_argument("--out", default="runs/perceive", help="output folder (default runs/perceive)")
    p.add_argument("--rerun", metavar="FILE.rrd",
                   help="also write a rerun recording of the frame and what was found (needs the viewer extra)")
    add_perceive_bag_args(p)
    p.set_defaults(func=cmd_perceive)

    pipe = sub.add_parser("pipeline", help="the registered pipelines").add_subparsers(dest="pipeline_cmd", required=True)
    p = pipe.add_parser("list", help="every registered pipeline and baseline")
    p.set_defaults(func=cmd_pipeline_list)

    p = sub.add_parser("experiment", help="the seeds' experiments: runs them (resumable) and writes a report")
    p.add_argument("name", help="; ".join(f"{e}: {_experiments().get(e).summary}" for e in _experiments()) + ". "
                   "Not episodes, each with its own options (`handoverkit experiment NAME --help`): " +
                   "; ".join(f"{e}: {_offline_experiments().get(e).summary}" for e in _offline_experiments()))
    p.add_argument("--trials", type=int, help="trials per cell (defaults: " + ", ".join(
        f"{e} {_experiments().get(e).default_trials}" for e in _experiments()) + ")")
    p.add_argument("--out", help="output folder (default runs/experiments/NAME)")
    p.add_argument("--max-sim-s", type=float, default=25.0, help="simulated seconds per episode (default 25)")
    p.add_argument("--jobs", type=int, default=1, help="episodes run in parallel processes (default 1)")
    p.add_argument("--dry-run", action="store_true",
                   help="list the episodes still to run per pipeline and where results go, and run none")
    for flag, text in (("--list", "a table of the episodes per pipeline and condition (planned, done, to run), the "
                                  "total and an estimated wall time from the measured episode speed; run none"),
                       ("--resume", "finish the episodes missing from the results file; an experiment always does (the "
                                    "flag is accepted as for `bench`), and refuses results run under other settings")):
        p.add_argument(flag, action="store_true", help=text)
    p.add_argument("--speed-from", action="append", default=[], metavar="EPISODES.jsonl",
                   help="a previous run's results file to take each pipeline's wall time per episode from, for the "
                        "estimate (default: this experiment's own results, else a measured figure per family)")
    add_backend_args(p)
    p.add_argument("--segmenter", default="model-free",
                   help="the pipelines' object mask: model-free (default, as measured in docs/soft_handover.md) or learned")
    add_scene_options(p, scene=None, parts=("effector",), giver=False, settings="pipelines", helps={
        "effector": "soft experiments: another soft hand in place of the scene's soft-hand (soft-hand-19: the "
                    "SoftHand's layout with a pinch synergy, docs/soft_handover.md)",
        "set": "soft and r2h experiments: a setting of every pipeline of the experiment whose config has FIELD, or of "
               "PIPELINE only (repeatable), e.g. --set preshape=0.5, --set orientations=FILE (r2h-observation); the "
               "default output folder is named after it"})
    p.set_defaults(func=cmd_experiment)

    p = sub.add_parser("report", help="tables and a figure from results files (never re-runs episodes)")
    p.add_argument("results", nargs="+", help="JSON-lines results files, or folders holding them")
    p.add_argument("--by", default="setup",
                   help="group rows by one or more comma-separated keys: setup (the scene with its swapped parts; "
                        "default), scene, policy, object, hold, arm, effector, e.g. --by object,policy")
    p.add_argument("--skip-bad", action="store_true", help="skip lines that are not episode results, with a warning")
    p.add_argument("--plot", help="write a stacked-bar PNG of the outcomes here")
    p.set_defaults(func=cmd_report)
    return parser


def _plugins_in(argv: list[str]) -> list[str]:
    """The `--plugin MODULE` values, found before the parser is built: what plugins register
    (objects, scenes, pipelines) must be in the registries the parser's help is made from."""
    out = []
    for k, a in enumerate(argv):
        if a == "--plugin" and k + 1 < len(argv):
            out.append(argv[k + 1])
        elif a.startswith("--plugin="):
            out.append(a.split("=", 1)[1])
    return out


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        from handoverkit.plugins import load_entry_point_plugins, load_plugins

        load_entry_point_plugins()
        load_plugins(_plugins_in(argv))
    except HandoverkitError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if len(argv) >= 2 and argv[0] == "experiment" and argv[1] in _offline_experiments():
        # Training schedules and offline evaluations parse their own options.
        return _guarded(lambda: _offline_experiments().get(argv[1]).run(argv[2:]))
    args = build_parser().parse_args(argv)
    if getattr(args, "episodes", 1) is not None and getattr(args, "episodes", 1) < 1:
        print("error: --episodes must be at least 1", file=sys.stderr)
        return 2
    if getattr(args, "max_sim_s", 1.0) <= 0:
        print("error: --max-sim-s must be positive", file=sys.stderr)
        return 2
    return _guarded(lambda: args.func(args))


def _guarded(run) -> int:
    """Runs a command; the project's errors become one line on stderr and exit status 2."""
    try:
        return int(run())
    except HandoverkitError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into head or less that closed early
        return 0
    except KeyboardInterrupt:
        print("interrupted; finished episodes are kept in the results file", file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001  (a bug: one line, the traceback on request)
        if os.environ.get("HANDOVERKIT_TRACEBACK"):
            raise
        where = traceback.extract_tb(exc.__traceback__)[-1]
        print(f"internal error, a bug in handoverkit: {type(exc).__name__}: {exc} ({Path(where.filename).name}:"
              f"{where.lineno}); finished episodes are kept in the results file; HANDOVERKIT_TRACEBACK=1 shows the "
              "traceback", file=sys.stderr)
        return 3


if __name__ == "__main__":
    sys.exit(main())
