"""The robot-to-human pick and presentation choices (grasp.py), pure functions."""
import numpy as np
import pytest

from handoverkit.core.geometry import Pose
from handoverkit.grasping.orientation import orientation_satisfies_rule
from handoverkit.pipelines.robot_to_human.grasp import above, pick_poses, presentation_candidates, rule_orientations


@pytest.mark.parametrize("labels,category", [(frozenset({1, 5}), "hammer"), (frozenset({1, 4}), "mug"),
                                             (frozenset({4, 7}), "bowl")])
def test_every_rule_orientation_satisfies_the_rule(labels, category):
    candidates = list(rule_orientations(labels))
    assert len(candidates) >= 5
    assert all(orientation_satisfies_rule(category, R) for R in candidates)


def test_the_pick_tries_the_grasp_and_its_half_turn_from_above():
    grasp = Pose(position_m=(0.5, 0.1, 0.8))
    first, turned = pick_poses(grasp)
    assert first.position_m == turned.position_m == grasp.position_m
    assert np.allclose(first.rotation, np.eye(3)) and np.allclose(turned.rotation, np.diag([-1.0, -1.0, 1.0]))
    assert above(grasp, 0.1).position_m == pytest.approx((0.5, 0.1, 0.9))


def test_the_presentation_puts_the_object_centre_at_the_midpoint_first_then_nearby():
    location, centre_tool = np.array([1.0, 0.0, 1.1]), np.array([0.0, 0.0, 0.05])
    orientations = [np.eye(3), np.diag([1.0, -1.0, -1.0])]
    poses = presentation_candidates(location, np.eye(3), orientations, np.eye(4), centre_tool)
    assert len(poses) == 5 * len(orientations)
    for pose, where, _ in poses:
        assert np.allclose(np.asarray(pose.position_m) + pose.rotation @ centre_tool, where)
    assert [np.allclose(w, location) for _, w, _ in poses] == [True, True] + [False] * 8
