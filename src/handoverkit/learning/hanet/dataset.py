"""The HANet sample format, shared with the data generator (learning/hanet_data.py): one folder per
site holding `shard_NNN.npz` files and a `manifest.json`.

Each shard: `rgb` N x H x W x 3 uint8, `depth_m` N x H x W float16 (metres, 0 = missing),
`labels` N x 4 x H x W uint8, per theta in (0, 45, 90, -45) deg: 1 = good grasp centre, 0 = bad,
255 = ignore. manifest.json: {"format": "handoverkit-hanet/1", "site": name, "count": n,
"size_px": [H, W], "thetas_deg": [0, 45, 90, -45]}. numpy only: no torch at import.
"""
from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from handoverkit.core.errors import ConfigError

__all__ = ["FORMAT", "IGNORE", "THETAS_DEG", "DataFormatError", "SiteData", "load_site", "read_manifest", "write_site"]

FORMAT = "handoverkit-hanet/1"
THETAS_DEG = (0, 45, 90, -45)
IGNORE = 255


class DataFormatError(ConfigError):
    """A HANet data folder does not follow handoverkit-hanet/1."""


@dataclass(frozen=True, kw_only=True)
class SiteData:
    """One site's samples, all shards concatenated."""

    site: str
    rgb: np.ndarray  # N x H x W x 3 uint8
    depth_m: np.ndarray  # N x H x W float16, metres, 0 = missing
    labels: np.ndarray  # N x 4 x H x W uint8: 1 good, 0 bad, 255 ignore

    def __len__(self) -> int:
        return int(self.rgb.shape[0])

    @property
    def size_px(self) -> tuple[int, int]:
        return int(self.rgb.shape[1]), int(self.rgb.shape[2])


def read_manifest(folder: str | Path) -> dict:
    folder = Path(folder)
    if not folder.is_dir():
        raise DataFormatError(f"HANet data folder {folder} does not exist (expected a folder of shard_NNN.npz "
                              "and manifest.json)")
    path = folder / "manifest.json"
    if not path.is_file():
        raise DataFormatError(f"{folder} has no manifest.json (a {FORMAT} folder holds shard_NNN.npz and manifest.json)")
    try:
        manifest = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise DataFormatError(f"{path} is not valid JSON ({exc.msg} at line {exc.lineno})") from None
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT:
        got = manifest.get("format") if isinstance(manifest, dict) else type(manifest).__name__
        raise DataFormatError(f"{path}: format {got!r}, expected {FORMAT!r}")
    for key in ("site", "count", "size_px", "thetas_deg"):
        if key not in manifest:
            raise DataFormatError(f"{path} lacks {key!r} (needs site, count, size_px [H, W], thetas_deg)")
    thetas = manifest["thetas_deg"]
    if not (isinstance(thetas, list) and all(isinstance(t, int | float) for t in thetas)
            and [int(t) for t in thetas] == list(THETAS_DEG)):
        raise DataFormatError(f"{path}: thetas_deg {thetas!r}, expected {list(THETAS_DEG)}"[:300])
    count = manifest["count"]
    if isinstance(count, bool) or not isinstance(count, int) or count < 0:
        raise DataFormatError(f"{path}: count {count!r}, expected the number of samples (a whole number)")
    size = manifest["size_px"]
    if not (isinstance(size, list) and len(size) == 2 and all(isinstance(v, int) and v > 0 for v in size)):
        raise DataFormatError(f"{path}: size_px {size!r}, expected [H, W] positive integers")
    return manifest


def _check_shard(path: Path, h: int, w: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    try:
        with np.load(path) as z:
            missing = {"rgb", "depth_m", "labels"} - set(z.files)
            if missing:
                raise DataFormatError(f"{path} lacks arrays {sorted(missing)} (needs rgb, depth_m, labels)")
            rgb, depth, labels = z["rgb"], z["depth_m"], z["labels"]
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise DataFormatError(f"{path} is not a readable .npz file ({' '.join(str(exc).split())})") from None
    n = rgb.shape[0] if rgb.ndim == 4 else -1
    expected = {"rgb": ((n, h, w, 3), np.uint8, rgb), "depth_m": ((n, h, w), np.float16, depth),
                "labels": ((n, len(THETAS_DEG), h, w), np.uint8, labels)}
    for name, (shape, dtype, arr) in expected.items():
        if arr.shape != shape or arr.dtype != dtype:
            want = " x ".join("N" if s == -1 else str(s) for s in shape)
            raise DataFormatError(f"{path}: {name} is {' x '.join(map(str, arr.shape))} {arr.dtype}, "
                                  f"expected {want} {np.dtype(dtype).name}")
    bad = ~np.isin(labels, (0, 1, IGNORE))
    if bad.any():
        raise DataFormatError(f"{path}: labels hold {sorted(set(np.unique(labels[bad]).tolist()))[:5]}, "
                              f"accepted 0 (bad), 1 (good grasp centre), {IGNORE} (ignore)")
    if not np.isfinite(depth).all() or (depth < 0).any():
        raise DataFormatError(f"{path}: depth_m holds negative or non-finite values (0 = missing)")
    return rgb, depth, labels


def load_site(folder: str | Path) -> SiteData:
    """Every shard of a site folder, validated against the manifest; one-line DataFormatError otherwise."""
    folder = Path(folder)
    manifest = read_manifest(folder)
    h, w = manifest["size_px"]
    shards = sorted(folder.glob("shard_*.npz"))
    if not shards:
        raise DataFormatError(f"{folder} has a manifest but no shard_NNN.npz files")
    parts = [_check_shard(p, h, w) for p in shards]
    rgb, depth, labels = (np.concatenate([p[k] for p in parts]) for k in range(3))
    if rgb.shape[0] != manifest["count"]:
        raise DataFormatError(f"{folder / 'manifest.json'}: count {manifest['count']} but the shards hold {rgb.shape[0]} samples")
    return SiteData(site=str(manifest["site"]), rgb=rgb, depth_m=depth, labels=labels)


def write_site(folder: str | Path, *, site: str, rgb: np.ndarray, depth_m: np.ndarray, labels: np.ndarray,
               shard_size: int = 64) -> Path:
    """Write samples as a handoverkit-hanet/1 folder (validated on the way: a bad array fails here)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    n, h, w = depth_m.shape
    for k, start in enumerate(range(0, n, shard_size)):
        sl = slice(start, start + shard_size)
        np.savez_compressed(folder / f"shard_{k:03d}.npz", rgb=rgb[sl].astype(np.uint8),
                            depth_m=depth_m[sl].astype(np.float16), labels=labels[sl].astype(np.uint8))
    manifest = {"format": FORMAT, "site": site, "count": int(n), "size_px": [int(h), int(w)],
                "thetas_deg": list(THETAS_DEG)}
    (folder / "manifest.json").write_text(json.dumps(manifest, indent=2))
    load_site(folder)
    return folder
