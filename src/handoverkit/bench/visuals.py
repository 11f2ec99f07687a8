"""Pictures people would rather look at than read: colourised depth, segmentation, contact sheets."""
from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

ENTITY_COLORS = np.array([[0, 0, 0], [90, 90, 90], [150, 110, 70], [200, 200, 210], [240, 160, 120],
                          [120, 170, 240], [250, 220, 40]], dtype=np.uint8)


def depth_range(depth_m: NDArray) -> tuple[float, float]:
    """The 1st and 99th percentile of the valid depths (m): the range the colour map spans."""
    valid = depth_m > 0
    if not valid.any():
        return 0.0, 1.0
    return float(np.percentile(depth_m[valid], 1)), float(np.percentile(depth_m[valid], 99))


def colorize_depth(depth_m: NDArray, near_m: float | None = None, far_m: float | None = None) -> NDArray[np.uint8]:
    """Turbo colour map (near red, far blue); pixels without a reading are black."""
    from matplotlib import colormaps

    valid = depth_m > 0
    if not valid.any():
        return np.zeros((*depth_m.shape, 3), np.uint8)
    auto = depth_range(depth_m)
    lo = near_m if near_m is not None else auto[0]
    hi = far_m if far_m is not None else auto[1]
    t = np.clip((depth_m - lo) / max(hi - lo, 1e-6), 0, 1)
    rgb = (colormaps["turbo"](1 - t)[..., :3] * 255).astype(np.uint8)
    rgb[~valid] = 0
    return rgb


def colorize_entities(mask: NDArray[np.int32]) -> NDArray[np.uint8]:
    return ENTITY_COLORS[np.clip(mask, 0, len(ENTITY_COLORS) - 1)]


def save_png(path: Path, image: NDArray[np.uint8]) -> None:
    import imageio.v3 as iio

    path.parent.mkdir(parents=True, exist_ok=True)
    iio.imwrite(path, image)


def depth_colorbar(width_px: int, near_m: float, far_m: float, height_px: int = 26) -> NDArray[np.uint8]:
    """A horizontal colour bar for `colorize_depth`, labelled with its near and far ends in metres."""
    import cv2

    ramp = np.tile(np.linspace(near_m, far_m, width_px, dtype=np.float32), (12, 1))
    bar = np.zeros((height_px, width_px, 3), np.uint8)
    bar[:12] = colorize_depth(ramp, near_m, far_m)
    for text, x in ((f"{near_m:.2f} m", 2), (f"{far_m:.2f} m", width_px - 60), ("depth; black: no reading", width_px // 2 - 80)):
        cv2.putText(bar, text, (max(0, x), height_px - 3), cv2.FONT_HERSHEY_SIMPLEX, 0.38, (255, 255, 255), 1, cv2.LINE_AA)
    return bar


def titled(image: NDArray[np.uint8], title: str, footer: NDArray[np.uint8] | None = None) -> NDArray[np.uint8]:
    """The image with a title strip above it (and an optional strip below it)."""
    import cv2

    head = np.zeros((22, image.shape[1], 3), np.uint8)
    cv2.putText(head, title, (6, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1, cv2.LINE_AA)
    parts = [head, image] + ([footer] if footer is not None else [])
    return np.concatenate(parts, axis=0)


def side_by_side(*images: NDArray[np.uint8]) -> NDArray[np.uint8]:
    h = max(i.shape[0] for i in images)
    padded = [np.pad(i, ((0, h - i.shape[0]), (0, 0), (0, 0))) for i in images]
    return np.concatenate(padded, axis=1)
