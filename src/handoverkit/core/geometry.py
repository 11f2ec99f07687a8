"""Poses and rotations.

Quaternions are (w, x, y, z) everywhere in handoverkit, the order MuJoCo uses. A transform named
`T_a_b` maps coordinates in frame b to frame a; positions are metres, angles radians.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

Vec3 = tuple[float, float, float]
QuatWXYZ = tuple[float, float, float, float]


def quat_normalize(q: ArrayLike) -> NDArray[np.float64]:
    q = np.asarray(q, dtype=float)
    n = np.linalg.norm(q)
    if not np.isfinite(n) or n < 1e-12:
        raise ValueError(f"quaternion {q} has no direction")
    unit: NDArray[np.float64] = q / n
    return unit


def quat_to_matrix(q: NDArray[np.float64]) -> NDArray[np.float64]:
    w, x, y, z = quat_normalize(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def matrix_to_quat(R: NDArray[np.float64]) -> NDArray[np.float64]:
    R = np.asarray(R, dtype=float)
    t = np.trace(R)
    if t > 0:
        s = 2.0 * np.sqrt(t + 1.0)
        q = [0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        q = [(R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s]
    elif R[1, 1] > R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        q = [(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s]
    else:
        s = 2.0 * np.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        q = [(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s]
    qa = np.array(q)
    return quat_normalize(qa if qa[0] >= 0 else -qa)


def quat_multiply(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Hamilton product; also of 4 x N arrays of quaternions (column by column)."""
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    ])


def axis_angle_to_quat(axis: ArrayLike, angle_rad: float) -> NDArray[np.float64]:
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    return np.concatenate([[np.cos(angle_rad / 2)], np.sin(angle_rad / 2) * axis])


def euler_xyz_to_quat(rx: float, ry: float, rz: float) -> NDArray[np.float64]:
    """Extrinsic rotations about world x, then y, then z (radians)."""
    qx = axis_angle_to_quat([1, 0, 0], rx)
    qy = axis_angle_to_quat([0, 1, 0], ry)
    qz = axis_angle_to_quat([0, 0, 1], rz)
    return quat_multiply(qz, quat_multiply(qy, qx))


def rotation_error_vec(q_target: NDArray[np.float64], q: NDArray[np.float64]) -> NDArray[np.float64]:
    """The rotation from `q` to `q_target` as a small-angle vector (IK's error): 2 x the vector part of
    q_target * conj(q), the shorter way round; quat_multiply's products and sums, in Python floats
    (the same IEEE operations as NumPy's scalars, several times faster, every control period)."""
    w1, x1, y1, z1 = (float(v) for v in q_target)
    w2, x2, y2, z2 = float(q[0]), -float(q[1]), -float(q[2]), -float(q[3])
    e = [w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
         w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
         w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
         w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2]
    if e[0] < 0:
        e = [-v for v in e]
    return 2.0 * np.array(e[1:])


def rotation_angle_rad(R_a: NDArray[np.float64], R_b: NDArray[np.float64]) -> float:
    """Angle of the rotation that takes R_a to R_b."""
    c = (np.trace(R_a.T @ R_b) - 1.0) / 2.0
    return float(np.arccos(np.clip(c, -1.0, 1.0)))


@dataclass(frozen=True, kw_only=True)
class Pose:
    """A rigid transform: position in metres and orientation as a (w, x, y, z) quaternion."""

    position_m: Vec3
    quat_wxyz: QuatWXYZ = (1.0, 0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        p = np.asarray(self.position_m, dtype=float)
        q = np.asarray(self.quat_wxyz, dtype=float)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise ValueError(f"position_m must be 3 finite numbers, got {self.position_m}")
        n = np.linalg.norm(q) if q.shape == (4,) else 0.0
        if q.shape != (4,) or not np.all(np.isfinite(q)) or n < 1e-9:
            raise ValueError(f"quat_wxyz must be 4 finite numbers, not all zero, got {self.quat_wxyz}")
        object.__setattr__(self, "position_m", tuple(p.tolist()))
        object.__setattr__(self, "quat_wxyz", tuple((q / n).tolist()))  # quat_normalize's division

    @staticmethod
    def from_matrix(T: NDArray[np.float64]) -> Pose:
        return Pose(position_m=tuple(T[:3, 3]), quat_wxyz=tuple(matrix_to_quat(T[:3, :3])))

    @property
    def rotation(self) -> NDArray[np.float64]:
        return quat_to_matrix(np.array(self.quat_wxyz))

    @property
    def matrix(self) -> NDArray[np.float64]:
        T = np.eye(4)
        T[:3, :3] = self.rotation
        T[:3, 3] = self.position_m
        return T

    def compose(self, other: Pose) -> Pose:
        """self * other: `other` expressed in the frame of `self`."""
        return Pose.from_matrix(self.matrix @ other.matrix)

    def inverse(self) -> Pose:
        return Pose.from_matrix(np.linalg.inv(self.matrix))

    def transform_points(self, points_m: NDArray[np.float64]) -> NDArray[np.float64]:
        """Points (N x 3, or one point of 3) given in this pose's frame, expressed in the frame the
        pose is given in: `T_world_camera.transform_points(p_camera)` is the points in the world."""
        p = np.asarray(points_m, dtype=float)
        if p.shape[-1:] != (3,) or p.ndim > 2:
            raise ValueError(f"points must be N x 3 or 3 values, got shape {p.shape}")
        out: NDArray[np.float64] = p @ self.rotation.T + np.asarray(self.position_m)
        return out
