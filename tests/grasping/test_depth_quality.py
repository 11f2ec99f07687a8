"""Depth-driven grasp quality on synthetic tabletop depth: objects kept, border parts, boxes too wide for the
80 mm opening and specks rejected, the gate and the geometric grasp on the object, the modes."""
import numpy as np
import pytest

from handoverkit.core.errors import ConfigError
from handoverkit.grasping.depth_quality import DepthQualityConfig, GripperGeometry, depth_quality, quality_for_mode

W, H = 320, 240
K = (262.5, 262.5, 159.5, 119.5)  # a PrimeSense's 525 px focal length at half resolution: 2.6 mm a pixel at 0.68 m
THETAS = (0.0, 45.0, 90.0, -45.0)


def tabletop(boxes, *, tilt_deg=12.0, dist_m=0.68, noise_m=0.0, seed=0, w=W, h=H, k=K):
    """Depth of a table `dist_m` below the camera (tilted about x) with boxes on it: (x_m, y_m, sx_m, sy_m,
    height_m) in the table's own x (image right) and y (image down) axes, centred under the optical axis."""
    t = np.radians(tilt_deg)
    down = np.array([0.0, np.sin(t), np.cos(t)])  # from the camera towards the table
    ex = np.array([1.0, 0.0, 0.0])
    ey = np.cross(down, ex)
    v, u = np.mgrid[0:h, 0:w].astype(float)
    rays = np.stack([(u - k[2]) / k[0], (v - k[3]) / k[1], np.ones_like(u)], axis=-1)
    rd = rays @ down
    depth = dist_m / rd * rays[..., 2]
    centre = dist_m * down
    for x, y, sx, sy, hb in boxes:
        tt = (dist_m - hb) / rd
        p = rays * tt[..., None] - centre + hb * down
        inside = (np.abs(p @ ex - x) <= sx / 2) & (np.abs(p @ ey - y) <= sy / 2)
        depth = np.where(inside, np.minimum(depth, tt * rays[..., 2]), depth)
    depth = depth + np.random.default_rng(seed).normal(0.0, noise_m, depth.shape)
    return depth.astype(np.float32)


def _pixel_of(x, y, hb=0.0, tilt_deg=12.0, dist_m=0.68):
    t = np.radians(tilt_deg)
    down = np.array([0.0, np.sin(t), np.cos(t)])
    ey = np.cross(down, [1.0, 0.0, 0.0])
    p = (dist_m - hb) * down + x * np.array([1.0, 0.0, 0.0]) + y * ey
    return K[0] * p[0] / p[2] + K[2], K[1] * p[1] / p[2] + K[3]


def _only(q, reason=None):
    comps = [c for c in q.components if reason is None or c.reason == reason]
    assert len(comps) == 1, q.components
    return comps[0]


def test_object_on_the_table_is_accepted_with_a_gate_and_a_geometric_grasp_on_it():
    depth = tabletop([(0.0, 0.0, 0.04, 0.10, 0.03)], noise_m=0.0014)  # 4 x 10 cm, 3 cm high
    q = depth_quality(depth, K, THETAS)
    assert q.plane is not None and q.plane.inlier_fraction > 0.8
    c = _only(q)
    assert c.accepted and c.reason == "" and c.area_m2 == pytest.approx(0.004, rel=0.15)
    assert c.height_m == pytest.approx(0.03, abs=0.004)
    on = q.labels == c.label
    assert q.gate.shape == (4, H, W) and q.gate.max() == pytest.approx(1.0, abs=0.1)
    assert (q.gate.max(axis=0) > 0)[~on].sum() == 0  # never off the object
    assert q.gate[0][on].max() > 0  # closing along image x: across the 4 cm side
    assert q.gate[2][on].max() == 0  # along image y: 10 cm, more than the opening
    (g,) = q.fallback
    assert on[g.pixel[1], g.pixel[0]]
    assert abs(g.theta_deg) < 10  # across the narrow side
    assert abs(g.pixel[0] - c.centroid_px[0]) < 5 and abs(g.pixel[1] - c.centroid_px[1]) < 10


def test_box_wider_than_the_opening_every_way_is_rejected():
    q = depth_quality(tabletop([(0.0, 0.0, 0.10, 0.10, 0.05)]), K, THETAS)
    assert _only(q).reason == "too wide" and not q.accepted and not q.gate.any() and not q.fallback
    # 72 mm across leaves less than the 5 mm clearance a side in the 80 mm opening; 60 mm fits
    assert _only(depth_quality(tabletop([(0.0, 0.0, 0.074, 0.074, 0.05)]), K, THETAS)).reason == "too wide"
    assert _only(depth_quality(tabletop([(0.0, 0.0, 0.06, 0.06, 0.05)]), K, THETAS)).accepted
    coarse = (131.0, 131.0, 79.5, 59.5)  # 5 mm a pixel: a corner cut at 45 deg must still not pass as a grasp
    q = depth_quality(tabletop([(0.0, 0.0, 0.10, 0.10, 0.05)], w=160, h=120, k=coarse), coarse, THETAS)
    assert _only(q).reason == "too wide"
    wide = GripperGeometry(opening_m=0.2)
    assert _only(depth_quality(tabletop([(0.0, 0.0, 0.10, 0.10, 0.05)]), K, THETAS,
                               DepthQualityConfig(gripper=wide))).accepted


def test_part_entering_from_the_border_is_rejected_and_never_gated():
    # The robot's hand: a tall block through the bottom edge; an object in the middle.
    depth = tabletop([(0.0, 0.13, 0.12, 0.10, 0.15), (0.0, -0.05, 0.04, 0.04, 0.03)])
    q = depth_quality(depth, K, THETAS)
    border, obj = _only(q, "border"), _only(q, "")
    assert obj.accepted and not border.accepted
    assert q.gate[:, q.labels == border.label].max() == 0
    assert q.border[-1].all() and q.border[:, 0].all()


def test_part_missing_depth_at_the_border_counts_as_border():
    # Too close for the sensor (< 0.5 m): no depth, the raised edge next to it would look like an object.
    depth = tabletop([(0.0, 0.13, 0.12, 0.10, 0.02)])
    depth[200:, 100:220] = 0.0
    q = depth_quality(depth, K, THETAS)
    assert q.border[210, 150] and not q.accepted


def test_robot_piece_cut_off_by_a_seam_of_dropped_pixels_is_still_border():
    depth = tabletop([(0.0, 0.13, 0.12, 0.10, 0.05)])
    rows = np.nonzero(depth[:, 160] < 0.64)[0]
    cut = rows.min() + 6
    depth[cut, :] = np.where(depth[cut, :] < 0.64, 0.0, depth[cut, :])  # a dropped edge across the finger
    q = depth_quality(depth, K, THETAS)
    assert len([c for c in q.components if c.area_px > 50]) == 2 and not q.accepted


def test_scattered_holes_do_not_chain_an_object_to_the_border():
    depth = tabletop([(0.0, 0.0, 0.04, 0.04, 0.03)], noise_m=0.0014)
    holes = np.random.default_rng(3).random(depth.shape) < 0.05
    depth[holes] = 0.0
    assert len(depth_quality(depth, K, THETAS).accepted) == 1


def test_specks_and_flat_things_are_not_objects():
    q = depth_quality(tabletop([(0.0, 0.0, 0.006, 0.006, 0.02), (0.05, 0.05, 0.05, 0.05, 0.002)]), K, THETAS)
    assert all(c.reason == "small" for c in q.components) and not q.accepted  # the 2 mm sheet is below 3 sigma


def test_two_objects_each_get_a_grasp_and_a_finger_needs_room_between_them():
    apart = depth_quality(tabletop([(-0.05, 0.0, 0.03, 0.03, 0.03), (0.05, 0.0, 0.03, 0.03, 0.03)]), K, THETAS)
    assert len(apart.accepted) == 2 and len(apart.fallback) == 2
    # 8 mm apart: no finger (14 mm) fits between them along x, so closing along x is out for both
    close = depth_quality(tabletop([(-0.0190, 0.0, 0.03, 0.03, 0.03), (0.0190, 0.0, 0.03, 0.03, 0.03)]), K, THETAS)
    assert len(close.accepted) == 2
    assert close.gate[0].max() == 0 and close.gate[2].max() > 0


def test_odd_size_nan_and_h_w_1_depth():
    k = (262.5, 262.5, 81.0, 30.0)
    depth = tabletop([(0.0, 0.0, 0.04, 0.04, 0.03)], w=163, h=119, k=k, noise_m=0.0014)
    depth[::7, ::5] = np.nan
    depth[::11, ::3] = 0.0
    q = depth_quality(depth[:, :, None], k, THETAS)
    assert q.labels.shape == (119, 163) and len(q.accepted) == 1


def test_modes():
    table = tabletop([(0.0, 0.0, 0.04, 0.04, 0.03)])
    assert quality_for_mode("off", table, K, THETAS) is None
    assert quality_for_mode("auto", table, K, THETAS) is not None
    # A hand-held view: no table under the object; auto keeps HANet's maps as they are, tabletop finds nothing.
    rough = np.random.default_rng(0).uniform(0.4, 1.5, (H, W)).astype(np.float32)
    assert quality_for_mode("auto", rough, K, THETAS) is None
    q = quality_for_mode("tabletop", rough, K, THETAS)
    assert q is not None and q.plane is None and not q.gate.any()
    empty = tabletop([])
    assert quality_for_mode("auto", empty, K, THETAS) is None
    with pytest.raises(ConfigError, match="accepted auto, tabletop, off"):
        quality_for_mode("table", table, K, THETAS)


def test_bad_config():
    with pytest.raises(ConfigError, match="opening"):
        GripperGeometry(opening_m=0.008)
    with pytest.raises(ConfigError, match="height_sigmas"):
        DepthQualityConfig(height_sigmas=0.0)
