"""The dexterous grasp choice and closure (grasp.py), pure functions."""
import numpy as np
import pytest

from handoverkit.pipelines.dexterous import DexterousAhgConfig
from handoverkit.pipelines.dexterous.grasp import finger_targets, object_center_m, toward_robot


def test_the_giver_to_robot_direction_is_fixed_for_a_known_side_and_else_from_the_object_to_the_base():
    pts = np.array([[0.6, 0.2, 1.0], [0.6, 0.2, 1.1]])
    assert toward_robot("frontal", np.zeros(3), pts).tolist() == [-1.0, 0.0, 0.0]
    assert toward_robot("lateral", np.zeros(3), pts).tolist() == [0.0, -1.0, 0.0]
    d = toward_robot("auto", np.array([0.0, 0.2, 0.8]), pts)
    assert d == pytest.approx([-1.0, 0.0, 0.0])  # horizontal, toward the base


def test_the_object_centre_is_the_middle_of_the_seen_extent_not_the_median():
    pts = np.vstack([np.zeros((90, 3)), np.tile([0.1, 0.0, 0.0], (10, 1))])  # most points at one end
    assert object_center_m(pts)[0] == pytest.approx(0.05)


def test_a_finger_held_back_stops_and_presses_a_little_further_the_others_go_on():
    cfg = DexterousAhgConfig()
    q0, q1 = np.zeros(20), np.ones(20)
    stopped: dict = {}
    q = finger_targets(q0, q1, 1.0, np.ones(20), stopped, cfg)  # every joint where it was sent
    assert stopped == {} and np.allclose(q, 1.0)
    measured = np.full(20, 0.45)  # mid-closure the servo lags its target by up to its speed x servo_lag_s
    assert finger_targets(q0, q1, 0.5, measured, stopped, cfg)[0] == 0.5 and stopped == {}
    measured = np.ones(20)
    measured[4:8] = 0.1  # the closure's end: the second finger is 0.9 rad short, held back
    q = finger_targets(q0, q1, 1.0, measured, stopped, cfg)
    assert set(stopped) == {1} and np.allclose(q[4:8], 0.1 + cfg.squeeze_rad) and np.allclose(q[:4], 1.0)
    q = finger_targets(q0, q1, 1.0, np.ones(20), stopped, cfg)  # it keeps its stop
    assert np.allclose(q[4:8], 0.1 + cfg.squeeze_rad) and np.allclose(q[8:], 1.0)
