"""The soft open-palm grasp (grasp.py): the pose from a box and the hand plane, pure functions."""
import numpy as np
import pytest

from handoverkit.core.errors import ConfigError
from handoverkit.core.geometry import Pose, axis_angle_to_quat
from handoverkit.core.observations import OrientedBox
from handoverkit.pipelines import PIPELINES
from handoverkit.pipelines.soft_open_palm.grasp import box_to_world, grasp_rotation, plan_soft_grasp, tilt_about_tool_y


def test_the_grasp_z_is_against_the_hand_normal_and_y_along_the_shortest_in_plane_side(tilted_box):
    box = tilted_box()
    R = grasp_rotation(box)
    normal, minor = box.R_frame_box[:, 2], box.R_frame_box[:, 1]
    assert np.allclose(R.T @ R, np.eye(3), atol=1e-9) and np.isclose(np.linalg.det(R), 1.0)
    assert np.allclose(R[:, 2], -normal)  # the approach goes into the palm
    assert abs(R[:, 1] @ minor) == pytest.approx(1.0)  # y along the 3 cm side
    assert R[:, 0] @ [1.0, 0, 0] > 0  # of the two signs, the fingers toward the preferred direction
    assert grasp_rotation(box, preferred_x=np.array([-1.0, 0, 0]))[:, 0] @ [1.0, 0, 0] < 0


def test_the_plan_sits_at_the_offset_above_the_centre_and_descends_past_the_hand_plane(tilted_box):
    box = tilted_box()
    plan = plan_soft_grasp(box, offset_m=0.08, below_plane_m=0.02)
    n = box.R_frame_box[:, 2]
    assert np.allclose(plan.hand_normal, n)
    assert np.allclose(plan.above.position_m, box.center_m + 0.08 * n)
    assert plan.descent_m == pytest.approx(0.08 + 0.02 + 0.02)  # offset + half the 4 cm height + margin
    deepest = np.asarray(plan.deepest.position_m)
    assert np.allclose(deepest, box.center_m - 0.04 * n)  # 2 cm under the plane (the box's bottom face)
    assert np.allclose(plan.above.rotation, plan.deepest.rotation)
    with pytest.raises(ConfigError):
        plan_soft_grasp(OrientedBox(center_m=box.center_m, R_frame_box=box.R_frame_box, extent_m=box.extent_m,
                                    frame="camera"), offset_m=0.08, below_plane_m=0.0)


def test_a_tilted_approach_dips_the_fingers_toward_the_palm_and_still_descends_along_the_normal(tilted_box):
    box = tilted_box()
    flat = plan_soft_grasp(box, offset_m=0.08, below_plane_m=0.02)
    tilted = plan_soft_grasp(box, offset_m=0.08, below_plane_m=0.02, tilt_rad=np.radians(20))
    n = box.R_frame_box[:, 2]
    assert np.allclose(tilted.above.position_m, flat.above.position_m)  # same positions along the normal
    assert np.allclose(tilted.deepest.position_m, flat.deepest.position_m)
    R0, R = flat.above.rotation, tilted.above.rotation
    assert np.allclose(R[:, 1], R0[:, 1])  # turned about the tool y axis
    assert R[:, 0] @ -n == pytest.approx(np.sin(np.radians(20)))  # the fingers point 20 deg into the palm
    assert np.allclose(R @ tilt_about_tool_y(np.radians(20)).T[:, 2], -n)  # the descent direction, tool frame
    assert np.allclose(tilt_about_tool_y(0.0), np.eye(3))
    with pytest.raises(ConfigError, match="60 deg"):
        plan_soft_grasp(box, offset_m=0.08, below_plane_m=0.02, tilt_rad=np.radians(70))
    with pytest.raises(ConfigError, match="approach_tilt_deg"):
        PIPELINES.get("soft-open-palm").config(approach_tilt_deg=90.0)


def test_a_camera_frame_box_goes_to_the_world(tilted_box):
    box = tilted_box()
    T = Pose(position_m=(0.3, -0.3, 1.5), quat_wxyz=tuple(axis_angle_to_quat(np.array([1.0, 0, 0]), 2.2)))
    cam = OrientedBox(center_m=T.rotation.T @ (box.center_m - np.asarray(T.position_m)),
                      R_frame_box=T.rotation.T @ box.R_frame_box, extent_m=box.extent_m, frame="camera")
    back = box_to_world(cam, T)
    assert back.frame == "world" and np.allclose(back.center_m, box.center_m)
    assert np.allclose(back.R_frame_box, box.R_frame_box)


def test_round_boxes_lay_the_fingers_along_the_given_direction(tilted_box):
    from handoverkit.pipelines.soft_open_palm.grasp import rotation_with_fingers_along

    box = tilted_box()
    R = rotation_with_fingers_along(box, np.array([1.0, 0.2, 0.0]))
    assert np.allclose(R.T @ R, np.eye(3), atol=1e-9) and np.isclose(np.linalg.det(R), 1.0)
    assert np.allclose(R[:, 2], -box.R_frame_box[:, 2])
    assert R[:, 0] @ [1.0, 0.2, 0.0] > 0.9
    plan = plan_soft_grasp(box, offset_m=0.08, below_plane_m=0.02, rotation=R)
    assert np.allclose(plan.above.rotation, R, atol=1e-9)


def test_a_tall_box_raises_the_approach_so_the_closing_hand_clears_it():
    from handoverkit.pipelines.soft_open_palm.grasp import approach_offset_m

    flat = OrientedBox(center_m=np.zeros(3), R_frame_box=np.eye(3), extent_m=np.array([0.06, 0.03, 0.02]), frame="world")
    tall = OrientedBox(center_m=np.zeros(3), R_frame_box=np.eye(3), extent_m=np.array([0.06, 0.03, 0.12]), frame="world")
    assert approach_offset_m(flat, offset_m=0.08, closing_reach_m=0.04, clearance_m=0.02) == 0.08
    assert approach_offset_m(tall, offset_m=0.08, closing_reach_m=0.04, clearance_m=0.02) == pytest.approx(0.12)


def test_a_round_box_lays_the_fingers_along_the_giver_hand_first(tilted_box):
    from handoverkit.pipelines.soft_open_palm.grasp import grasp_rotations

    box = tilted_box(tilt_deg=0.0, yaw_deg=0.0)
    hand_x = np.array([0.0, 1.0, 0.0])
    long_first = grasp_rotations(box, hand_x, round_ratio=0.75)  # 3 / 6: not round
    assert len(long_first) == 6 and np.allclose(long_first[0], grasp_rotation(box, np.array([1.0, 0.0, 0.0])))
    round_first = grasp_rotations(box, hand_x, round_ratio=0.4)
    assert round_first[0][:, 0] @ -hand_x == pytest.approx(1.0)  # fingers toward the giver's wrist
    assert len(grasp_rotations(box, None, round_ratio=0.4)) == 4
    # fingers within 45 deg of the giver's hand axis only: of the six, the two along the hand and the
    # seed's pair about the other side (this box's long side lies across the hand)
    along = grasp_rotations(box, hand_x, round_ratio=0.75, max_across_hand_deg=45.0)
    assert len(along) == 4 and all(abs(R[:, 0] @ hand_x) == pytest.approx(1.0) for R in along)
    unknown_hand = grasp_rotations(box, None, round_ratio=0.75, max_across_hand_deg=45.0)  # nothing to filter by
    assert len(unknown_hand) == 4 and all(np.allclose(a, b) for a, b in zip(unknown_hand, long_first))


def test_the_pinch_preshape_is_the_most_closed_pinch_that_clears_the_object():
    from handoverkit.pipelines.soft_open_palm.grasp import pinch_preshape

    box = OrientedBox(center_m=np.zeros(3), R_frame_box=np.eye(3), extent_m=np.array([0.06, 0.03, 0.04]), frame="world")
    gaps = (0.10, 0.08, 0.05, 0.02)  # at closures 0, 1/3, 2/3, 1
    assert pinch_preshape(box, gaps, margin_m=0.015) == pytest.approx(1 / 3)  # needs 6 cm
    assert pinch_preshape(box, gaps, margin_m=0.05) == 0.0  # none is wide enough
    # tips that meet at 2/3 and swing apart again in free air: the parted posture is no pre-shape
    assert pinch_preshape(box, (0.10, 0.04, 0.0, 0.08), margin_m=0.005) == pytest.approx(1 / 3)
