"""The robot-to-human judge's orientation rules (the affordance seed's two rules)."""
import numpy as np

from handoverkit.bench.judges.robot_to_human import orientation_check
from handoverkit.core.geometry import axis_angle_to_quat, quat_to_matrix
from handoverkit.sim.objects import OBJECTS

RECEIVER = np.array([1.0, 0.0])
AT = np.array([0.5, 0.0, 1.0])


def _yaw(deg):
    return quat_to_matrix(axis_angle_to_quat(np.array([0, 0, 1.0]), np.radians(deg)))


def test_a_tool_is_correct_only_with_its_handle_towards_the_receiver():
    hammer = OBJECTS.get("hammer")  # handle at -x: turned 180 deg it points at the receiver (+x)
    good = orientation_check(hammer, _yaw(180), AT, RECEIVER)
    bad = orientation_check(hammer, _yaw(0), AT, RECEIVER)
    side = orientation_check(hammer, _yaw(90), AT, RECEIVER)
    assert good["rule"] == "handle-to-receiver" and good["correct"] and good["handle_deg"] < 15
    assert not bad["correct"] and bad["handle_deg"] > 150
    assert not side["correct"]


def test_a_ladle_is_a_tool_and_a_bowl_a_container():
    assert orientation_check(OBJECTS.get("ladle"), _yaw(180), AT, RECEIVER)["rule"] == "handle-to-receiver+upright"
    bowl = OBJECTS.get("bowl")
    assert orientation_check(bowl, _yaw(37), AT, RECEIVER)["correct"]  # any turn about the vertical
    tilted = quat_to_matrix(axis_angle_to_quat(np.array([1.0, 0, 0]), np.radians(50)))  # beyond 45
    out = orientation_check(bowl, tilted, AT, RECEIVER)
    assert out["rule"] == "upright" and not out["correct"] and abs(out["tilt_deg"] - 50) < 1


def test_a_mug_is_upright_with_its_handle_on_the_receivers_side():
    mug = OBJECTS.get("mug")  # handle at -x
    assert orientation_check(mug, _yaw(180), AT, RECEIVER)["correct"]
    assert not orientation_check(mug, _yaw(0), AT, RECEIVER)["correct"]
