"""The simulated receiver takes a presented object by the part a person would use."""
import numpy as np
import pytest

from handoverkit.core.geometry import Pose
from handoverkit.sim.objects import OBJECTS
from handoverkit.sim.receiver_take import take_point
from handoverkit.sim.scene import build_scene
from handoverkit.sim.scenes import SCENES
from handoverkit.sim.world import SimWorld

pytestmark = pytest.mark.sim


@pytest.fixture(scope="module")
def receiver():
    world = SimWorld(build_scene(SCENES.get("robot-to-human-hammer")), seed=0)
    yield world.receiver
    world.close()


def _hammer_pose(receiver, handle_towards_receiver: bool) -> Pose:
    """The hammer level in front of the receiver, its handle (object -x) towards or away from them."""
    rest = receiver.reach_point_m()
    towards = rest[:2] / np.linalg.norm(rest[:2])  # from the robot base out to the receiver
    x_axis = -towards if handle_towards_receiver else towards
    yaw = np.arctan2(x_axis[1], x_axis[0])
    centre = rest - 0.12 * np.array([*towards, 0.0])
    return Pose(position_m=tuple(centre), quat_wxyz=(np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)))


def test_a_hammer_offered_handle_first_is_taken_by_the_handle(receiver):
    obj = OBJECTS.get("hammer")
    T = _hammer_pose(receiver, handle_towards_receiver=True)
    head = T.rotation @ np.array([0.135, 0, 0]) + np.asarray(T.position_m)  # the robot holds the head
    take = take_point(obj, T, head, receiver)
    assert take is not None and take.part == "handle" and take.by_holding_part
    # the end of the handle nearest the person, not its middle
    assert np.linalg.norm(take.position_m - receiver.shoulder_m()) < np.linalg.norm(np.asarray(T.position_m) - receiver.shoulder_m())


def test_nothing_under_the_jaws_or_out_of_reach_is_taken(receiver):
    obj = OBJECTS.get("hammer")
    T = _hammer_pose(receiver, handle_towards_receiver=True)
    far = Pose(position_m=(0.0, 0.0, 1.0), quat_wxyz=T.quat_wxyz)  # over the robot base, beyond any reach
    assert take_point(obj, far, np.zeros(3), receiver) is None
    # the jaws on the handle's middle: the handle's ends are still free to take
    take = take_point(obj, T, np.asarray(T.position_m), receiver)
    assert take is not None and np.linalg.norm(take.position_m - np.asarray(T.position_m)) >= 0.06
