"""The top-down grasp on the part not meant for the receiver."""
import numpy as np
import pytest

from handoverkit.core.errors import PlanningError
from handoverkit.grasping.utility_grasp import plan_utility_grasp

TABLE_Z = 0.75


def _box(lo, hi, label, n=600, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(lo, hi, size=(n, 3)), np.full(n, label, np.uint8)


def _cloud(*parts):
    pts = np.vstack([p for p, _ in parts])
    lab = np.concatenate([labels for _, labels in parts])
    return pts, lab


def test_a_hammer_is_taken_by_its_head_clear_of_the_handle():
    handle = _box((0.0, -0.014, TABLE_Z), (0.22, 0.014, TABLE_Z + 0.02), 1, seed=1)  # grasp
    head = _box((0.22, -0.04, TABLE_Z), (0.25, 0.04, TABLE_Z + 0.028), 5, seed=2)  # pound
    pts, lab = _cloud(handle, head)
    g = plan_utility_grasp(pts, lab, table_z_m=TABLE_Z)
    p = np.asarray(g.grasp.position_m)
    assert g.part == "utility"
    assert 0.22 <= p[0] <= 0.25 and g.width_m <= 0.08 - 0.016
    assert np.linalg.norm(pts[lab == 1][:, :2] - p[:2], axis=1).min() >= 0.02  # off the handle
    assert p[2] >= TABLE_Z + 0.012  # the fingertips stay above the table
    R = g.grasp.rotation
    assert R[2, 2] == pytest.approx(-1.0, abs=1e-6)  # approach straight down


def test_a_flat_blade_falls_back_to_the_handle_end_next_to_it():
    handle = _box((-0.10, -0.01, TABLE_Z), (0.0, 0.01, TABLE_Z + 0.016), 1, seed=3)
    blade = _box((0.0, -0.04, TABLE_Z), (0.12, 0.04, TABLE_Z + 0.002), 6, seed=4)  # support, too flat and wide
    pts, lab = _cloud(handle, blade)
    g = plan_utility_grasp(pts, lab, table_z_m=TABLE_Z)
    assert g.part == "handle-end"
    assert -0.045 <= g.grasp.position_m[0] <= -0.01  # near the blade, most of the handle left free


def test_an_object_wider_than_the_jaws_everywhere_is_a_planning_error():
    rng = np.random.default_rng(5)  # a round 16 cm puck: no corner to pinch, every chord too long
    r, a = 0.08 * np.sqrt(rng.uniform(0, 1, 3000)), rng.uniform(0, 2 * np.pi, 3000)
    pts = np.column_stack([r * np.cos(a), r * np.sin(a), rng.uniform(TABLE_Z, TABLE_Z + 0.05, 3000)])
    with pytest.raises(PlanningError, match="fits between the jaws"):
        plan_utility_grasp(pts, np.full(3000, 5, np.uint8), table_z_m=TABLE_Z)


def test_a_long_box_is_taken_across_its_narrow_side_not_at_a_corner():
    pts, lab = _box((0.0, -0.025, TABLE_Z), (0.14, 0.025, TABLE_Z + 0.05), 5, n=3000, seed=6)
    g = plan_utility_grasp(pts, lab, table_z_m=TABLE_Z)
    closing = g.grasp.rotation[:, 1]
    assert abs(closing[1]) > 0.95  # across the 5 cm side
    assert 0.02 < g.grasp.position_m[0] < 0.12  # the pads backed by the box, not hanging over an end
    assert 0.045 <= g.width_m <= 0.052


def test_a_ring_whose_middle_is_empty_is_still_planned():
    rng = np.random.default_rng(7)  # a 6 cm ring of a 1.2 cm rod: its centroid has no point near it
    a = rng.uniform(0, 2 * np.pi, 2000)
    r = 0.03 + rng.uniform(-0.006, 0.006, 2000)
    pts = np.column_stack([r * np.cos(a), r * np.sin(a), TABLE_Z + rng.uniform(0, 0.03, 2000)])
    g = plan_utility_grasp(pts, np.full(2000, 5, np.uint8), table_z_m=TABLE_Z)
    assert g.width_m < 0.03  # across the rod, not the whole ring


def test_bad_input_is_a_clear_error():
    with pytest.raises(PlanningError, match="at least 10"):
        plan_utility_grasp(np.zeros((3, 3)), np.zeros(3), table_z_m=TABLE_Z)
    with pytest.raises(PlanningError, match="N x 3"):
        plan_utility_grasp(np.zeros((20, 2)), np.zeros(20), table_z_m=TABLE_Z)
