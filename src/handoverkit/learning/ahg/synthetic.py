"""A tiny synthetic generator of handoverkit-dex/1 samples for tests and for training when no
simulated grasp data is there: partial views of boxes, cylinders and spheres (object frame) with
rule-made labels that depend on local geometry, so a network has something real to learn.

Not physics: the labels come from the width the hand would close across (w), the object's extent
along the approach (D) and where on the shape the point lies; the simulator's data generator
(learning/dex_data) is the real source. numpy only.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from handoverkit.core.geometry import matrix_to_quat, quat_multiply, quat_to_matrix
from handoverkit.learning.ahg.dataset import NUM_JOINTS, NUM_POINTS, TAXONOMIES, DexSamples, write_dex_dir

__all__ = ["farthest_point_indices", "make_synthetic", "write_synthetic"]

SURFACE_POINTS = 1536
NOISE_M = 0.001


def farthest_point_indices(points: np.ndarray, k: int, start: int = 0) -> np.ndarray:
    """k indices of iteratively farthest points of points (N x 3, N >= k), starting at `start`."""
    idx = np.empty(k, dtype=np.int64)
    dist = np.full(points.shape[0], np.inf)
    far = start
    for i in range(k):
        idx[i] = far
        dist = np.minimum(dist, ((points - points[far]) ** 2).sum(1))
        far = int(dist.argmax())
    return idx


def _box(rng: np.random.Generator, half: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Surface samples of a box: points, normals, and per point the face axis."""
    areas = np.array([half[1] * half[2], half[0] * half[2], half[0] * half[1]]).repeat(2)
    face = rng.choice(6, n, p=areas / areas.sum())
    axis, sign = face // 2, np.where(face % 2 == 0, 1.0, -1.0)
    p = rng.uniform(-1, 1, (n, 3)) * half
    p[np.arange(n), axis] = sign * half[axis]
    nrm = np.zeros((n, 3))
    nrm[np.arange(n), axis] = sign
    return p, nrm, axis


def _cylinder(rng: np.random.Generator, r: float, h: float, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Surface samples of a z-axis cylinder (radius r, half height h); part 0 side, 1 cap."""
    side = 2 * np.pi * r * 2 * h
    cap = rng.random(n) < 2 * np.pi * r * r / (side + 2 * np.pi * r * r)
    phi = rng.uniform(0, 2 * np.pi, n)
    rad = np.where(cap, r * np.sqrt(rng.random(n)), r)
    z = np.where(cap, np.where(rng.random(n) < 0.5, h, -h), rng.uniform(-h, h, n))
    p = np.stack([rad * np.cos(phi), rad * np.sin(phi), z], 1)
    nrm = np.where(cap[:, None], np.stack([0 * z, 0 * z, np.sign(z)], 1), np.stack([np.cos(phi), np.sin(phi), 0 * z], 1))
    return p, nrm, cap.astype(np.int64)


def _hand_quat(normal: np.ndarray, finger_hint: np.ndarray) -> np.ndarray:
    """tcp orientation: z = approach (-normal), x = the hint made orthogonal to z."""
    z = -normal
    x = finger_hint - z * (finger_hint @ z)
    if np.linalg.norm(x) < 1e-6:
        x = np.cross(z, [1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.cross(z, [0.0, 1.0, 0.0])
    x = x / np.linalg.norm(x)
    q = matrix_to_quat(np.stack([x, np.cross(z, x), z], 1))
    return q if q[0] >= 0 else -q


# Open and closed joint templates per taxonomy (order as in sim/effectors/dexterous.py):
# thumb opposition, CMC, MCP, IP, then abduction and three flexions per finger.
def _template(thumb: tuple[float, float, float, float], finger_flex: float, fingers: int) -> np.ndarray:
    q = np.zeros(NUM_JOINTS)
    q[:4] = thumb
    for f in range(fingers):
        q[4 + 4 * f + 1: 4 + 4 * f + 4] = finger_flex * np.array([1.0, 0.9, 0.6])
    return q


CLOSED = np.stack([_template((0.2, 0.3, 0.2, 0.1), 0.3, 4), _template((1.3, 0.6, 0.4, 0.3), 0.9, 1),
                   _template((1.3, 0.5, 0.4, 0.3), 0.8, 2), _template((1.5, 0.6, 0.5, 0.3), 0.7, 4),
                   _template((1.6, 0.8, 0.6, 0.5), 1.3, 4)])


def _sample(rng: np.random.Generator, rotate: bool = False) -> tuple[np.ndarray, ...]:
    kind = rng.integers(3)
    if kind == 0:
        half = rng.uniform(0.008, 0.06, 3)
        p, n, axis = _box(rng, half, SURFACE_POINTS)
    elif kind == 1:
        r, h = rng.uniform(0.006, 0.045), rng.uniform(0.025, 0.1)
        p, n, part = _cylinder(rng, r, h, SURFACE_POINTS)
    else:
        r = rng.uniform(0.015, 0.06)
        n = rng.normal(size=(SURFACE_POINTS, 3))
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        p = r * n
    view = rng.normal(size=3)
    view /= np.linalg.norm(view)
    seen = np.flatnonzero(n @ view > 0.05)  # convex: back-face culling is the exact visibility
    sel = seen[farthest_point_indices(p[seen], NUM_POINTS, int(rng.integers(len(seen))))]
    p, n = p[sel], n[sel]
    t = len(TAXONOMIES)
    g = np.zeros((NUM_POINTS, t), np.uint8)
    depth = np.zeros((NUM_POINTS, t))
    quat = np.zeros((NUM_POINTS, t, 4))
    quat[..., 0] = 1.0
    joints = np.zeros((NUM_POINTS, t, NUM_JOINTS))
    eye = np.eye(3)
    for i in range(NUM_POINTS):
        if kind == 0:
            a = axis[sel][i]
            others = [j for j in range(3) if j != a]
            close_ax = others[int(np.argmin(half[others]))]
            w, depth_extent = 2 * half[close_ax], 2 * half[a]
            edge = min(half[j] - abs(p[i, j]) for j in others)
            hint = eye[close_ax]
            flags = [0.02 <= w <= 0.08 and edge > 0.01, w <= 0.02 and depth_extent <= 0.03,
                     w <= 0.04 and edge < 0.015, False, 0.04 <= w <= 0.09 and depth_extent >= 0.04]
        elif kind == 1:
            cap = part[sel][i] == 1
            w, depth_extent = 2 * r, (2 * h if cap else 2 * r)
            hint = eye[0] if cap else eye[2]
            on_side_mid = not cap and abs(p[i, 2]) < h - 0.015
            flags = [False, on_side_mid and r <= 0.015, cap and r <= 0.02 and np.hypot(p[i, 0], p[i, 1]) > 0.6 * r,
                     cap and 0.02 <= r <= 0.045, on_side_mid and 0.02 <= r <= 0.045]
        else:
            w = depth_extent = 2 * r
            hint = eye[2]
            flags = [False, False, False, 0.02 <= r <= 0.045, r >= 0.035]
        closure = float(np.clip(1.0 - w / 0.1, 0.0, 1.0))
        for k in np.flatnonzero(flags):
            g[i, k] = 1
            depth[i, k] = [0.01, 0.005 + 0.1 * w, 0.005 + 0.1 * w, 0.3 * depth_extent, 0.5 * depth_extent][k]
            quat[i, k] = _hand_quat(n[i], eye[2] if k == 1 and kind == 1 else hint)
            joints[i, k] = closure * CLOSED[k]
    p = p + rng.normal(scale=NOISE_M, size=p.shape)
    if rotate:  # the whole sample seen in a random frame (as a camera's): R applied to all of it
        q_r = rng.normal(size=4)
        q_r /= np.linalg.norm(q_r)
        R = quat_to_matrix(q_r)
        p, n = p @ R.T, n @ R.T
        rotated = quat_multiply(q_r, quat.reshape(-1, 4).T).T.reshape(quat.shape)
        quat = np.where(g[..., None] == 1, rotated * np.sign(rotated[..., :1] + 1e-12), quat)
    return p, n, g, depth, quat, joints


def make_synthetic(count: int, seed: int = 0, rotate: bool = False) -> DexSamples:
    """`count` samples, deterministic for a seed: in the object frame, or with `rotate` each in a
    random frame (stored as frame "camera": a camera sees objects in any orientation)."""
    rng = np.random.default_rng(seed)
    parts = [_sample(rng, rotate) for _ in range(count)]
    f32 = np.float32
    return DexSamples(points=np.stack([s[0] for s in parts]).astype(f32), normals=np.stack([s[1] for s in parts]).astype(f32),
                      graspable=np.stack([s[2] for s in parts]), depth_m=np.stack([s[3] for s in parts]).astype(f32),
                      quat_wxyz=np.stack([s[4] for s in parts]).astype(f32),
                      joints_rad=np.stack([s[5] for s in parts]).astype(f32), frame="camera" if rotate else "object")


def write_synthetic(folder: str | Path, count: int, seed: int = 0, shard_size: int = 64, rotate: bool = False) -> Path:
    return write_dex_dir(folder, make_synthetic(count, seed, rotate), shard_size=shard_size,
                         generator="handoverkit.learning.ahg.synthetic", seed=seed, rotate=rotate)
