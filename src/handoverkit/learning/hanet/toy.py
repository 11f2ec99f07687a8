"""A tiny synthetic HANet data set for tests and smoke runs (not the real generator, which renders
handover scenes: learning/hanet_data.py): one bar per image at 0, 45, 90 or -45 deg, closer than
the 0.75 m depth clip, on a site-coloured background beyond it. The good grasp is across the bar's
narrow side (the theta map perpendicular to its long axis), at its middle third."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from handoverkit.learning.hanet.dataset import IGNORE, THETAS_DEG, write_site

__all__ = ["make_toy_site", "make_toy_sites"]

_ACROSS = {0: 90, 45: -45, 90: 0, -45: 45}  # bar axis -> the jaw orientation across it (deg)
_BACKGROUNDS = ((90, 110, 140), (150, 120, 90), (70, 140, 80), (120, 120, 120))


def _sample(rng: np.random.Generator, h: int, w: int, background: tuple[int, int, int]):
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    k = int(rng.integers(4))
    axis_deg = float(THETAS_DEG[k])
    a = np.deg2rad(axis_deg)
    cy, cx = rng.uniform(0.35, 0.65) * h, rng.uniform(0.35, 0.65) * w
    half_len, half_wid = rng.uniform(0.25, 0.35) * min(h, w), rng.uniform(0.06, 0.1) * min(h, w) + 0.5
    # image rows grow downward: an axis at +45 deg rises to the right
    along = (xx - cx) * np.cos(a) - (yy - cy) * np.sin(a)
    across = (xx - cx) * np.sin(a) + (yy - cy) * np.cos(a)
    bar = (np.abs(along) <= half_len) & (np.abs(across) <= half_wid)
    rgb = np.clip(np.array(background, np.float32) + rng.normal(0, 12, (h, w, 3)), 0, 255)
    rgb[bar] = rng.uniform(180, 250, 3)
    depth = np.full((h, w), rng.uniform(0.85, 1.2), np.float32) + rng.normal(0, 0.005, (h, w))
    depth[bar] = rng.uniform(0.4, 0.6)
    depth[rng.random((h, w)) < 0.02] = 0.0  # missing readings
    labels = np.zeros((len(THETAS_DEG), h, w), np.uint8)
    good = THETAS_DEG.index(_ACROSS[THETAS_DEG[k]])
    centre = bar & (np.abs(along) <= half_len / 3) & (np.abs(across) <= max(half_wid / 2, 0.75))
    labels[good][bar] = IGNORE
    labels[good][centre] = 1
    return rgb.astype(np.uint8), depth.astype(np.float16), labels


def make_toy_site(folder: str | Path, *, site: str, count: int, size_px: tuple[int, int] = (24, 32), seed: int = 0,
                  background: tuple[int, int, int] | None = None) -> Path:
    """Write `count` toy samples of size_px (H, W) as a handoverkit-hanet/1 folder."""
    rng = np.random.default_rng(seed)
    h, w = size_px
    bg = background or _BACKGROUNDS[seed % len(_BACKGROUNDS)]
    samples = [_sample(rng, h, w, bg) for _ in range(count)]
    return write_site(folder, site=site, rgb=np.stack([s[0] for s in samples]),
                      depth_m=np.stack([s[1] for s in samples]), labels=np.stack([s[2] for s in samples]))


def make_toy_sites(root: str | Path, *, sites: tuple[str, ...] = ("A", "B", "C"), count: int = 10,
                   test_count: int = 6, size_px: tuple[int, int] = (24, 32), seed: int = 0) -> dict[str, list[Path]]:
    """Train folders root/train/SITE (one background per site: non-IID) and one test folder root/test/mixed."""
    root = Path(root)
    train = [make_toy_site(root / "train" / s, site=s, count=count, size_px=size_px, seed=seed + k)
             for k, s in enumerate(sites)]
    test = [make_toy_site(root / "test" / "mixed", site="mixed", count=test_count, size_px=size_px, seed=seed + 100,
                          background=(110, 115, 120))]
    return {"train": train, "test": test}
