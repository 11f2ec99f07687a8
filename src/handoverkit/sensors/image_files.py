"""Images a user brings, read from files: 8-bit colour (PNG/JPG; grey and RGBA converted to RGB) and
depth (a 16-bit PNG in a given unit, or a float .npy in metres). Every problem is a ConfigError
that names the file and what is accepted."""
from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import ConfigError


def read_rgb(path: str | Path) -> NDArray[np.uint8]:
    """H x W x 3 uint8 RGB of a PNG/JPG (grayscale and RGBA converted)."""
    import cv2

    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"no image file at {p}")
    img = cv2.imread(str(p), cv2.IMREAD_UNCHANGED)
    if img is None:
        raise ConfigError(f"{p} is not a readable image (PNG or JPG accepted)")
    if img.dtype != np.uint8:
        raise ConfigError(f"{p} is a {img.dtype} image; an 8-bit RGB, RGBA or grayscale image is accepted")
    if img.ndim == 2:
        return np.repeat(img[..., None], 3, axis=2)
    if img.shape[2] == 4:
        return np.ascontiguousarray(cv2.cvtColor(img, cv2.COLOR_BGRA2RGB))
    if img.shape[2] == 3:
        return np.ascontiguousarray(img[..., ::-1])
    raise ConfigError(f"{p} has {img.shape[2]} channels; 1 (grayscale), 3 (RGB) or 4 (RGBA) are accepted")


def read_depth(path: str | Path, depth_scale_m: float) -> NDArray[np.float32]:
    """H x W depth in metres (NaN and 0 kept as missing) of a 16-bit PNG or a float .npy."""
    import cv2

    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"no depth file at {p}")
    if p.suffix.lower() == ".npy":
        try:
            d = np.load(p, allow_pickle=False)
        except Exception as exc:
            raise ConfigError(f"{p} is not a readable .npy array ({type(exc).__name__}: {' '.join(str(exc).split())[:150]})"
                              ) from None
        if d.ndim == 3 and d.shape[2] == 1:
            d = d[..., 0]
        if d.ndim != 2 or not np.issubdtype(d.dtype, np.floating):
            raise ConfigError(f"{p}: depth .npy must be an H x W (or H x W x 1) float array in metres, "
                              f"got shape {d.shape} dtype {d.dtype}")
        return d.astype(np.float32)
    img = cv2.imread(str(p), cv2.IMREAD_UNCHANGED)
    if img is None:
        raise ConfigError(f"{p} is not a readable depth image (16-bit PNG or float .npy accepted)")
    if img.dtype != np.uint16 or img.ndim != 2:
        raise ConfigError(f"{p}: a depth PNG must be single-channel 16-bit, got {img.dtype} with shape {img.shape}")
    return img.astype(np.float32) * np.float32(depth_scale_m)


__all__ = ["read_depth", "read_rgb"]
