"""A container's pose from its points' geometry: the axis from the table, the handle from what
sticks out of the body (perception/container_pose.py)."""
import math

import numpy as np
import pytest

from handoverkit.core.errors import ConfigError, PerceptionError
from handoverkit.perception.container_pose import ContainerConfig, container_pose

TABLE_Z = 0.75


def _side_view(points, towards):
    """The half of a cloud a camera in direction `towards` (horizontal) sees, roughly."""
    centre = points[:, :2].mean(axis=0)
    return points[(points[:, :2] - centre) @ towards[:2] > -0.01]


def _mug(rng, centre, handle_az, radius=0.04, height=0.09, handle_out=0.025):
    """A cylinder standing on the table with a loop handle at azimuth `handle_az`."""
    a, z = rng.uniform(-math.pi, math.pi, 4000), rng.uniform(0, height, 4000)
    body = np.c_[centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a), TABLE_Z + z]
    t = rng.uniform(0, math.pi, 400)  # a half loop in the vertical plane through the axis
    r = radius + handle_out * np.sin(t)
    hz = TABLE_Z + height / 2 + 0.03 * np.cos(t)
    w = rng.uniform(-0.006, 0.006, 400)  # the handle's width
    d = np.array([math.cos(handle_az), math.sin(handle_az)])
    n = np.array([-d[1], d[0]])
    handle = np.c_[centre[0] + r * d[0] + w * n[0], centre[1] + r * d[1] + w * n[1], hz]
    pts = np.vstack([body, handle]) + rng.normal(0, 0.001, (4400, 3))
    return _side_view(pts, np.array([math.cos(handle_az + 0.5), math.sin(handle_az + 0.5), 0.0]))


@pytest.mark.parametrize("handle_deg", [-170, -60, 0, 45, 120])
def test_a_mugs_handle_is_found_and_the_frame_puts_it_at_minus_x(handle_deg):
    rng = np.random.default_rng(handle_deg + 200)
    got = container_pose(_mug(rng, (0.3, -0.2), math.radians(handle_deg)), table_z_m=TABLE_Z)
    assert got.handle_azimuth_rad is not None
    err = (math.degrees(got.handle_azimuth_rad) - handle_deg + 180) % 360 - 180
    assert abs(err) < 10
    R = got.T_world_object.rotation
    assert R[2, 2] == pytest.approx(1.0)  # upright
    to_handle = np.array([math.cos(math.radians(handle_deg)), math.sin(math.radians(handle_deg)), 0.0])
    assert float(-R[:, 0] @ to_handle) > math.cos(math.radians(10))
    assert np.allclose(got.T_world_object.position_m[:2], (0.3, -0.2), atol=0.005)
    assert got.radius_m == pytest.approx(0.04, abs=0.003)


def test_no_handle_on_a_plain_cup_or_a_tapered_bowl_with_stray_points():
    rng = np.random.default_rng(3)
    a, z = rng.uniform(-math.pi, math.pi, 5000), rng.uniform(0, 0.07, 5000)
    r = 0.045 + 0.35 * z  # a bowl widening upwards
    bowl = np.c_[0.25 + r * np.cos(a), -0.2 + r * np.sin(a), TABLE_Z + z] + rng.normal(0, 0.001, (5000, 3))
    stray = np.c_[rng.uniform(0.1, 0.4, 40), rng.uniform(-0.35, -0.05, 40), TABLE_Z + rng.uniform(0.01, 0.05, 40)]
    for pts in (bowl, np.vstack([_side_view(bowl, np.array([1.0, 0, 0])), stray])):
        got = container_pose(pts, table_z_m=TABLE_Z)
        assert got.handle_azimuth_rad is None
        assert got.T_world_object.rotation[2, 2] == pytest.approx(1.0)
    cup = _mug(rng, (0.2, -0.25), 1.0, handle_out=0.0)  # no loop sticks out
    assert container_pose(cup, table_z_m=TABLE_Z).handle_azimuth_rad is None


def test_too_few_points_and_bad_settings_are_clear_errors():
    with pytest.raises(PerceptionError, match="points of the container above the table"):
        container_pose(np.array([[0.0, 0.0, TABLE_Z + 0.05]] * 5), table_z_m=TABLE_Z)
    with pytest.raises(ConfigError, match="handle_min_m"):
        ContainerConfig(handle_min_m=0.05, handle_max_m=0.03)


def test_what_sticks_out_all_round_is_no_handle():
    """A ridge round half the body (as a tapered bowl's wall beside a straight one) sticks out
    as much as a handle, but on no one side: only the concentration gate refuses it."""
    rng = np.random.default_rng(5)
    a, z = rng.uniform(-math.pi, math.pi, 4000), rng.uniform(0, 0.09, 4000)
    body = np.c_[0.04 * np.cos(a), 0.04 * np.sin(a), TABLE_Z + z]
    b, bz = rng.uniform(-math.pi / 2, math.pi / 2, 300), rng.uniform(0.02, 0.07, 300)
    ridge = np.c_[0.062 * np.cos(b), 0.062 * np.sin(b), TABLE_Z + bz]
    pts = np.vstack([body, ridge]) + rng.normal(0, 0.001, (4300, 3))
    assert container_pose(pts, table_z_m=TABLE_Z).handle_azimuth_rad is None
    loose = ContainerConfig(min_concentration=0.1)
    assert container_pose(pts, table_z_m=TABLE_Z, config=loose).handle_azimuth_rad is not None
