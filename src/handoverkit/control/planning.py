"""Joint-space motion planning: RRT-Connect (OMPL), collision-checked in MuJoCo, with a safety
margin around the human, path shortcutting and a time parameterisation within joint velocity
and acceleration limits.

The dexterous-handover seed plans with RRT-Connect under a 1 s budget; that is the default here.
Collision checking runs on a private copy of the scene model in which every human geom carries
the safety margin: MuJoCo then reports a contact as soon as a robot geom comes within the margin
of the human, so "valid" means "clear of the human by the margin and not touching the world".
The robot's own links do not collide (see sim/scene.py); joint limits keep them apart.
"""
from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import ConfigError

HUMAN_MARGIN_M = 0.05
# Joint-space planners by name: the OMPL geometric planner class each one builds. RRT* (the dexterous
# seed's ablation, Table IV) keeps improving its path until the budget is spent.
OMPL_PLANNERS = {"rrt-connect": "RRTConnect", "rrt-star": "RRTstar"}
# Franka Panda datasheet joint velocity limits (rad/s), scaled to 50 % near people, and a
# moderate acceleration limit; other arms use the same conservative figures.
VELOCITY_LIMIT_RPS = 0.5 * np.array([2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61])
ACCELERATION_LIMIT_RPS2 = 3.0


@dataclass(frozen=True, kw_only=True)
class PlannerConfig:
    time_budget_s: float = 1.0
    human_margin_m: float = HUMAN_MARGIN_M
    check_resolution_rad: float = 0.02  # largest joint step between collision checks along an edge
    # 0: OMPL's vertex reduction and rope shortcut once (bench_planning: p95 41 against 96 ms, paths
    # 2 % shorter); > 0: OMPL's whole simplifier (with B-spline smoothing) for at most this long.
    simplify_s: float = 0.0
    algorithm: str = "rrt-connect"  # a name in OMPL_PLANNERS

    def __post_init__(self) -> None:
        if not 0.01 <= self.time_budget_s <= 60:
            raise ConfigError(f"time_budget_s must be in [0.01, 60] s, got {self.time_budget_s}")
        if not 0.0 <= self.human_margin_m <= 0.3:
            raise ConfigError(f"human_margin_m must be in [0, 0.3] m, got {self.human_margin_m}")
        if self.algorithm not in OMPL_PLANNERS:
            raise ConfigError(f"unknown joint planner {self.algorithm!r}; accepted: {', '.join(OMPL_PLANNERS)}")
        if not 0.0 <= self.simplify_s <= 10.0:
            raise ConfigError(f"simplify_s must be in [0, 10] s, got {self.simplify_s}")
        if not 0.001 <= self.check_resolution_rad <= 0.2:
            raise ConfigError(f"check_resolution_rad must be in [0.001, 0.2], got {self.check_resolution_rad}")


@dataclass(frozen=True, kw_only=True)
class PlanResult:
    solved: bool
    path_rad: NDArray[np.float64]  # K x n waypoints, start first; empty when not solved
    planning_time_s: float
    reason: str = ""


class CollisionChecker:
    """Is a joint configuration of the arm clear of the world and (with the margin) of the human?"""

    def __init__(self, model: mujoco.MjModel, arm_joints: list[int], *, human_margin_m: float = HUMAN_MARGIN_M,
                 robot_prefixes: tuple[str, ...] = ("arm/", "ee/"),
                 human_prefixes: tuple[str, ...] = ("giver/", "receiver/"), ignore_bodies: tuple[str, ...] = ()) -> None:
        self.model = m = _copy_model(model)
        body = [m.body(m.geom_bodyid[g]).name for g in range(m.ngeom)]
        self.robot = np.array([n.startswith(robot_prefixes) for n in body])
        # e.g. the object in the hand: it touches the pads in every state of the query
        self.ignored = np.array([n in ignore_bodies for n in body])
        self.human = np.array([n.startswith(human_prefixes) for n in body])
        m.geom_margin[self.human] = human_margin_m
        _only_robot_pairs(m, self.robot, self.ignored)
        self.qadr = np.array([m.jnt_qposadr[j] for j in arm_joints])
        self.lower, self.upper = m.jnt_range[arm_joints].T.copy()
        self.data = mujoco.MjData(m)
        self.checks = 0

    def set_scene_state(self, qpos_full: NDArray[np.float64]) -> None:
        """Everything but the arm (human, object, hand) is checked where it is in this state."""
        self.data.qpos[:] = qpos_full

    def is_valid(self, q: NDArray[np.float64]) -> bool:
        if np.any(q < self.lower) or np.any(q > self.upper):
            return False
        m, d = self.model, self.data
        d.qpos[self.qadr] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_collision(m, d)
        self.checks += 1
        for i in range(d.ncon):
            c = d.contact[i]
            g1, g2 = c.geom1, c.geom2
            if not (self.robot[g1] or self.robot[g2]):
                continue
            other = g2 if self.robot[g1] else g1
            if self.ignored[other]:
                continue
            # Within the margin of the human, or touching anything else.
            if self.human[other] or c.dist < 0:
                return False
        return True

    def colliding_geoms(self, q: NDArray[np.float64]) -> list[tuple[str, str]]:
        """For error messages: which robot geoms touch what at q."""
        self.is_valid(q)
        m, d = self.model, self.data
        return [(m.geom(c.geom1).name, m.geom(c.geom2).name) for c in d.contact[:d.ncon]
                if (self.robot[c.geom1] or self.robot[c.geom2]) and (self.human[c.geom1] or self.human[c.geom2] or c.dist < 0)]


def _only_robot_pairs(m: mujoco.MjModel, robot: NDArray[np.bool_], ignored: NDArray[np.bool_]) -> None:
    """Collision filter bits of the checker's model such that MuJoCo only makes the contacts a
    check reads: a robot geom against a geom that could touch some robot geom in the scene. The
    held object resting in the giver's fingers, the hand on the table: those contacts were all made
    and thrown away, and were most of a check's time."""
    ct, ca = m.geom_contype.copy(), m.geom_conaffinity.copy()
    rob = robot & ((ct | ca) != 0)
    r_ct = np.bitwise_or.reduce(ct[rob]) if rob.any() else 0
    r_ca = np.bitwise_or.reduce(ca[rob]) if rob.any() else 0
    touches_robot = ~robot & (((ct & r_ca) != 0) | ((ca & r_ct) != 0)) & ~ignored
    robot_bit, other_bit = 1 << 30, 1 << 30  # one bit no scene uses: robot contype x other conaffinity
    m.geom_contype[:] = 0
    m.geom_conaffinity[:] = 0
    m.geom_contype[rob] = robot_bit
    m.geom_conaffinity[touches_robot] = other_bit


def _copy_model(model: mujoco.MjModel) -> mujoco.MjModel:
    import copy

    return copy.copy(model)


class RRTConnectPlanner:
    """RRT-Connect in the arm's joint space; one planner per scene model, reusable across queries."""

    def __init__(self, checker: CollisionChecker, config: PlannerConfig = PlannerConfig()) -> None:
        from ompl import base as ob

        self.checker, self.config = checker, config
        n = len(checker.qadr)
        self._space = ob.RealVectorStateSpace(n)
        bounds = ob.RealVectorBounds(n)
        for i in range(n):
            bounds.setLow(i, float(checker.lower[i]))
            bounds.setHigh(i, float(checker.upper[i]))
        self._space.setBounds(bounds)
        self._n = n

    def plan(self, q_start: NDArray[np.float64], q_goal: NDArray[np.float64], seed: int = 0) -> PlanResult:
        from ompl import geometric as og

        t0 = time.perf_counter()
        n, chk = self._n, self.checker
        q_start, q_goal = np.asarray(q_start, float), np.asarray(q_goal, float)
        for name, q in (("start", q_start), ("goal", q_goal)):
            if q.shape != (n,) or not np.all(np.isfinite(q)):
                raise ConfigError(f"{name} must be {n} finite joint angles, got shape {q.shape}")
            if not chk.is_valid(q):
                hits = chk.colliding_geoms(q)
                why = f"in collision ({', '.join('-'.join(h) for h in hits[:3])})" if hits else "outside the joint limits"
                return PlanResult(solved=False, path_rad=np.zeros((0, n)), planning_time_s=time.perf_counter() - t0,
                                  reason=f"the {name} configuration is {why}")
        if self._edge_valid(q_start, q_goal):  # the straight line is free: no search needed
            return PlanResult(solved=True, path_rad=np.stack([q_start, q_goal]), planning_time_s=time.perf_counter() - t0)
        _seed_ompl_once(seed)
        ss = og.SimpleSetup(self._space)
        ss.setStateValidityChecker(lambda s: bool(chk.is_valid(np.fromiter((s[i] for i in range(n)), float, n))))
        si = ss.getSpaceInformation()
        extent = float(self._space.getMaximumExtent())
        si.setStateValidityCheckingResolution(self.config.check_resolution_rad / extent)
        start, goal = self._space.allocState(), self._space.allocState()
        for i in range(n):
            start[i], goal[i] = float(q_start[i]), float(q_goal[i])
        ss.setStartAndGoalStates(start, goal)
        ss.setPlanner(getattr(og, OMPL_PLANNERS[self.config.algorithm])(si))
        budget = self.config.time_budget_s - (time.perf_counter() - t0)
        status = ss.solve(max(budget, 1e-3))
        if not (bool(status) and ss.haveExactSolutionPath()):
            return PlanResult(solved=False, path_rad=np.zeros((0, n)), planning_time_s=time.perf_counter() - t0,
                              reason=f"no collision-free path within {self.config.time_budget_s:.2f} s")
        left = self.config.time_budget_s - (time.perf_counter() - t0)
        path = ss.getSolutionPath()
        if left > 0.01 and self.config.simplify_s > 0:  # OMPL reads a duration of 0 as "no limit"
            ss.simplifySolution(min(self.config.simplify_s, left))
            path = ss.getSolutionPath()
        elif left > 0.01:  # the smoothing is most of the simplifier's time, and the arm stops at waypoints anyway
            ps = ss.getPathSimplifier()
            ps.reduceVertices(path)
            ps.ropeShortcutPath(path)
        waypoints = np.array([[path.getState(k)[i] for i in range(n)] for k in range(path.getStateCount())])
        waypoints = shortcut(waypoints, self._edge_valid, np.random.default_rng(seed))
        return PlanResult(solved=True, path_rad=waypoints, planning_time_s=time.perf_counter() - t0)

    def _edge_valid(self, a: NDArray[np.float64], b: NDArray[np.float64]) -> bool:
        steps = max(2, int(np.ceil(np.abs(b - a).max() / self.config.check_resolution_rad)) + 1)
        return all(self.checker.is_valid(a + (b - a) * s) for s in np.linspace(0, 1, steps)[1:])


_OMPL_SEEDED = False


def _seed_ompl_once(seed: int) -> None:
    """OMPL takes one seed per process, before its first random number: the first query's seed
    makes a process's sequence of plans reproducible; later seeds only drive the shortcutting."""
    global _OMPL_SEEDED
    from ompl import util as ou

    if not _OMPL_SEEDED:
        ou.setLogLevel(ou.LogLevel.LOG_WARN)
        ou.RNG.setSeed(seed + 1)
        _OMPL_SEEDED = True


def shortcut(path: NDArray[np.float64], edge_valid: Callable[[NDArray[np.float64], NDArray[np.float64]], bool],
             rng: np.random.Generator, tries: int = 30) -> NDArray[np.float64]:
    """Random shortcutting: replace a stretch of the path by a straight edge wherever it is free."""
    points = [p for p in path]
    for _ in range(tries):
        if len(points) < 3:
            break
        i, j = sorted(rng.choice(len(points), 2, replace=False))
        if j - i < 2:
            continue
        if edge_valid(points[i], points[j]):
            points = points[:i + 1] + points[j:]
    return np.array(points)


@dataclass(frozen=True, kw_only=True)
class JointTrajectory:
    """A time-parameterised path: per segment a trapezoidal (or triangular) velocity profile,
    stopping at every waypoint, synchronised across joints so the arm moves along the straight
    joint-space segment that was collision-checked."""

    waypoints_rad: NDArray[np.float64]
    segment_times_s: NDArray[np.float64]  # start time of each waypoint, first 0

    @property
    def duration_s(self) -> float:
        return float(self.segment_times_s[-1])

    def sample(self, t_s: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Joint position and velocity at time t (clamped to the ends)."""
        T = self.segment_times_s
        if t_s <= 0:
            return self.waypoints_rad[0].copy(), np.zeros(self.waypoints_rad.shape[1])
        if t_s >= T[-1]:
            return self.waypoints_rad[-1].copy(), np.zeros(self.waypoints_rad.shape[1])
        k = int(np.searchsorted(T, t_s, side="right") - 1)
        a, b = self.waypoints_rad[k], self.waypoints_rad[k + 1]
        s, sd = _trapezoid(t_s - T[k], T[k + 1] - T[k])
        return a + s * (b - a), sd * (b - a)


def _trapezoid(t: float, duration: float) -> tuple[float, float]:
    """Normalised progress s(t) in [0, 1] and ds/dt for a profile with a third of the time
    accelerating, a third cruising and a third braking."""
    ta = duration / 3
    v = 1.0 / (duration - ta)  # peak ds/dt
    acc = v / ta
    if t < ta:
        return 0.5 * acc * t * t, acc * t
    if t < duration - ta:
        return 0.5 * acc * ta * ta + v * (t - ta), v
    r = duration - t
    return 1.0 - 0.5 * acc * r * r, acc * r


def time_parameterize(path_rad: NDArray[np.float64], velocity_limit_rps: NDArray[np.float64] | float | None = None,
                      acceleration_limit_rps2: float = ACCELERATION_LIMIT_RPS2) -> JointTrajectory:
    """Segment durations so that no joint exceeds its velocity or acceleration limit.

    With a third of each segment at peak speed, peak speed is 1.5 d / T and peak acceleration
    4.5 d / T^2 for a joint moving d; the segment takes the longest T any joint needs.
    """
    path = np.asarray(path_rad, float)
    if path.ndim != 2 or len(path) < 2:
        raise ConfigError(f"a path needs at least two waypoints, got shape {path.shape}")
    if velocity_limit_rps is None:  # the Panda's limits for a 7-joint arm, its slowest otherwise
        velocity_limit_rps = VELOCITY_LIMIT_RPS if path.shape[1] == 7 else VELOCITY_LIMIT_RPS.min()
    vmax = np.broadcast_to(np.asarray(velocity_limit_rps, float), path.shape[1:])
    times = [0.0]
    for a, b in zip(path[:-1], path[1:]):
        d = np.abs(b - a)
        T = max(float(np.max(1.5 * d / vmax)), float(np.sqrt(4.5 * d.max() / acceleration_limit_rps2)), 1e-3)
        times.append(times[-1] + T)
    return JointTrajectory(waypoints_rad=path, segment_times_s=np.array(times))
