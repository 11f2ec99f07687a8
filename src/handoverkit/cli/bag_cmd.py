"""The ROS bag side of `handoverkit replay BAG ...` and `handoverkit perceive --bag BAG ...`: which
topics are which sensor (flags, or the robot file's [[cameras]] topics and [bag] table), and the
two commands' bodies. main.py adds these flags to its `replay` and `perceive` parsers."""
from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path
from typing import Any

from handoverkit.core.errors import ConfigError

CAMERA_SPEC = "NAME=/topic[,info=/topic][,depth=/topic][,frame=FRAME]"
_CAMERA_KEYS = {"info": "info_topic", "depth": "depth_topic", "frame": "frame_id"}
ARMS = ("panda", "none")  # kinematic models for a bag's IK and tool pose (control/robots/franka.py's Panda)


def _add_common(p: Any) -> None:  # a parser or an argument group
    p.add_argument("--robot", metavar="ROBOT.toml",
                   help="a robot file: its cameras' topics and calibration, its [bag] table, hand, task and arm")
    p.add_argument("--tf", action="store_true", default=None,
                   help="read /tf and /tf_static for the camera (and tool, wrench, laser) poses")
    p.add_argument("--base-frame", metavar="FRAME", help="the tf frame that is the world (default: the root of the camera's tf tree)")


def add_replay_bag_args(p: argparse.ArgumentParser) -> None:
    """The flags of `replay BAG` (a recording folder ignores them)."""
    g = p.add_argument_group("ROS 1 / ROS 2 bags (.bag, .db3, .mcap, or a bag folder)")
    g.add_argument("--camera", action="append", default=[], metavar=CAMERA_SPEC,
                   help="a camera the pipeline reads, by the name it asks for (palm-kinect or side: soft; front and "
                        "side: fed-hanet-mv; wrist: fed-hanet-fpp), from these topics (repeatable; info: the "
                        "camera_info beside the colour topic by default; depth registered to the colour, 16UC1 mm or "
                        "32FC1 m). NAME alone: the robot file's camera of that name")
    g.add_argument("--policy", metavar="PIPELINE", help="the pipeline to run (see `handoverkit pipeline list`)")
    g.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                   help="override a field of the pipeline's config, e.g. --set spine.perception_timeout_s=60")
    g.add_argument("--joint-states", metavar="TOPIC", help="sensor_msgs/JointState of the arm")
    g.add_argument("--joint-names", metavar="A,B,...", help="the arm's joints in it, comma-separated, in order (default: as they come)")
    g.add_argument("--wrench", metavar="TOPIC", help="geometry_msgs/WrenchStamped of the wrist force/torque sensor")
    g.add_argument("--laser", metavar="TOPIC", help="sensor_msgs/LaserScan (robot-to-human pipelines)")
    _add_common(g)
    g.add_argument("--tool-frame", metavar="FRAME", help="the tool centre point's tf frame (with --tf); default: from the joints")
    g.add_argument("--arm", choices=ARMS, help="the arm's kinematic model for IK and the tool pose "
                   "(default: panda for a robot file with backend franka, else none: IK within 0.85 m of the base)")
    g.add_argument("--period-s", type=float, metavar="S", help="control period (default: the robot file's, else 0.01 s)")
    g.add_argument("--max-s", type=float, metavar="S", help="replay at most this many seconds of the bag")
    g.add_argument("--out", metavar="DIR", help="report folder (default runs/bag_replay/BAG_POLICY)")
    g.add_argument("--record", metavar="DIR", help="also write what the pipeline read as a robot recording "
                   "(replay it again with `handoverkit replay DIR`)")


def add_perceive_bag_args(p: argparse.ArgumentParser) -> None:
    """The flags `perceive --bag` adds (it shares --camera and --index with the other sources)."""
    p.add_argument("--bag", help="a ROS 1 / ROS 2 bag; --camera " + CAMERA_SPEC + " picks the camera")
    p.add_argument("--at", type=float, metavar="S",
                   help="with --bag: the frame at this time (s since the bag's first message; nearest earlier)")
    _add_common(p)


def parse_camera(spec: str) -> tuple[str, dict[str, Any]]:
    """'front=/cam/image,depth=/cam/depth' -> ('front', {'topic': ..., 'depth_topic': ...}); 'front' -> ('front', {})."""
    name, eq, rest = spec.partition("=")
    name = name.strip()
    if not name or (eq and not rest.split(",")[0].strip()):
        raise ConfigError(f"--camera {spec!r}: expected {CAMERA_SPEC}")
    if not eq:
        return name, {}
    topic, *options = (part.strip() for part in rest.split(","))
    fields: dict[str, Any] = {"topic": topic}
    for option in options:
        key, eq, value = option.partition("=")
        if key not in _CAMERA_KEYS or not eq or not value:
            raise ConfigError(f"--camera {spec!r}: unknown option {option!r}; accepted: "
                              f"{', '.join(k + '=...' for k in _CAMERA_KEYS)}")
        fields[_CAMERA_KEYS[key]] = value
    return name, fields


def bag_topics_from(args: argparse.Namespace, camera_specs: list[str]) -> tuple[Any, Any]:
    """The BagTopics the flags and the robot file name, and the robot file's config (None without one)."""
    from handoverkit.sensors.bag_stream import BagCamera, BagTopics

    cfg = None
    if getattr(args, "robot", None):
        from handoverkit.control.robots.config import load_robot_file

        cfg = load_robot_file(args.robot)
    base = cfg.bag if cfg is not None else None
    known = {c.name: c for c in (base.cameras if base else ())}
    calibrated = {c.name: c.T_base_camera for c in (cfg.cameras if cfg else ())}
    cameras = []
    for spec in camera_specs:
        name, fields = parse_camera(spec)
        if name in known:
            cameras.append(dataclasses.replace(known[name], **fields))
        elif "topic" in fields:
            cameras.append(BagCamera(name=name, T_base_camera=calibrated.get(name), **fields))
        else:
            where = f"{args.robot} names the topics of {', '.join(known) or 'no camera'}" if cfg else "no --robot file"
            raise ConfigError(f"--camera {name}: no topic for it ({where}); give it as {CAMERA_SPEC}")
    if not camera_specs:
        cameras = list(known.values())
    if not cameras:
        raise ConfigError(f"a bag needs at least one camera: --camera {CAMERA_SPEC}, or a robot file (--robot) whose "
                          "[[cameras]] name their topic")
    flags = {key: getattr(args, key, None) for key in ("joint_states", "wrench", "laser", "tf", "base_frame",
                                                       "tool_frame")}
    names = getattr(args, "joint_names", None)
    if names is not None:
        flags["joint_names"] = tuple(n.strip() for n in names.split(",") if n.strip())
    given = {k: v for k, v in flags.items() if v is not None}
    start = base if base is not None else BagTopics(cameras=tuple(cameras))
    return dataclasses.replace(start, cameras=tuple(cameras), **given), cfg


def _kinematics(args: argparse.Namespace, cfg: Any) -> Any:
    arm = args.arm or ("panda" if cfg is not None and cfg.backend == "franka" else "none")
    if arm == "none":
        return None
    from handoverkit.control.robots.panda_kinematics import PandaKinematics

    return PandaKinematics()


def wants_bag(args: argparse.Namespace) -> bool:
    """Whether `replay`'s argument is a bag (by its name, or because cameras are mapped), not a recording folder."""
    from handoverkit.sensors.bag_file import is_bag

    return is_bag(args.recording) or bool(args.camera)


def cmd_replay_bag(args: argparse.Namespace) -> int:
    from handoverkit.bench.bag_replay import replay_bag
    from handoverkit.bench.bag_report import write_bag_report
    from handoverkit.pipelines import PIPELINES

    if getattr(args, "mcap", None):
        raise ConfigError("--mcap writes a replayed robot recording; for a bag, write one with --record DIR, then "
                          "`handoverkit replay DIR --mcap FILE.mcap`")
    if not args.policy:
        raise ConfigError(f"replaying a bag needs --policy NAME; pipelines: {', '.join(PIPELINES.names())}")
    topics, cfg = bag_topics_from(args, args.camera)
    period = args.period_s if args.period_s is not None else (cfg.control_period_s if cfg else 0.01)
    res = replay_bag(args.recording, topics, policy=args.policy, overrides=tuple(args.set),
                     task=cfg.handover_task if cfg else None, effector=cfg.effector.info() if cfg else None,
                     kinematics=_kinematics(args, cfg), control_period_s=period, max_s=args.max_s,
                     record_dir=Path(args.record) if args.record else None)
    out = Path(args.out or f"runs/bag_replay/{Path(args.recording).stem}_{args.policy}")
    report = write_bag_report(res, out)
    last = res.rows["t"][-1] if res.rows["t"] else res.start_s
    print(f"{args.recording}: {args.policy} over {res.periods} control periods of {period:g} s, {res.start_s:.2f}-"
          f"{last:.2f} s of the bag (each sensor: its nearest earlier message); {res.ended}")
    planned = f"planned at {res.plan_s:.2f} s" if res.plan is not None else "no plan"
    print(f"{len(res.decisions)} decisions, {planned}")
    if args.record:
        print(f"recording: {args.record} (replay it with `handoverkit replay {args.record}`)")
    print(f"report: {report}")
    return 0


def bag_frame(args: argparse.Namespace) -> tuple[Any, str]:
    """`perceive --bag`: the chosen camera's frame at --at seconds, or its --index-th image (default: the first)."""
    from handoverkit.sensors.bag_stream import BagStream

    if args.at is not None and args.index is not None:
        raise ConfigError("give --at S or --index K, not both")
    specs = [args.camera] if args.camera and ("=" in args.camera or args.robot) else []
    topics, _ = bag_topics_from(args, specs)
    camera = topics.cameras[0]
    stream = BagStream(args.bag, dataclasses.replace(topics, cameras=(camera,), joint_states=None, wrench=None,
                                                     laser=None, tool_frame=None))
    try:
        if args.at is not None:
            if args.at < stream.start_s:
                raise ConfigError(f"--at {args.at:g}: the first frame with its depth and camera info is at "
                                  f"{stream.start_s:.3f} s")
            stream.advance_to(args.at)
        elif args.index is not None:
            first = stream.counts[camera.topic] - 1  # images before the camera's depth and info came are not kept
            if args.index < first:
                raise ConfigError(f"--index {args.index}: {camera.topic}'s first image with its depth and camera "
                                  f"info is image {first}")
            stream.advance_to_message(camera.topic, args.index)
        frame = stream.frame(camera.name)
    finally:
        stream.close()
    return frame, f"{Path(args.bag).stem}_{camera.name}_{frame.metadata['index']:04d}"


__all__ = ["add_perceive_bag_args", "add_replay_bag_args", "bag_frame", "bag_topics_from", "cmd_replay_bag",
           "parse_camera", "wants_bag"]
