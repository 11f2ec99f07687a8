"""Camera-roll augmentation for HANet training samples.

A camera rolled about its optical axis sees the same scene turned in the image, and HANet's four
maps are grasp orientations measured in the image, so a turn by k x 45 deg is an exact relabelling:
the map of orientation theta becomes the map of theta + k x 45 deg. A mirror image (theta -> -theta)
is the left-hand giver the sites already hold. The training sites are photographed upright, while
the seed's HA-Rotated test set rolls the camera by 0, 45, 90 and -45 deg; these turns let a net see
those views without new renders. Pixels that a turn brings in from outside the frame read as no
colour, no depth (0, the sensor's "no reading") and no label (ignored by the loss).
"""
from __future__ import annotations

import numpy as np

from handoverkit.learning.hanet.dataset import IGNORE, THETAS_DEG

__all__ = ["roll_sample", "random_roll"]

_STEP_DEG = 45.0


# The relabelling below assumes the maps are 0, 45, 90, 135 (= -45) deg in that order.
assert [t % 180 for t in THETAS_DEG] == [i * _STEP_DEG for i in range(len(THETAS_DEG))]


def roll_sample(rgb: np.ndarray, depth_m: np.ndarray, labels: np.ndarray, *, turns: int,
                mirror: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One sample (H x W x 3, H x W, 4 x H x W) mirrored left-right (if `mirror`), then turned
    counter-clockwise as seen on screen by `turns` x 45 deg about the image centre, at the same size.

    Nearest-pixel sampling: depth is never blended across an object's edge and labels stay 0/1/255.
    """
    h, w = depth_m.shape
    n = len(THETAS_DEG)
    if mirror:
        rgb, depth_m, labels = rgb[:, ::-1], depth_m[:, ::-1], labels[:, :, ::-1]
        labels = labels[[(-i) % n for i in range(n)]]  # theta -> -theta
    turns %= 2 * n
    if turns:
        a = np.deg2rad(_STEP_DEG * turns)
        cu, cv = (w - 1) / 2.0, (h - 1) / 2.0
        v, u = np.mgrid[0:h, 0:w].astype(np.float64)
        du, dv = u - cu, v - cv
        # Where each output pixel comes from: the inverse of the on-screen counter-clockwise turn
        # (image v points down, so the screen's turn has the opposite sign in (u, v)).
        su = np.rint(cu + np.cos(a) * du - np.sin(a) * dv).astype(np.int64)
        sv = np.rint(cv + np.sin(a) * du + np.cos(a) * dv).astype(np.int64)
        inside = (su >= 0) & (su < w) & (sv >= 0) & (sv < h)
        su, sv = np.clip(su, 0, w - 1), np.clip(sv, 0, h - 1)
        rgb = np.where(inside[..., None], rgb[sv, su], 0).astype(rgb.dtype)
        depth_m = np.where(inside, depth_m[sv, su], 0).astype(depth_m.dtype)
        moved = np.where(inside[None], labels[:, sv, su], IGNORE).astype(labels.dtype)
        labels = moved[[(i - turns) % n for i in range(n)]]  # new map of theta + k x 45 = old map of theta
    return np.ascontiguousarray(rgb), np.ascontiguousarray(depth_m), np.ascontiguousarray(labels)


def random_roll(rgb: np.ndarray, depth_m: np.ndarray, labels: np.ndarray,
                rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A batch (N x ...) with each sample mirrored or not and turned by a random multiple of 45 deg."""
    out = [roll_sample(rgb[i], depth_m[i], labels[i], turns=int(rng.integers(8)), mirror=bool(rng.integers(2)))
           for i in range(rgb.shape[0])]
    return np.stack([o[0] for o in out]), np.stack([o[1] for o in out]), np.stack([o[2] for o in out])
