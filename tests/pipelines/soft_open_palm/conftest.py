"""The soft pipelines' tests: a box lying on a tilted hand plane."""
import numpy as np
import pytest

from handoverkit.core.geometry import axis_angle_to_quat, quat_to_matrix
from handoverkit.core.observations import OrientedBox


def tilted_box_of(tilt_deg: float = 20.0, yaw_deg: float = 30.0) -> OrientedBox:
    """A 6 x 3 x 4 cm box lying on a hand plane tilted `tilt_deg` about world x, yawed in the plane."""
    R_plane = quat_to_matrix(axis_angle_to_quat(np.array([1.0, 0, 0]), np.radians(tilt_deg)))
    R_yaw = quat_to_matrix(axis_angle_to_quat(np.array([0, 0, 1.0]), np.radians(yaw_deg)))
    return OrientedBox(center_m=np.array([0.55, 0.0, 0.95]), R_frame_box=R_plane @ R_yaw,
                       extent_m=np.array([0.06, 0.03, 0.04]), frame="world")


@pytest.fixture
def tilted_box():
    """`tilted_box(tilt_deg=20, yaw_deg=30)`: a 6 x 3 x 4 cm world box on a tilted hand plane."""
    return tilted_box_of
