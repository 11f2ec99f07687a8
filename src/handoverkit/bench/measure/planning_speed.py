"""Planning benchmark: RRT-Connect to random reachable handover targets around a simulated human.

    .venv/bin/python scripts/bench_planning.py [--targets 200] [--arm panda] [--budget 1.0] [--seed 0]

Each target: the giver offers the object at a random point of the handover workspace (x 0.40-0.70 m,
y -0.25-0.25 m, z 0.90-1.20 m in front of the robot, random roll and pitch of the hand); the tool
is to reach a pre-grasp pose 12-20 cm from the object, pointing at it from any direction of the
robot's half-space (front, sides, above, below), with a random roll about the approach axis. A target counts as reachable when damped least-squares IK
reaches it within 2 mm and 1 degree and the configuration is clear of the world and of the human
by the planner's safety margin (5 cm); unreachable draws are replaced and counted. Half the
queries start at the arm's home pose, half at the previous target of the same giver pose (from
one side of the hand to another). The planner must find a collision-free path within the budget (1 s in
the dexterous seed). Prints the solved fraction, median and 95th-percentile planning time, how
many targets needed a search (the straight joint-space line was blocked) and the path lengths.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from tqdm import tqdm

from handoverkit.control.ik import SiteIK
from handoverkit.control.planning import CollisionChecker, PlannerConfig, RRTConnectPlanner, time_parameterize
from handoverkit.core.errors import ConfigError, SceneError
from handoverkit.core.geometry import Pose, matrix_to_quat
from handoverkit.sim.config import GiverConfig, HoldType, SceneConfig
from handoverkit.sim.scene import build_scene
from handoverkit.sim.world import SimWorld

TARGETS_PER_GIVER_POSE = 3


def handover_target(world: SimWorld, rng: np.random.Generator) -> Pose:
    """A pre-grasp tool pose 12-20 cm from the held object, approaching from the robot's half-space."""
    obj = world.data.xpos[world.object_body]
    base = np.array([0.0, 0.0, obj[2]])
    toward_robot = (base - obj) / np.linalg.norm(base - obj)
    while True:  # any approach from the robot's half-space: from the front, the sides, above, below
        z = rng.normal(0, 1, 3)
        z /= np.linalg.norm(z)
        if -z @ toward_robot > 0.2:
            break
    pos = obj - z * rng.uniform(0.12, 0.20)
    x = np.cross([0.0, 0.0, 1.0], z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    a = rng.uniform(-np.pi / 2, np.pi / 2)
    x, y = np.cos(a) * x + np.sin(a) * y, -np.sin(a) * x + np.cos(a) * y
    return Pose(position_m=tuple(pos), quat_wxyz=tuple(matrix_to_quat(np.column_stack([x, y, z]))))


def random_giver_world(rng: np.random.Generator, arm: str) -> SimWorld | None:
    """A scene (no cameras) with the giver offering a banana at a random point; None if it cannot be built."""
    giver = GiverConfig(hold=HoldType.PINCH if rng.uniform() < 0.5 else HoldType.MULTI_FINGER,
                        object_position_m=(rng.uniform(0.4, 0.7), rng.uniform(-0.25, 0.25), rng.uniform(0.9, 1.2)),
                        roll_deg=rng.uniform(-30, 30), pitch_deg=rng.uniform(-20, 20))
    try:
        return SimWorld(build_scene(SceneConfig(arm=arm, object="banana", giver=giver, cameras=())), seed=0)
    except SceneError:
        return None


@dataclass(kw_only=True)
class PlanningSpeed:
    """What `measure_planning_speed` found; `summary_lines()` is the script's report."""

    arm: str
    budget_s: float
    human_margin_m: float
    times_s: list[float] = field(default_factory=list)  # one per planned query
    solved: int = 0
    searched: int = 0  # queries whose straight joint-space line was blocked (or that failed)
    lengths_rad: list[float] = field(default_factory=list)  # joint-space path length, solved queries
    durations_s: list[float] = field(default_factory=list)  # time-parameterised duration, solved queries
    rejected: int = 0  # unreachable or colliding draws replaced
    failures: list[str] = field(default_factory=list)  # the planner's reason, per unsolved query

    def summary_lines(self) -> list[str]:
        t = np.array(self.times_s) * 1000
        n = len(self.times_s)
        lines = [
            f"arm {self.arm}, {n} reachable targets ({self.rejected} unreachable or colliding draws replaced, giver poses "
            f"crowding the home pose included), budget {self.budget_s:.2f} s, human margin {self.human_margin_m * 100:.0f} cm",
            f"solved within budget: {self.solved}/{n} = {100 * self.solved / n:.1f}%  (target >= 95%)",
            f"planning time: median {np.median(t):.1f} ms, p95 {np.percentile(t, 95):.1f} ms, max {t.max():.1f} ms; "
            f"{self.searched} of {n} needed a search (straight line blocked)"]
        if self.lengths_rad:
            lines.append(f"path length (joint space): median {np.median(self.lengths_rad):.2f} rad; "
                         f"trajectory duration: median {np.median(self.durations_s):.2f} s")
        for reason in sorted(set(self.failures)):
            lines.append(f"  failed x{self.failures.count(reason)}: {reason}")
        return lines


def measure_planning_speed(targets: int = 200, arm: str = "panda", budget_s: float = 1.0, seed: int = 0,
                           progress: bool = True) -> PlanningSpeed:
    """Plan to `targets` reachable handover targets (see the module docstring), drawn with `seed`."""
    if targets < 1:
        raise ConfigError(f"targets must be at least 1, got {targets}")
    config = PlannerConfig(time_budget_s=budget_s)
    rng = np.random.default_rng(seed)
    r = PlanningSpeed(arm=arm, budget_s=budget_s, human_margin_m=config.human_margin_m)
    bar = tqdm(total=targets, desc=f"planning ({arm})", unit="target", disable=not progress)
    while len(r.times_s) < targets:
        world = random_giver_world(rng, arm)
        if world is None:
            r.rejected += 1
            continue
        checker = CollisionChecker(world.model, world.arm_joints, human_margin_m=config.human_margin_m)
        checker.set_scene_state(world.data.qpos)
        planner = RRTConnectPlanner(checker, config)
        ik = SiteIK(world.model, world.tcp_site, world.arm_joints)
        q_home = world.data.qpos[world.arm_qpos].copy()
        if not checker.is_valid(q_home):  # this giver stands within the margin of the arm's home pose
            r.rejected += 1
            world.close()
            continue
        q_prev = None
        for _ in range(TARGETS_PER_GIVER_POSE):
            if len(r.times_s) >= targets:
                break
            target = handover_target(world, rng)
            res = ik.solve(target, q_home, world.data.qpos, max_iters=300, tol_pos_m=0.002,
                           tol_rot_rad=np.radians(1))
            if not res.converged or not checker.is_valid(res.q_rad):
                r.rejected += 1
                continue
            # Half the queries start at home, half at the previous target: moving from one side
            # of the hand to another is where the human is in the way.
            q_start = q_prev if q_prev is not None and rng.uniform() < 0.5 else q_home
            q_prev = res.q_rad
            t0 = time.perf_counter()
            plan = planner.plan(q_start, res.q_rad, seed=len(r.times_s))
            r.times_s.append(time.perf_counter() - t0)
            r.searched += len(plan.path_rad) > 2 or not plan.solved
            if plan.solved:
                r.solved += 1
                r.lengths_rad.append(float(np.sum(np.linalg.norm(np.diff(plan.path_rad, axis=0), axis=1))))
                r.durations_s.append(time_parameterize(plan.path_rad).duration_s)
            else:
                r.failures.append(plan.reason)
            bar.update(1)
        world.close()
    bar.close()
    return r
