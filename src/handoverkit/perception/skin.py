"""Skin segmentation by thresholds in YCbCr (the dexterous seed, 002, V-A).

The seed tunes thresholds in YCbCr without publishing them; the defaults are the widely used
Chai & Ngan (1999) skin cluster, Cr in [133, 173] and Cb in [77, 127], on the full-range
ITU-R BT.601 conversion OpenCV's COLOR_RGB2YCrCb uses. Skin-coloured objects (wood, cardboard)
pass the test too: the seed names this limitation.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from handoverkit.core.errors import ConfigError, SensorError


@dataclass(frozen=True, kw_only=True)
class SkinThresholds:
    """Inclusive YCbCr bounds (0-255) and an optional morphological opening to drop speckle."""

    cr_min: int = 133
    cr_max: int = 173
    cb_min: int = 77
    cb_max: int = 127
    y_min: int = 0  # raise to ignore very dark pixels, whose chroma is unreliable
    y_max: int = 255
    opening_px: int = 0  # side of the square opening element; 0 = no opening

    def __post_init__(self) -> None:
        for lo, hi in (("cr_min", "cr_max"), ("cb_min", "cb_max"), ("y_min", "y_max")):
            a, b = getattr(self, lo), getattr(self, hi)
            if not (0 <= a <= b <= 255):
                raise ConfigError(f"{lo}/{hi} must satisfy 0 <= {lo} <= {hi} <= 255, got {a}, {b}")
        if not (isinstance(self.opening_px, int) and 0 <= self.opening_px <= 31):
            raise ConfigError(f"opening_px must be an integer in [0, 31], got {self.opening_px!r}")


def rgb_to_ycbcr(rgb: NDArray[np.uint8]) -> NDArray[np.float64]:
    """H x W x 3 (Y, Cb, Cr) of an RGB image, full range: Y = .299 R + .587 G + .114 B,
    Cr = .713 (R - Y) + 128, Cb = .564 (B - Y) + 128."""
    f = np.asarray(rgb, dtype=np.float64)
    y = 0.299 * f[..., 0] + 0.587 * f[..., 1] + 0.114 * f[..., 2]
    return np.stack([y, 0.564 * (f[..., 2] - y) + 128.0, 0.713 * (f[..., 0] - y) + 128.0], axis=-1)


def is_skin(colors_rgb: NDArray[np.uint8], thresholds: SkinThresholds = SkinThresholds()) -> NDArray[np.bool_]:
    """Which of the colours (any shape ... x 3, uint8 RGB) are skin-coloured; no opening (a per-pixel test)."""
    ycc = rgb_to_ycbcr(colors_rgb)
    t = thresholds
    return ((ycc[..., 0] >= t.y_min) & (ycc[..., 0] <= t.y_max) & (ycc[..., 1] >= t.cb_min) & (ycc[..., 1] <= t.cb_max)
            & (ycc[..., 2] >= t.cr_min) & (ycc[..., 2] <= t.cr_max))


def skin_mask(rgb: NDArray[np.uint8], thresholds: SkinThresholds = SkinThresholds(),
              roi: NDArray[np.bool_] | None = None) -> NDArray[np.bool_]:
    """H x W mask of skin-coloured pixels (inside `roi` if given)."""
    if not isinstance(rgb, np.ndarray) or rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3:
        raise SensorError(f"skin segmentation needs an H x W x 3 uint8 RGB image, got "
                          f"{getattr(rgb, 'shape', None)} {getattr(rgb, 'dtype', type(rgb).__name__)}")
    m = is_skin(rgb, thresholds)
    t = thresholds
    if t.opening_px > 1:
        m = ndimage.binary_opening(m, structure=np.ones((t.opening_px, t.opening_px), dtype=bool))
    if roi is not None:
        if np.shape(roi) != m.shape:
            raise ConfigError(f"roi must be {m.shape[0]}x{m.shape[1]}, got {np.shape(roi)}")
        m &= np.asarray(roi, dtype=bool)
    return m


__all__ = ["SkinThresholds", "is_skin", "rgb_to_ycbcr", "skin_mask"]
