"""The one reachability check: chains of poses from IK seeds, on the kinematic FakeRobot."""
import numpy as np
import pytest

from handoverkit.control.reach import first_reached, ik_seeds, reach
from handoverkit.control.robots.fake import FakeRobot
from handoverkit.core.geometry import Pose


@pytest.fixture
def robot():
    return FakeRobot()


def _at(robot, distance_m):
    base = np.asarray(robot.base_pose().position_m)
    return Pose(position_m=tuple(base + [distance_m, 0.0, 0.0]))


def test_seeds_start_at_home_and_repeat(robot):
    seeds = list(ik_seeds(robot, 4))
    np.testing.assert_array_equal(seeds[0], robot.home_joints_rad)
    lo, hi = robot.joint_limits_rad
    assert all(np.all((s >= lo) & (s <= hi)) for s in seeds)
    np.testing.assert_array_equal(np.array(seeds), np.array(list(ik_seeds(robot, 4))))


def test_a_chain_is_reached_when_every_pose_is(robot):
    near, far = _at(robot, 0.3), _at(robot, robot.reach_m + 0.5)
    ok = reach(robot, (near, near), ik_seeds(robot, 2))
    assert ok and ok.reached and ok.missed_at == 2 and len(ok.solutions) == 2
    missed = reach(robot, (near, far), ik_seeds(robot, 3))
    assert not missed and missed.missed_at == 1
    assert reach(robot, (far, near), ik_seeds(robot, 3)).missed_at == 0


def test_a_refused_chain_is_missed_at_its_last_pose(robot):
    near = _at(robot, 0.3)
    refused = reach(robot, (near, near), ik_seeds(robot, 3), accept=lambda chain: False)
    assert not refused and refused.missed_at == 1
    calls = []
    second = reach(robot, (near,), ik_seeds(robot, 3), accept=lambda chain: calls.append(1) or len(calls) == 2)
    assert second and len(calls) == 2  # the second seed's chain was taken


def test_first_reached_takes_the_first_reachable_candidate(robot):
    far, near = _at(robot, robot.reach_m + 0.5), _at(robot, 0.3)
    assert first_reached(robot, (far, near, _at(robot, 0.2)), (robot.home_joints_rad,)) is near
    assert first_reached(robot, (far,), (robot.home_joints_rad,)) is None


def test_an_empty_chain_is_refused(robot):
    with pytest.raises(ValueError, match="at least one pose"):
        reach(robot, (), ik_seeds(robot, 1))
