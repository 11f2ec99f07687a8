"""Run one episode: a scene, a policy and a seed, ending in exactly one status."""
from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import cast

import numpy as np

from handoverkit.bench.judges.human_to_robot import HumanToRobotJudge
from handoverkit.bench.judges.robot_to_human import RobotToHumanJudge
from handoverkit.bench.judges.sensing import SensingJudge
from handoverkit.bench.oracle_robot import robot_for
from handoverkit.control.handover import HandoverSpine, HandoverStrategy
from handoverkit.control.robots.base import HandoverTask
from handoverkit.control.robots.sim import SimRobot
from handoverkit.core.errors import SimulationError
from handoverkit.core.geometry import Vec3
from handoverkit.core.outcomes import EpisodeOutcome, EpisodeStatus, Timings
from handoverkit.sim.config import SceneConfig
from handoverkit.sim.scene import build_scene
from handoverkit.sim.world import SimWorld

Policy = HandoverSpine

@dataclass(frozen=True, kw_only=True)
class EpisodeSpec:
    scene_name: str
    scene: SceneConfig
    seed: int
    max_sim_s: float = 25.0  # the soft handover holds 2 s at home before carrying, as in the seed


def jitter_giver(config: SceneConfig, seed: int) -> SceneConfig:
    """Seeded variation of the offer: a human never offers twice from the same pose."""
    if config.giver is None:
        return config
    rng = np.random.default_rng(seed)
    g = config.giver
    pos = np.array(g.object_position_m) + rng.uniform([-0.03, -0.04, -0.03], [0.03, 0.04, 0.03])
    giver = replace(g, object_position_m=tuple(pos), roll_deg=float(np.clip(g.roll_deg + rng.uniform(-10, 10), -60, 60)),
                    pitch_deg=float(np.clip(g.pitch_deg + rng.uniform(-8, 8), -45, 45)))
    return replace(config, giver=giver)


def episode_world(config: SceneConfig, seed: int) -> SimWorld:
    """The world an episode of `seed` runs in: the scene with the seed's offer (`jitter_giver`)."""
    return SimWorld(build_scene(jitter_giver(config, seed)), seed=seed)


def task_of(config: SceneConfig) -> HandoverTask:
    return HandoverTask(goal_position_m=cast(Vec3, tuple(config.goal_position_m)), goal_radius_m=config.goal_radius_m,
                        contact_force_limit_n=config.contact_force_limit_n)


def run_episode(spec: EpisodeSpec, make_policy: Callable[[], Policy | HandoverStrategy],
                on_step: Callable[[SimWorld], None] | None = None,
                on_robot: Callable[[SimRobot], SimRobot] | None = None,
                record_dir: Path | None = None, overrides: tuple[str, ...] = ()) -> EpisodeOutcome:
    """One episode, judged from the simulator's truth: the policy sees only the `SimRobot`.

    `on_robot` may wrap the robot; `on_step` sees the world after every period. With `record_dir`
    the robot's side of the episode is recorded there for `handoverkit replay` (the policy's
    name and `overrides` are stored with it, so that the replay builds the same policy)."""
    t_start = time.perf_counter()
    world = episode_world(spec.scene, spec.seed)
    policy = make_policy()
    if isinstance(policy, HandoverStrategy):  # a bare strategy runs on the default spine
        policy = HandoverSpine(policy)
    robot = robot_for(policy.strategy, world)  # an OracleRobot, answering truth, for a ground-truth baseline only
    if on_robot is not None:
        robot = on_robot(robot)
    recorder = None
    if record_dir is not None:
        from handoverkit.control.robots.recorded import RobotRecorder

        robot = recorder = RobotRecorder(robot, record_dir)  # type: ignore[assignment]  # a Robot from here on
    judge = SensingJudge(world)
    r2h = RobotToHumanJudge(world) if spec.scene.giver is None else None
    status, reason = None, ""
    t_exec = time.perf_counter()
    try:
        policy.reset(robot, task_of(spec.scene))
        # the object's height now is where it was offered
        ends: RobotToHumanJudge | HumanToRobotJudge = r2h if r2h is not None else HumanToRobotJudge(world)
        limit = spec.scene.contact_force_limit_n
        while status is None:
            report = policy.report
            if report.failure is not None:
                status, reason = report.failure, report.reason
                break
            policy.act(robot)
            robot.tick()
            judge.update(policy)
            if on_step is not None:
                on_step(world)
            t = world.time_s
            force = world.human_contact_force_n()
            if force > limit:
                policy.stop(robot)  # the safety stop: no further motion against the human
                status, reason = EpisodeStatus.HUMAN_CONTACT, f"contact force on the human {force:.0f} N > {limit:.0f} N"
                break
            ended = ends.step(report)
            if ended is not None:
                status, reason = ended
                break
            if t > spec.max_sim_s:
                status, reason = EpisodeStatus.TIMEOUT, f"no outcome after {spec.max_sim_s:.0f} simulated seconds (phase {report.phase})"
    except SimulationError as exc:
        status, reason = EpisodeStatus.TIMEOUT, f"simulation diverged: {exc}"
    finally:
        if recorder is not None:
            recorder.extra = {"policy": policy.name, "overrides": list(overrides),
                              "task": dataclasses.asdict(task_of(spec.scene)), "status": status.value if status else None}
            recorder.trace = list(getattr(policy.strategy, "trace", []))
        robot.close()
        world.close()
        policy.close()
    now = time.perf_counter()
    r = policy.report
    timings = Timings(perception_s=r.perception_s, planning_s=r.planning_s,
                      execution_s=now - t_exec - r.perception_s - r.planning_s, total_s=now - t_start,
                      sim_time_s=world.time_s)
    gt = world.ground_truth()
    return EpisodeOutcome(
        episode_id=f"{_scene_label(spec)}/{policy.name}/{spec.seed}", scene=spec.scene_name, policy=policy.name,
        seed=spec.seed, status=status, reason=reason, timings=timings, max_human_force_n=world.max_human_force_n,
        release_time_s=world.release_time_s, events=r.events,
        metrics={"object": spec.scene.object, "hold": spec.scene.giver.hold.value if spec.scene.giver else None,
                 "final_object_position_m": [round(v, 4) for v in gt.object_pose.position_m],
                 "sensing": judge.summary(), **({"r2h": r2h.summary()} if r2h is not None else {})})


def _scene_label(spec: EpisodeSpec) -> str:
    """The scene's name with `+part` for every part swapped from the registered scene (object,
    arm, effector, hold), so that episodes of different set-ups on one scene have different ids."""
    from handoverkit.sim.scenes import SCENES, part_names

    if spec.scene_name not in SCENES:
        return spec.scene_name
    reg, cfg = SCENES.get(spec.scene_name), spec.scene
    have, registered = part_names(cfg), part_names(reg)
    swapped = [cast(str, have[k]) for k in ("object", "arm", "effector", "hold")
               if have[k] != registered[k] and have[k] is not None and registered[k] is not None]
    if cfg.giver is not None and cfg.giver.motion.recorded is not None:  # `--giver FILE`: named after its video
        swapped.append("giver-" + (Path(cfg.giver.motion.recorded.source).stem or "recorded"))
    return "+".join([spec.scene_name, *swapped])


@dataclass(frozen=True, kw_only=True)
class EpisodeJob:
    """One episode as a picklable job for the batch runner (bench/batch.py)."""

    spec: EpisodeSpec
    policy: str
    overrides: tuple[str, ...] = ()
    record_dir: str | None = None


def run_job(job: EpisodeJob) -> EpisodeOutcome:
    from handoverkit.bench.policies import POLICIES

    entry = POLICIES.get(job.policy)
    return run_episode(job.spec, lambda: entry.build(overrides=job.overrides),
                       record_dir=Path(job.record_dir) if job.record_dir else None, overrides=job.overrides)
