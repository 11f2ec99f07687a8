"""Object crops of the affordance renders, sized as real crops are, and image-space domain randomisation.

Real affordance images (UMD's tool images, a detector's object boxes) show one object filling
most of a square crop; the project's renders show whole tables with objects on ~3 % of the
pixels. `object_boxes` finds each object of a render (connected non-background labels, parts of
one object merged by a small dilation) and `sample_crop` cuts a square around one: tight
(object side / crop side in [1 / `tight_margin`]) most of the time, and with some context
(`context_margin`) otherwise, so that a first pass over a whole frame still finds objects that
fill less of it. `photometric` then randomises what a camera adds (exposure, gamma, white
balance, saturation, hue, blur, sensor noise, JPEG compression, grey), and `geometric` flips
and turns by quarter turns (a tool lies any way round on a table).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import ConfigError


@dataclass(frozen=True, kw_only=True)
class CropConfig:
    size_px: int = 128  # the network's training input, square
    tight_margin: tuple[float, float] = (1.1, 1.6)  # crop side / object's longer box side
    context_margin: tuple[float, float] = (1.8, 3.5)
    context_prob: float = 0.25
    min_object_px: int = 150  # objects smaller than this in the render are skipped (too few pixels to learn)
    centre_jitter: float = 0.1  # of the crop side

    def __post_init__(self) -> None:
        if self.size_px < 32 or self.size_px % 32:
            raise ConfigError(f"size_px must be a multiple of 32, at least 32, got {self.size_px}")
        for name in ("tight_margin", "context_margin"):
            lo, hi = getattr(self, name)
            if not 1.0 <= lo <= hi <= 8.0:
                raise ConfigError(f"{name} must satisfy 1 <= low <= high <= 8, got {(lo, hi)}")
        if not 0.0 <= self.context_prob <= 1.0 or not 0.0 <= self.centre_jitter <= 0.5 or self.min_object_px < 1:
            raise ConfigError("context_prob must be in [0, 1], centre_jitter in [0, 0.5], min_object_px >= 1")


def object_boxes(labels: NDArray[np.uint8], min_px: int = 150) -> list[tuple[int, int, int, int]]:
    """(x0, y0, x1, y1) pixel boxes (exclusive ends) of the objects in an H x W label image."""
    import cv2

    fg = (labels > 0).astype(np.uint8)
    merged = cv2.dilate(fg, np.ones((5, 5), np.uint8))  # the parts of one object touch after a 2 px growth
    n, comp = cv2.connectedComponents(merged, connectivity=8)
    boxes = []
    for k in range(1, n):
        v, u = np.nonzero((comp == k) & (fg > 0))  # the object's own pixels, not the grown ones
        if len(u) >= min_px:
            boxes.append((int(u.min()), int(v.min()), int(u.max()) + 1, int(v.max()) + 1))
    return boxes


def crop_square(image: NDArray, cx: float, cy: float, side: float, size_px: int, nearest: bool) -> NDArray:
    """A side x side square centred at (cx, cy), resized to size_px; outside the image is mirrored."""
    import cv2

    scale = size_px / side
    # An affine warp does crop, pad and resize in one step, at any centre and scale.
    m = np.array([[scale, 0.0, size_px / 2 - scale * cx], [0.0, scale, size_px / 2 - scale * cy]], np.float64)
    interp = cv2.INTER_NEAREST if nearest else (cv2.INTER_AREA if scale < 1 else cv2.INTER_LINEAR)
    return cv2.warpAffine(image, m, (size_px, size_px), flags=interp, borderMode=cv2.BORDER_REFLECT_101)


def sample_crop(rgb: NDArray[np.uint8], labels: NDArray[np.uint8], box: tuple[int, int, int, int],
                config: CropConfig, rng: np.random.Generator) -> tuple[NDArray[np.uint8], NDArray[np.uint8]]:
    """One randomised square crop of the object in `box`: (size x size x 3 RGB, size x size labels)."""
    x0, y0, x1, y1 = box
    margin = config.context_margin if rng.uniform() < config.context_prob else config.tight_margin
    side = max(x1 - x0, y1 - y0) * rng.uniform(*margin)
    cx = 0.5 * (x0 + x1) + rng.uniform(-1, 1) * config.centre_jitter * side
    cy = 0.5 * (y0 + y1) + rng.uniform(-1, 1) * config.centre_jitter * side
    return (crop_square(rgb, cx, cy, side, config.size_px, nearest=False),
            crop_square(labels, cx, cy, side, config.size_px, nearest=True))


def photometric(rgb: NDArray[np.uint8], rng: np.random.Generator) -> NDArray[np.uint8]:
    """What a real camera does to an image, drawn at random: H x W x 3 uint8 in, the same out."""
    import cv2

    x: NDArray = rgb.astype(np.float32) / 255.0
    x = x * rng.uniform(0.8, 1.2, 3)  # white balance
    x = x * rng.uniform(0.55, 1.45) + rng.uniform(-0.12, 0.12)  # exposure, black level
    x = np.clip(x, 0.0, 1.0) ** rng.uniform(0.7, 1.4)  # gamma
    hsv = cv2.cvtColor(x.astype(np.float32), cv2.COLOR_RGB2HSV)  # H in degrees
    hsv[..., 0] = (hsv[..., 0] + rng.uniform(-18, 18)) % 360.0
    hsv[..., 1] = np.clip(hsv[..., 1] * rng.uniform(0.5, 1.4), 0.0, 1.0)
    x = cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB)
    if rng.uniform() < 0.1:
        x = np.repeat(x.mean(axis=2, keepdims=True), 3, axis=2)
    if rng.uniform() < 0.4:
        x = cv2.GaussianBlur(x, (0, 0), rng.uniform(0.3, 1.3))
    x = x + rng.normal(0.0, rng.uniform(0.0, 0.04), x.shape).astype(np.float32)
    out: NDArray = np.clip(x * 255.0 + 0.5, 0, 255).astype(np.uint8)
    if rng.uniform() < 0.6:  # real data sets come as JPEG
        ok, buf = cv2.imencode(".jpg", out, [cv2.IMWRITE_JPEG_QUALITY, int(rng.integers(35, 95))])
        if ok:
            out = cv2.imdecode(buf, cv2.IMREAD_UNCHANGED)
    return out


def geometric(rgb: NDArray, labels: NDArray, rng: np.random.Generator) -> tuple[NDArray, NDArray]:
    """The same random flip and quarter turn applied to an image and its labels."""
    k = int(rng.integers(4))
    rgb, labels = np.rot90(rgb, k), np.rot90(labels, k)
    if rng.uniform() < 0.5:
        rgb, labels = rgb[:, ::-1], labels[:, ::-1]
    return np.ascontiguousarray(rgb), np.ascontiguousarray(labels)


__all__ = ["CropConfig", "crop_square", "geometric", "object_boxes", "photometric", "sample_crop"]
