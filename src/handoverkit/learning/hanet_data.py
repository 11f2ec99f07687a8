"""The HANet data set (seed 001, Sec. III-C, Table II): RGB-D images of a held object with per-pixel,
per-orientation parallel-jaw grasp labels computed from the simulator's geometry, for three
federated client sites and four test sets (`hanet_sites.SITES`).

A site's folder holds `shard_NNN.npz` files and `manifest.json`:
- `rgb` N x H x W x 3 uint8; `depth_m` N x H x W float16 (the camera model's noisy depth, 0 =
  no reading); `labels` N x 4 x H x W uint8, per theta in THETAS_DEG (0, 45, 90, -45 deg; theta
  is the jaws' closing direction in the image, counter-clockwise from image +x, so 90 = image up):
  1 good grasp centre, 0 bad, 255 unknown (multi-view pixels no point reached); `intrinsics` N x 4
  float32 (fx, fy, cx, cy at the stored size);
- extras: `scene` N int32 (views of one scene share it: split by it), `occlusion` N float32 (the
  share of the object hidden by the hand; -1 multi-view), `roll_deg`, `range_m` N float32 (camera
  roll and distance to the object), `left_hand` N uint8 (mirrored), `object` N str.
- manifest.json: {"format", "site", "count", "size_px": [H, W], "thetas_deg", "seed", "config",
  "seconds"}; label statistics go to stats.json beside it.

Shard k is drawn from its own seed sequence (seed, site, k), so a shard is the same whichever
run, process or resume made it: generation resumes by keeping every complete shard and making
the missing ones, in `jobs` processes if asked.
"""
from __future__ import annotations

import json
import math
import os
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from handoverkit.core.errors import ConfigError
from handoverkit.learning.hanet_labels import THETAS_DEG
from handoverkit.learning.hanet_sites import SITES, SiteSpec

FORMAT = "handoverkit-hanet/1"
SITE_NAMES = tuple(SITES)
MAX_SIZE_PX = (640, 480)


@dataclass(frozen=True, kw_only=True)
class HanetDataConfig:
    site: str
    images: int = 400
    seed: int = 0
    size_px: tuple[int, int] = (160, 120)  # stored width, height (4:3): the seed's 640x480 reduced 4x
    shard_size: int = 50
    label_stride_px: int = 2  # labels evaluated at every 2nd pixel of the object, filled from the nearest
    views_per_scene: int = 0  # 0: the site's own

    def __post_init__(self) -> None:
        if self.site not in SITES:
            raise ConfigError(f"unknown site {self.site!r}; accepted: {', '.join(SITE_NAMES)}")
        if not (isinstance(self.images, int) and 1 <= self.images <= 1_000_000):
            raise ConfigError(f"images must be an integer in [1, 1000000], got {self.images!r}")
        w, h = self.size_px
        if not (32 <= w <= MAX_SIZE_PX[0] and 24 <= h <= MAX_SIZE_PX[1] and 3 * w == 4 * h):
            raise ConfigError(f"size must be W x H with 4:3 aspect, from 32x24 to 640x480 (e.g. 160x120), got {w}x{h}")
        if not 1 <= self.shard_size <= 10_000:
            raise ConfigError(f"shard_size must be in [1, 10000], got {self.shard_size}")
        if not 1 <= self.label_stride_px <= 8:
            raise ConfigError(f"label_stride_px must be in [1, 8], got {self.label_stride_px}")
        if not 0 <= self.views_per_scene <= 32:
            raise ConfigError(f"views_per_scene must be in [0, 32] (0: the site's default), got {self.views_per_scene}")

    @property
    def spec(self) -> SiteSpec:
        return SITES[self.site]

    def shard_sizes(self) -> list[int]:
        n = math.ceil(self.images / self.shard_size)
        return [min(self.shard_size, self.images - k * self.shard_size) for k in range(n)]


def parse_size(text: str) -> tuple[int, int]:
    """'160x120' -> (160, 120)."""
    try:
        w, h = (int(v) for v in str(text).lower().split("x"))
    except ValueError:
        raise ConfigError(f"size must be WIDTHxHEIGHT in pixels, e.g. 160x120, got {text!r}") from None
    return w, h


def scene_samples(cfg: HanetDataConfig, rng: np.random.Generator, first_index: int, limit: int) -> list[dict[str, Any]]:
    """Up to `limit` samples (fewer: the draw failed) of one random scene of the site."""
    from handoverkit.learning.hanet_render import Viewer, paint_surfaces
    from handoverkit.learning.hanet_sites import handover_scene, table_scene
    from handoverkit.learning.hanet_views import camera_view, multiview_view
    from handoverkit.sim.randomize import RandomizationConfig, randomize_appearance

    spec = cfg.spec
    w, _ = cfg.size_px
    scene = table_scene(spec, rng) if spec.kind == "table" else handover_scene(spec, rng, w)
    if scene is None or not scene.targets:
        return []
    m = scene.model
    paint_surfaces(m, spec.style, rng)
    looks = RandomizationConfig(textures=False, light_intensity_range=spec.light_range)
    light_pos = m.light_pos.copy()
    viewer = Viewer(m, scene.data)
    out: list[dict[str, Any]] = []
    view_fn = multiview_view if spec.kind == "multiview" else camera_view
    try:
        for _ in range(min(limit, cfg.views_per_scene or spec.views_per_scene)):
            m.light_pos[:] = light_pos  # lights are moved relative to where they stand
            randomize_appearance(m, rng, looks)
            sample = view_fn(spec, scene, viewer, rng, cfg.size_px, first_index + len(out), cfg.label_stride_px)
            if sample is not None:
                sample["object"] = np.array(",".join(t[3] for t in scene.targets))
                out.append(sample)
    finally:
        viewer.close()
        scene.close()
    return out


def _shard_path(folder: Path, k: int) -> Path:
    return folder / f"shard_{k:03d}.npz"


def _complete(path: Path, n: int, size_px: tuple[int, int]) -> bool:
    if not path.is_file():
        return False
    try:
        with np.load(path) as z:
            return z["rgb"].shape == (n, size_px[1], size_px[0], 3) and z["labels"].shape[0] == n
    except Exception:  # a half-written or foreign file: made again
        return False


def generate_shard(folder: Path, cfg: HanetDataConfig, k: int, n: int, bar=None) -> Path:
    """Shard k (n images) from its own seed sequence; written whole or not at all."""
    rng = np.random.default_rng([cfg.seed, SITE_NAMES.index(cfg.site), k])
    samples: list[dict[str, Any]] = []
    scenes = 0
    while len(samples) < n:
        new = scene_samples(cfg, rng, k * cfg.shard_size + len(samples), n - len(samples))
        for s in new:
            s["scene"] = np.int32(k * 10_000 + scenes)
        scenes += 1
        samples += new
        if bar is not None:
            bar.update(len(new))
        if scenes > 50 * n:
            raise ConfigError(f"site {cfg.site}: scenes keep failing to give views (size {cfg.size_px})")
    tmp = folder / f".shard_{k:03d}.tmp.npz"
    np.savez_compressed(tmp, **{key: np.stack([s[key] for s in samples]) for key in samples[0]})
    path = _shard_path(folder, k)
    os.replace(tmp, path)
    return path


def _worker(args: tuple) -> list[str]:
    import threading

    from tqdm import tqdm

    import handoverkit  # noqa: F401  (MUJOCO_GL in the child)

    folder, cfg, todo, position, progress = args
    tqdm.set_lock(threading.RLock())
    with tqdm(total=sum(n for _, n in todo), desc=f"hanet {cfg.site} part {position}", unit="img",
              disable=not progress, position=position, mininterval=5) as bar:
        return [generate_shard(folder, cfg, k, n, bar).name for k, n in todo]


def _check_folder(folder: Path, cfg: HanetDataConfig) -> float:
    """Seconds already spent on the folder's data set; raises if it was made with other options."""
    path = folder / "manifest.json"
    if not path.is_file():
        return 0.0
    try:
        old = json.loads(path.read_text())
    except ValueError:
        return 0.0
    if not isinstance(old, dict):  # valid JSON but no manifest: not a crash mid-write, someone else's file
        raise ConfigError(f"{path} is not a data set manifest (a JSON {type(old).__name__}); use another --out")
    same = (old.get("site") == cfg.site and old.get("seed") == cfg.seed and old.get("size_px") == [cfg.size_px[1], cfg.size_px[0]]
            and old.get("config", {}).get("shard_size") == cfg.shard_size)
    if not same:
        raise ConfigError(f"{folder} holds a data set made with other options (site {old.get('site')}, seed "
                          f"{old.get('seed')}, size {old.get('size_px')}); use another --out or the same options")
    return float(old.get("seconds", 0.0))


def _manifest(folder: Path, cfg: HanetDataConfig, seconds: float) -> dict:
    count = 0
    for p in sorted(folder.glob("shard_*.npz")):
        with np.load(p) as z:
            count += int(z["rgb"].shape[0])
    manifest = {"format": FORMAT, "site": cfg.site, "count": count, "size_px": [cfg.size_px[1], cfg.size_px[0]],
                "thetas_deg": [int(t) for t in THETAS_DEG], "seed": cfg.seed,
                "config": {**asdict(cfg), "size_px": list(cfg.size_px), "site_spec": asdict(cfg.spec)},
                "seconds": round(seconds, 1)}
    (folder / "manifest.json").write_text(json.dumps(manifest, indent=2))
    return manifest


def generate_site(folder: str | Path, cfg: HanetDataConfig, *, jobs: int = 1, progress: bool = True) -> dict:
    """Make the site's missing shards in `folder` (complete ones are kept), then manifest.json and
    stats.json; returns the manifest."""
    from tqdm import tqdm

    if not (isinstance(jobs, int) and 1 <= jobs <= 64):
        raise ConfigError(f"jobs must be an integer in [1, 64], got {jobs!r}")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    spent = _check_folder(folder, cfg)
    t0 = time.perf_counter()
    sizes = cfg.shard_sizes()
    todo = [(k, n) for k, n in enumerate(sizes) if not _complete(_shard_path(folder, k), n, cfg.size_px)]
    kept = sum(sizes) - sum(n for _, n in todo)
    _manifest(folder, cfg, spent)
    if jobs == 1 or len(todo) <= 1:
        with tqdm(total=cfg.images, initial=kept, desc=f"hanet {cfg.site}", unit="img", disable=not progress,
                  mininterval=5) as bar:
            for k, n in todo:
                generate_shard(folder, cfg, k, n, bar)
                _manifest(folder, cfg, spent + time.perf_counter() - t0)
    else:
        import multiprocessing as mp

        from handoverkit.plugins import load_plugins, loaded_plugins

        parts = [todo[j::jobs] for j in range(jobs) if todo[j::jobs]]
        with mp.get_context("spawn").Pool(len(parts), initializer=load_plugins, initargs=(list(loaded_plugins()),)) as pool:
            pool.map(_worker, [(folder, cfg, part, j, progress) for j, part in enumerate(parts)])
    manifest = _manifest(folder, cfg, spent + time.perf_counter() - t0)
    (folder / "stats.json").write_text(json.dumps(label_stats(folder), indent=2))
    return manifest


def load_site(folder: str | Path) -> tuple[dict[str, np.ndarray], dict]:
    """(arrays concatenated over the shards, manifest) of a generated site."""
    folder = Path(folder)
    path = folder / "manifest.json"
    if not path.is_file():
        raise ConfigError(f"{folder} holds no manifest.json; make it with `handoverkit dataset hanet --out {folder}`")
    manifest = json.loads(path.read_text())
    if manifest.get("format") != FORMAT:
        raise ConfigError(f"{path} is not a {FORMAT} manifest (format {manifest.get('format')!r})")
    parts = [dict(np.load(p)) for p in sorted(folder.glob("shard_*.npz"))]
    if not parts:
        raise ConfigError(f"{folder} holds no shard_*.npz files")
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}, manifest


def label_stats(folder: str | Path) -> dict:
    """Counts per theta: good pixels, grasp regions (4-connected areas of good pixels, the nearest
    thing to the seed's labelled grasp segments), images with a good grasp; occlusion."""
    import cv2

    arrays, manifest = load_site(folder)
    labels = arrays["labels"]
    regions = np.zeros(len(THETAS_DEG), int)
    for img in labels:
        for t in range(len(THETAS_DEG)):
            regions[t] += cv2.connectedComponents((img[t] == 1).astype(np.uint8), connectivity=4)[0] - 1
    good = (labels == 1)
    occ = arrays.get("occlusion", np.zeros(0))
    return {"site": manifest["site"], "images": int(len(labels)), "thetas_deg": manifest["thetas_deg"],
            "good_pixels": [int(v) for v in good.sum(axis=(0, 2, 3))],
            "labelled_pixels": [int(v) for v in (labels != 255).sum(axis=(0, 2, 3))],
            "ignore_pixels": int((labels == 255).sum()),
            "grasp_regions": [int(v) for v in regions], "grasp_regions_total": int(regions.sum()),
            "images_with_good_grasp": int(good.any(axis=(1, 2, 3)).sum()),
            "left_hand_images": int(arrays["left_hand"].sum()) if "left_hand" in arrays else 0,
            "occlusion_over_40pct": int((occ > 0.4).sum()),
            "objects": sorted({o for s in arrays.get("object", []) for o in str(s).split(",")})}


__all__ = ["FORMAT", "HanetDataConfig", "MAX_SIZE_PX", "SITE_NAMES", "generate_shard", "generate_site", "label_stats",
           "load_site", "parse_size", "scene_samples"]
