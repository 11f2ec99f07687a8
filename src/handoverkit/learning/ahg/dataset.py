"""The dexterous grasp sample format `handoverkit-dex/1` (docs/dexterous_net.md): reading, checking
and writing folders of shard_NNN.npz plus manifest.json. numpy only: no torch at import.

Per sample: a 256-point partial cloud and, per point and taxonomy, a graspable label, the approach
depth along the point normal, the hand (tcp) orientation and its 20 joint angles.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from handoverkit.core.errors import ConfigError
from handoverkit.core.jsonfile import read_format_json

__all__ = ["FORMAT", "FRAMES", "NUM_JOINTS", "NUM_POINTS", "TAXONOMIES", "DexDataFormatError", "DexSamples",
           "load_dex_dir", "read_dex_manifest", "validate_dex_dir", "validate_dex_shard", "write_dex_dir"]

FORMAT = "handoverkit-dex/1"
TAXONOMIES = ("parallel_extension", "pen_pinch", "palmar_pinch", "precision_sphere", "large_wrap")
FRAMES = ("object", "camera")
NUM_POINTS, NUM_JOINTS = 256, 20
# A stored quaternion may be off unit length by float32 rounding and averaging; more means a bug.
QUAT_TOL, NORMAL_TOL = 1e-2, 5e-2
KEYS = ("points", "normals", "graspable", "depth_m", "quat_wxyz", "joints_rad")


class DexDataFormatError(ConfigError):
    """A dexterous grasp data folder or shard does not follow handoverkit-dex/1."""


@dataclass(frozen=True, kw_only=True)
class DexSamples:
    """Samples of one or more shards concatenated (N samples, P = 256 points, T taxonomies)."""

    points: np.ndarray  # N x P x 3 float32, metres, in `frame`
    normals: np.ndarray  # N x P x 3 float32, unit, out of the object
    graspable: np.ndarray  # N x P x T uint8, 1 good, 0 bad / none
    depth_m: np.ndarray  # N x P x T float32, tcp = point - depth_m * normal
    quat_wxyz: np.ndarray  # N x P x T x 4 float32, tcp orientation in `frame`
    joints_rad: np.ndarray  # N x P x T x 20 float32
    taxonomies: tuple[str, ...] = TAXONOMIES
    frame: str = "object"

    def __len__(self) -> int:
        return int(self.points.shape[0])

    def subset(self, idx: np.ndarray) -> DexSamples:
        return DexSamples(points=self.points[idx], normals=self.normals[idx], graspable=self.graspable[idx],
                          depth_m=self.depth_m[idx], quat_wxyz=self.quat_wxyz[idx], joints_rad=self.joints_rad[idx],
                          taxonomies=self.taxonomies, frame=self.frame)


def _shape(a: np.ndarray) -> str:
    return " x ".join(map(str, a.shape)) + f" {a.dtype}"


def _check_arrays(where: str, arrays: dict[str, np.ndarray], num_tax: int | None) -> None:
    """Raise DexDataFormatError (one line) for the first problem in a shard's arrays."""
    missing = [k for k in KEYS if k not in arrays]
    if missing:
        raise DexDataFormatError(f"{where} lacks arrays {missing} (needs {', '.join(KEYS)})")
    pts = arrays["points"]
    if pts.ndim != 3 or pts.shape[1:] != (NUM_POINTS, 3):
        raise DexDataFormatError(f"{where}: points is {_shape(pts)}, expected N x {NUM_POINTS} x 3 float32")
    n = pts.shape[0]
    t = num_tax if num_tax is not None else (arrays["graspable"].shape[-1] if arrays["graspable"].ndim == 3 else -1)
    expected = {"points": ((n, NUM_POINTS, 3), np.float32), "normals": ((n, NUM_POINTS, 3), np.float32),
                "graspable": ((n, NUM_POINTS, t), np.uint8), "depth_m": ((n, NUM_POINTS, t), np.float32),
                "quat_wxyz": ((n, NUM_POINTS, t, 4), np.float32),
                "joints_rad": ((n, NUM_POINTS, t, NUM_JOINTS), np.float32)}
    for key, (shape, dtype) in expected.items():
        a = arrays[key]
        if a.shape != shape or a.dtype != dtype:
            want = " x ".join("T" if s == -1 else str(s) for s in shape)
            raise DexDataFormatError(f"{where}: {key} is {_shape(a)}, expected {want} {np.dtype(dtype).name}")
        if key != "graspable" and not np.isfinite(a).all():
            raise DexDataFormatError(f"{where}: {key} holds non-finite values (every value must be finite)")
    g = arrays["graspable"]
    if g.size and g.max() > 1:
        raise DexDataFormatError(f"{where}: graspable holds {sorted(np.unique(g[g > 1]).tolist())[:5]}, accepted 0 and 1")
    norms = np.linalg.norm(arrays["normals"], axis=-1)
    if norms.size and np.abs(norms - 1).max() > NORMAL_TOL:
        raise DexDataFormatError(f"{where}: normals are not unit vectors (lengths {norms.min():.3f}..{norms.max():.3f})")
    qn = np.linalg.norm(arrays["quat_wxyz"], axis=-1)[g == 1]
    if qn.size and np.abs(qn - 1).max() > QUAT_TOL:
        raise DexDataFormatError(f"{where}: quat_wxyz is not unit length where graspable (lengths "
                                 f"{qn.min():.3f}..{qn.max():.3f})")


def _read_npz(path: Path) -> dict[str, np.ndarray]:
    try:
        with np.load(path, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError) as exc:
        raise DexDataFormatError(f"{path} is not a readable .npz file ({exc})") from None


def validate_dex_shard(path: str | Path, num_taxonomies: int | None = None) -> int:
    """Check one shard_NNN.npz against handoverkit-dex/1; returns its sample count. T is taken from
    the manifest beside it when there is one (else from the shard, or `num_taxonomies`)."""
    path = Path(path)
    if not path.is_file():
        raise DexDataFormatError(f"{path} does not exist (expected a shard_NNN.npz of {FORMAT})")
    if num_taxonomies is None and (path.parent / "manifest.json").is_file():
        num_taxonomies = len(read_dex_manifest(path.parent)["taxonomies"])
    arrays = _read_npz(path)
    _check_arrays(str(path), arrays, num_taxonomies)
    return int(arrays["points"].shape[0])


def read_dex_manifest(folder: str | Path) -> dict:
    path = Path(folder) / "manifest.json"
    if not path.is_file():
        raise DexDataFormatError(f"{folder} has no manifest.json (a {FORMAT} folder holds shard_NNN.npz and manifest.json)")
    m = read_format_json(path, FORMAT, DexDataFormatError)
    for key in ("count", "taxonomies", "frame"):
        if key not in m:
            raise DexDataFormatError(f"{path} lacks {key!r} (needs format, count, taxonomies, frame)")
    tax = m["taxonomies"]
    if not isinstance(tax, list) or not tax or not all(isinstance(s, str) for s in tax):
        raise DexDataFormatError(f"{path}: taxonomies must be a non-empty list of names, got {tax!r}")
    if m["frame"] not in FRAMES:
        raise DexDataFormatError(f"{path}: frame {m['frame']!r}, accepted {', '.join(FRAMES)}")
    if not isinstance(m["count"], int) or m["count"] < 0:
        raise DexDataFormatError(f"{path}: count {m['count']!r}, expected a non-negative integer")
    return m


def _shards(folder: Path) -> list[Path]:
    shards = sorted(folder.glob("shard_*.npz"))
    if not shards:
        raise DexDataFormatError(f"{folder} has a manifest but no shard_NNN.npz files")
    return shards


def validate_dex_dir(folder: str | Path) -> dict:
    """Check the manifest and every shard; the manifest's count must equal the shards' total."""
    folder = Path(folder)
    m = read_dex_manifest(folder)
    total = sum(validate_dex_shard(s, len(m["taxonomies"])) for s in _shards(folder))
    if total != m["count"]:
        raise DexDataFormatError(f"{folder}: manifest count {m['count']} but the shards hold {total} samples")
    return m


def load_dex_dir(folder: str | Path, limit: int | None = None) -> DexSamples:
    """All shards of a folder (checked as they load), at most `limit` samples."""
    folder = Path(folder)
    if not folder.is_dir():
        raise DexDataFormatError(f"dexterous data folder {folder} does not exist")
    m = read_dex_manifest(folder)
    parts: dict[str, list[np.ndarray]] = {k: [] for k in KEYS}
    have = 0
    for shard in _shards(folder):
        arrays = _read_npz(shard)
        _check_arrays(str(shard), arrays, len(m["taxonomies"]))
        for k in KEYS:
            parts[k].append(arrays[k])
        have += arrays["points"].shape[0]
        if limit is not None and have >= limit:
            break
    cat = {k: np.concatenate(v)[:limit] for k, v in parts.items()}
    return DexSamples(**cat, taxonomies=tuple(m["taxonomies"]), frame=m["frame"])


def write_dex_dir(folder: str | Path, samples: DexSamples, shard_size: int = 64, **manifest_extra: object) -> Path:
    """Write samples as shard_NNN.npz (compressed) and manifest.json; returns the folder."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    for old in folder.glob("shard_*.npz"):
        old.unlink()
    for i, start in enumerate(range(0, len(samples), shard_size)):
        part = samples.subset(np.arange(start, min(start + shard_size, len(samples))))
        np.savez_compressed(folder / f"shard_{i:03d}.npz", **{k: getattr(part, k) for k in KEYS})
    manifest = {"format": FORMAT, "count": len(samples), "taxonomies": list(samples.taxonomies),
                "frame": samples.frame, **manifest_extra}
    (folder / "manifest.json").write_text(json.dumps(manifest, indent=2))
    return folder
