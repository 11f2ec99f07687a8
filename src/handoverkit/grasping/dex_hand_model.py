"""A kinematic model of the 20-joint robot hand as capsules and a palm box, for collision checks
against measured points (the dexterous seed, 002, Sec. V-D: "recover the hand mesh from the grasp
and compute the SDF between it and the human hand points").

A pipeline may not import the simulator, but a robot's planner knows its hand's geometry as a real
one knows its URDF: the numbers below are the hand's published dimensions, the same as the
simulated hand's (sim/effectors/dexterous.py); tests/grasping/test_dex_filter.py checks every
capsule against the MuJoCo model at random joint angles, so the two cannot drift apart unnoticed.

Frames: "base" is the hand's mounting frame (palm along +z, palm normal +x, thumb on +y); the
model answers in the tool frame (tcp: z = the approach, out of the palm; x along the fingers),
which is the frame AHG-Net's grasp poses are given for. Joint order as the hand's (thumb, index,
middle, ring, little; each the abduction or opposition, then three flexions).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from handoverkit.core.errors import ConfigError
from handoverkit.core.geometry import axis_angle_to_quat, quat_to_matrix

PALM_HALF_M = (0.0125, 0.045, 0.045)  # thickness (x), width (y), length (z)
FLANGE_H_M = 0.02
PALM_TOP_Z_M = FLANGE_H_M + 2 * PALM_HALF_M[2]
TCP_POS_M = (PALM_HALF_M[0] + 0.03, 0.0, 0.081)
R_BASE_TCP = np.array([[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]])  # tcp axes as columns, in base
# (knuckle y, knuckle drop below the palm top, phalanx lengths, radius) of index, middle, ring, little
FINGERS = ((0.0285, 0.000, (0.045, 0.025, 0.021), 0.0085), (0.0095, -0.002, (0.048, 0.028, 0.022), 0.0085),
           (-0.0095, 0.000, (0.045, 0.026, 0.021), 0.0082), (-0.0285, 0.006, (0.040, 0.023, 0.019), 0.0078))
THUMB_LENGTHS_M, THUMB_RADIUS_M = (0.045, 0.035, 0.028), 0.0095
THUMB_SPLAY_RAD = 1.48
THUMB_POS_M = (0.003, 0.017, 0.014)
CHAINS = ("th", "ff", "mf", "rf", "lf")


@dataclass(frozen=True, kw_only=True)
class HandShape:
    """The hand at one joint configuration, in the tcp frame: capsules (segment ends and radius)
    and the palm box (centre, axes as columns, half extents)."""

    capsule_a_m: NDArray[np.float64]  # K x 3
    capsule_b_m: NDArray[np.float64]  # K x 3
    capsule_radius_m: NDArray[np.float64]  # K
    capsule_names: tuple[str, ...]
    palm_center_m: NDArray[np.float64]  # 3
    palm_axes: NDArray[np.float64]  # 3 x 3
    palm_half_m: NDArray[np.float64]  # 3


def _rot(axis: ArrayLike, angle: float) -> NDArray[np.float64]:
    return quat_to_matrix(axis_angle_to_quat(np.asarray(axis, float), float(angle)))


def _thumb_flat_frame() -> NDArray[np.float64]:
    s, c = np.sin(THUMB_SPLAY_RAD), np.cos(THUMB_SPLAY_RAD)
    return np.stack([[0.0, -c, s], [1.0, 0.0, 0.0], [0.0, s, c]], axis=1)


def _chain(origin: NDArray[np.float64], R0: NDArray[np.float64], first_axis: NDArray[np.float64],
           q: NDArray[np.float64], lengths: tuple[float, ...], radius: float,
           prefix: str) -> list[tuple[str, NDArray[np.float64], NDArray[np.float64], float]]:
    """The three links of one finger, in the base frame: the first body carries the abduction and
    the first flexion (composed in that order, as MuJoCo composes a body's joints), each link runs
    along its body's +z and flexes about its +y."""
    R = R0 @ _rot(first_axis, q[0])
    p = origin.copy()
    out = []
    for k in range(3):
        R = R @ _rot((0.0, 1.0, 0.0), q[k + 1])
        end = lengths[k] - radius if k == 2 else lengths[k]  # the distal cap ends at the fingertip
        out.append((f"{prefix}_{k}", p.copy(), p + R[:, 2] * end, radius))
        p = p + R[:, 2] * lengths[k]
    return out


def hand_shape(q_rad: ArrayLike) -> HandShape:
    """The hand's capsules and palm at the 20 joint angles `q_rad`, in the tcp frame."""
    q = np.asarray(q_rad, dtype=float)
    if q.shape != (20,) or not np.all(np.isfinite(q)):
        raise ConfigError(f"a hand configuration is 20 finite joint angles, got shape {q.shape}")
    flat = _thumb_flat_frame()
    links = _chain(np.array(THUMB_POS_M), flat, flat.T @ np.array([0.0, 0.0, -1.0]), q[0:4], THUMB_LENGTHS_M,
                   THUMB_RADIUS_M, "th")
    for i, (y, drop, lengths, radius) in enumerate(FINGERS):
        links += _chain(np.array([0.0, y, PALM_TOP_Z_M - drop]), np.eye(3), np.array([-1.0, 0.0, 0.0]),
                        q[4 + 4 * i:8 + 4 * i], lengths, radius, CHAINS[i + 1])
    tcp = np.array(TCP_POS_M)
    to_tcp = R_BASE_TCP.T  # base vectors into the tcp frame
    a = np.array([to_tcp @ (p - tcp) for _, p, _, _ in links])
    b = np.array([to_tcp @ (p - tcp) for _, _, p, _ in links])
    palm_center = to_tcp @ (np.array([0.0, 0.0, FLANGE_H_M + PALM_HALF_M[2]]) - tcp)
    return HandShape(capsule_a_m=a, capsule_b_m=b, capsule_radius_m=np.array([r for *_, r in links]),
                     capsule_names=tuple(n for n, *_ in links), palm_center_m=palm_center, palm_axes=to_tcp,
                     palm_half_m=np.array(PALM_HALF_M))


def signed_distance(shape: HandShape, points_m: ArrayLike) -> NDArray[np.float64]:
    """The signed distance (m; negative inside) from each point (N x 3, tcp frame) to the hand: the
    minimum over the capsules' and the palm box's exact distance fields."""
    p = np.atleast_2d(np.asarray(points_m, dtype=float))
    if p.shape[0] == 0:
        return np.zeros(0)
    ab = shape.capsule_b_m - shape.capsule_a_m  # K x 3
    ap = p[:, None, :] - shape.capsule_a_m[None]  # N x K x 3
    t = np.clip((ap * ab[None]).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-12)[None], 0.0, 1.0)
    d_caps = np.linalg.norm(ap - t[..., None] * ab[None], axis=-1) - shape.capsule_radius_m[None]
    local = (p - shape.palm_center_m) @ shape.palm_axes  # in the palm box's axes
    excess = np.abs(local) - shape.palm_half_m
    outside = np.linalg.norm(np.maximum(excess, 0.0), axis=1)
    inside = np.minimum(excess.max(axis=1), 0.0)
    return np.minimum(d_caps.min(axis=1), outside + inside)


__all__ = ["CHAINS", "HandShape", "hand_shape", "signed_distance"]
