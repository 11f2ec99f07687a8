"""Straight tool lines: the cached line is the direct interpolation to the last bit."""
import dataclasses

import numpy as np
import pytest

from handoverkit.control.motion import CartesianMove, JointTour, PoseLine, min_jerk
from handoverkit.core.geometry import Pose, matrix_to_quat, quat_to_matrix


def _direct(a: Pose, b: Pose, s: float) -> Pose:
    qa, qb = matrix_to_quat(a.rotation), matrix_to_quat(b.rotation)
    if np.dot(qa, qb) < 0:
        qb = -qb
    theta = np.arccos(np.clip(np.dot(qa, qb), -1.0, 1.0))
    R = a.rotation if theta < 1e-6 else quat_to_matrix((np.sin((1 - s) * theta) * qa + np.sin(s * theta) * qb) / np.sin(theta))
    p = (1 - s) * np.array(a.position_m) + s * np.array(b.position_m)
    return Pose(position_m=tuple(p), quat_wxyz=tuple(matrix_to_quat(R)))


def test_the_line_matches_the_direct_slerp_for_far_near_and_equal_orientations():
    rng = np.random.default_rng(0)
    for k in range(300):
        a = Pose(position_m=tuple(rng.normal(size=3)), quat_wxyz=tuple(rng.normal(size=4)))
        q = np.array(a.quat_wxyz) + (rng.normal(size=4) * 1e-4 if k % 3 == 1 else 0.0)
        b = a if k % 3 == 0 else Pose(position_m=tuple(rng.normal(size=3)),
                                      quat_wxyz=tuple(q if k % 3 == 1 else rng.normal(size=4)))
        line = PoseLine(a, b)
        for s in (0.0, 0.3, 0.77, 1.0):
            assert line.at(s) == _direct(a, b, s)


def test_a_move_is_fixed_once_made():
    a = Pose(position_m=(0.0, 0.0, 0.0))
    b = Pose(position_m=(1.0, 0.0, 0.0), quat_wxyz=(0.0, 0.0, 0.0, 1.0))
    move = CartesianMove(start=a, goal=b, t0_s=0.0, duration_s=2.0)
    assert move.pose_at(1.0) == _direct(a, b, min_jerk(0.5))
    with pytest.raises(dataclasses.FrozenInstanceError):
        move.goal = a  # type: ignore[misc]  # re-aiming is Motion.retarget's: a new move on the same clock


def test_a_joint_tour_is_minimum_jerk_then_settles():
    q0, q1 = np.zeros(3), np.array([1.0, -0.5, 0.25])
    tour = JointTour(q0_rad=q0, q1_rad=q1, t0_s=2.0, duration_s=1.0, settle_s=0.5)
    np.testing.assert_array_equal(tour.q_at(2.0), q0)
    np.testing.assert_allclose(tour.q_at(2.5), 0.5 * q1)
    np.testing.assert_allclose(tour.q_at(9.0), q1)
    assert not tour.settled(3.2) and tour.settled(3.5)
