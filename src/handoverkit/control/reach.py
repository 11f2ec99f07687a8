"""Whether the arm reaches a pose, or a chain of them (a pre-grasp, then the grasp from there), from
some IK seeds: the one reachability check of every pipeline and of the spine's delivery pose.

A forward reach has several IK branches; the branch nearest the home pose is the one to use, so
seeds start at home (`ik_seeds`) and only then spread around it.
"""
from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from handoverkit.control.robots.base import IKSolution, Robot
from handoverkit.core.geometry import Pose

SEED_SPREAD_RAD = 0.5  # the spread of the seeds around home (each joint, one standard deviation)


def ik_seeds(robot: Robot, count: int, spread_rad: float = SEED_SPREAD_RAD, rng_seed: int = 0) -> Iterator[NDArray[np.float64]]:
    """`count` IK seeds: the home joints, then random ones around them within the joint limits
    (the same ones every call: a plan does not depend on what was planned before)."""
    q_home = robot.home_joints_rad
    lo, hi = robot.joint_limits_rad
    rng = np.random.default_rng(rng_seed)
    for attempt in range(count):
        yield q_home if attempt == 0 else np.clip(q_home + rng.normal(0, spread_rad, q_home.shape), lo, hi)


@dataclass(frozen=True)
class Reach:
    """The IK solutions of a chain of poses from the first seed that reached them all (else those of
    the last seed tried, up to the pose it missed)."""

    solutions: tuple[IKSolution, ...]
    length: int  # how many poses the chain has
    accepted: bool = True  # False: every pose converged, but the check on the whole chain refused it

    @property
    def reached(self) -> bool:
        return self.accepted and len(self.solutions) == self.length and all(s.converged for s in self.solutions)

    @property
    def missed_at(self) -> int:
        """The index of the first pose not reached (`length` when all were; the last pose when
        the chain's check refused it)."""
        missed = next((i for i, s in enumerate(self.solutions) if not s.converged), len(self.solutions))
        return self.length - 1 if missed == self.length and not self.accepted else missed

    @property
    def q_rad(self) -> NDArray[np.float64]:
        return self.solutions[-1].q_rad

    def __bool__(self) -> bool:
        return self.reached


def reach(robot: Robot, poses: Sequence[Pose], seeds: Iterable[NDArray[np.float64]],
          accept: Callable[[tuple[IKSolution, ...]], bool] | None = None) -> Reach:
    """Each seed in turn: the first pose solved from it, each next one from the solution before;
    the first seed whose chain converges throughout (and that `accept` takes) wins."""
    if not poses:
        raise ValueError("reach needs at least one pose")
    last = Reach((), len(poses))
    for seed in seeds:
        solved: list[IKSolution] = []
        q = seed
        for pose in poses:
            ik = robot.solve_ik(pose, q)
            solved.append(ik)
            if not ik.converged:
                break
            q = ik.q_rad
        chain = tuple(solved)
        converged = len(chain) == len(poses) and chain[-1].converged
        last = Reach(chain, len(poses), accepted=not converged or accept is None or accept(chain))
        if last.reached:
            return last
    return last


def first_reached(robot: Robot, candidates: Iterable[Pose], seeds: Sequence[NDArray[np.float64]]) -> Pose | None:
    """The first of `candidates` the arm reaches from one of `seeds`."""
    return next((pose for pose in candidates if reach(robot, (pose,), seeds)), None)


__all__ = ["Reach", "first_reached", "ik_seeds", "reach"]
