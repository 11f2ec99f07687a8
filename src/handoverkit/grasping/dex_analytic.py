"""An analytic five-finger grasp planner on a partial object cloud, the model-free comparison for
AHG-Net (the seed's Table V compares learned planners; this one stands for the primitive /
eigengrasp searches that precede them).

Search. Approach directions evenly over the half sphere facing away from the robot (the hand
moves from the robot's side towards the object: `approach . toward_robot <= 0`, which the seed's
85 deg filter keeps); per direction the tcp goes to the first object point met along it near the
cloud's centroid line (the surface the palm faces), 0, 1.5 or 3 cm past it (the data set's
depths: the tcp is 3 cm in front of the palm); the hand's roll puts the fingers across the object's
longest principal axis (PCA of the points) and at 90, 180 and 270 deg from there; each taxonomy's
pre-shape and grasp joints.

Score (geometric). The pre-shape may not enter the cloud (3 mm); at the grasp joints, a finger
touches when the cloud comes within 1 cm of it (a finger stops on contact, so a closure that
passes through the partial cloud touches it too). The thumb must touch, against at least one
other finger; the score is the fraction of the taxonomy's closing fingers that touch, times
exp(-palm gap / 3 cm): a grasp that wraps close to the palm ranks first; among equals, the one
whose approach points most directly away from the robot (x (3 + cos) / 4: the arm reaches it
most easily, and the giver's hand lies least across it).
"""
from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import ObservationError
from handoverkit.grasping.dex_filter import DexGrasp
from handoverkit.grasping.dex_hand_model import CHAINS, HandShape, hand_shape, signed_distance
from handoverkit.grasping.dex_planner_base import DexGraspPlanner, PlannerContext

DIRECTIONS = 48  # over the whole sphere; about half face away from the robot
DEPTHS_M = (0.0, 0.015, 0.03)
ROLLS_DEG = (0.0, 90.0, 180.0, 270.0)
LINE_RADIUS_M = 0.02  # the points around the centroid line that the palm may face first
CONTACT_M = 0.01
PRESHAPE_PENETRATION_M = 0.003
PALM_SCALE_M = 0.03
MAX_POINTS = 256
MIN_POINTS = 16
CLOSING_RAD = 0.3  # a finger whose joints move less than this in all from pre-shape to grasp stays out


def fibonacci_sphere(n: int) -> NDArray[np.float64]:
    k = np.arange(n) + 0.5
    phi = np.arccos(1 - 2 * k / n)
    theta = np.pi * (1 + 5**0.5) * k
    return np.stack([np.cos(theta) * np.sin(phi), np.sin(theta) * np.sin(phi), np.cos(phi)], axis=1)


def _chain_distances(shape: HandShape, local: NDArray[np.float64]) -> NDArray[np.float64]:
    """The smallest signed distance (m) of the points to each of the five chains' capsules."""
    ab = shape.capsule_b_m - shape.capsule_a_m
    ap = local[:, None, :] - shape.capsule_a_m[None]
    t = np.clip((ap * ab[None]).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-12)[None], 0.0, 1.0)
    d = (np.linalg.norm(ap - t[..., None] * ab[None], axis=-1) - shape.capsule_radius_m[None]).min(axis=0)
    names = [n.split("_")[0] for n in shape.capsule_names]
    return np.array([min(float(d[i]) for i, n in enumerate(names) if n == c) for c in CHAINS])


def _palm_gap(shape: HandShape, local: NDArray[np.float64]) -> float:
    q = (local - shape.palm_center_m) @ shape.palm_axes
    excess = np.abs(q) - shape.palm_half_m
    return float((np.linalg.norm(np.maximum(excess, 0.0), axis=1) + np.minimum(excess.max(axis=1), 0.0)).min())


def hand_frames(points: NDArray[np.float64], toward_robot: NDArray[np.float64]):
    """(tcp position, rotation with columns x, y, z = approach, the object point faced) per pose."""
    centroid = points.mean(axis=0)
    _, vecs = np.linalg.eigh(np.cov((points - centroid).T))
    major = vecs[:, 2]
    toward = np.asarray(toward_robot, float) / max(float(np.linalg.norm(toward_robot)), 1e-9)
    for a in fibonacci_sphere(DIRECTIONS):
        if float(a @ toward) > 0.0:
            continue
        rel = points - centroid
        off_line = np.linalg.norm(rel - np.outer(rel @ a, a), axis=1)
        near = points[off_line < LINE_RADIUS_M]
        near = near if len(near) >= 3 else points
        faced = near[int(np.argmin(near @ a))]
        x0 = major - (major @ a) * a
        if np.linalg.norm(x0) < 1e-3:  # approaching along the long axis: any roll
            x0 = vecs[:, 1] - (vecs[:, 1] @ a) * a
        # The fingers close about the tcp's y axis: x across the long axis wraps it.
        x0 = np.cross(a, x0 / np.linalg.norm(x0))
        y0 = np.cross(a, x0)
        for roll in np.radians(ROLLS_DEG):
            x = np.cos(roll) * x0 + np.sin(roll) * y0
            rotation = np.stack([x, np.cross(a, x), a], axis=1)
            for depth in DEPTHS_M:
                yield faced + depth * a, rotation, faced


class AnalyticDexPlanner(DexGraspPlanner):
    name = "analytic"

    def __init__(self, context: PlannerContext) -> None:
        if not context.taxonomies:
            raise ObservationError("the analytic planner needs the taxonomies' joints")
        self.taxonomies = context.taxonomies
        self.shapes = [(t, hand_shape(t.initial_rad), hand_shape(t.final_rad),
                        np.array([np.abs(t.final_rad[4 * k:4 * k + 4] - t.initial_rad[4 * k:4 * k + 4]).sum() > CLOSING_RAD
                                  for k in range(5)])) for t in context.taxonomies]

    def propose(self, points_m: NDArray[np.float64], *, viewpoint_m: NDArray[np.float64],
                toward_robot: NDArray[np.float64]) -> list[DexGrasp]:
        pts = np.asarray(points_m, float)
        if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < MIN_POINTS:
            raise ObservationError(f"the analytic planner needs at least {MIN_POINTS} object points (N x 3), "
                                   f"got shape {pts.shape}")
        if len(pts) > MAX_POINTS:
            pts = pts[np.linspace(0, len(pts) - 1, MAX_POINTS).astype(np.int64)]
        toward = np.asarray(toward_robot, float) / max(float(np.linalg.norm(toward_robot)), 1e-9)
        out: list[DexGrasp] = []
        for position, rotation, faced in hand_frames(pts, toward_robot):
            local = (pts - position) @ rotation
            for tax, initial, final, closing in self.shapes:
                if float(signed_distance(initial, local).min()) < -PRESHAPE_PENETRATION_M:
                    continue
                touch = _chain_distances(final, local) < CONTACT_M
                if not touch[0] or not touch[1:][closing[1:]].any():
                    continue
                score = float(touch[closing].sum() / max(int(closing.sum()), 1))
                score *= float(np.exp(-max(_palm_gap(final, local), 0.0) / PALM_SCALE_M))
                score *= (3.0 - float(rotation[:, 2] @ toward)) / 4.0
                out.append(DexGrasp(taxonomy=tax.name, score=score, position_m=position, rotation=rotation,
                                    joints_rad=np.asarray(tax.final_rad, float), point_m=faced))
        return sorted(out, key=lambda g: -g.score)


__all__ = ["AnalyticDexPlanner", "fibonacci_sphere", "hand_frames"]
