"""The dexterous grasp data set, one shard per object: its grasp annotations (every attempt, success or
not) and its partial views with the registered grasps. Resumable: a shard that loads is kept. Objects
run in parallel through `handoverkit.batch.run_batch` (local processes or Ray).

Shard `object-NNNNN.npz`: the annotation columns (annotate.RECORD_FIELDS, one row per attempt),
points_m / normals (the sampled surface, object frame), and per view v (scenes x cameras):
view_points_m (V x P x 3, world frame, NaN-padded), view_count (V), view_T_pos_m / view_T_quat_wxyz
(object pose in the world), and the registration (view_graspable V x P x 5, view_hand_pos_m,
view_hand_quat_wxyz, view_joints_rad, view_depth_m). manifest.json: config, counts, seconds.
"""
from __future__ import annotations

import json
import os
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from handoverkit.core.errors import ConfigError
from handoverkit.learning.dex_data.annotate import AnnotationConfig, annotate_object
from handoverkit.learning.dex_data.views import MAX_POINTS, random_pose, register, render_partial_clouds
from handoverkit.sim.objects import ObjectModel
from handoverkit.sim.procedural_objects import novel_objects, training_object

SPLITS = ("train", "novel")


@dataclass(frozen=True, kw_only=True)
class DexDataConfig:
    objects: int = 200
    views: int = 4  # random-pose scenes per object, each seen by the 4 cameras
    split: str = "train"
    seed: int = 0
    annotation: AnnotationConfig = field(default_factory=AnnotationConfig)

    def __post_init__(self) -> None:
        if self.split not in SPLITS:
            raise ConfigError(f"split {self.split!r}; accepted: {', '.join(SPLITS)}")
        limit = 15 if self.split == "novel" else 100_000
        if not 1 <= self.objects <= limit:
            raise ConfigError(f"--objects must be in [1, {limit}] for the {self.split} split, got {self.objects}")
        if not 0 <= self.views <= 1000:
            raise ConfigError(f"--views must be in [0, 1000], got {self.views}")
        a = self.annotation
        if not 1 <= a.points <= 4096 or a.rotations < 1 or not a.depths_m or a.hold_s <= 0:
            raise ConfigError("points must be in [1, 4096], rotations >= 1, at least one depth, hold_s > 0")


def object_for(cfg: DexDataConfig, index: int) -> ObjectModel:
    return novel_objects()[index] if cfg.split == "novel" else training_object(index, cfg.seed)


def shard_path(out: Path, index: int) -> Path:
    return out / f"object-{index:05d}.npz"


def make_shard(index: int, cfg: DexDataConfig, out: str) -> dict[str, Any]:
    """Annotate object `index`, render and register its views, write its shard; its counts."""
    t0 = time.perf_counter()
    obj = object_for(cfg, index)
    ann = annotate_object(obj, index, cfg.annotation)
    t_ann = time.perf_counter() - t0
    rng = np.random.default_rng([cfg.seed, index, 7])
    views: dict[str, list] = {k: [] for k in ("points", "count", "pos", "quat", "reg")}
    for _ in range(cfg.views):
        pos, quat = random_pose(rng)
        for cloud in render_partial_clouds(obj, pos, quat, rng):
            views["points"].append(np.vstack([cloud, np.full((MAX_POINTS - len(cloud), 3), np.nan)]))
            views["count"].append(len(cloud))
            views["pos"].append(pos)
            views["quat"].append(quat)
            views["reg"].append(register(cloud, pos, quat, ann))
    arrays = {k: v for k, v in ann.items()}
    arrays["object_name"] = np.array(obj.name)
    arrays["object_mass_kg"] = np.array(obj.mass_kg)
    if views["points"]:
        arrays.update(view_points_m=np.stack(views["points"]), view_count=np.array(views["count"]),
                      view_T_pos_m=np.stack(views["pos"]), view_T_quat_wxyz=np.stack(views["quat"]))
        for key in views["reg"][0]:
            pad = np.nan if views["reg"][0][key].dtype.kind == "f" else (-1 if key == "grasp_row" else False)
            arrays[f"view_{key}"] = np.stack([_pad(r[key], pad) for r in views["reg"]])
    target = shard_path(Path(out), index)
    tmp = target.with_suffix(f".{os.getpid()}.tmp.npz")
    np.savez_compressed(tmp, **arrays)
    tmp.replace(target)  # atomic: a shard on disk is always complete
    registered = int(sum(r["graspable"].sum() for r in views["reg"]))
    return {"index": index, "name": obj.name, "attempts": int(len(ann["success"])),
            "successes": int(ann["success"].sum()), "clouds": len(views["points"]), "registered": registered,
            "seconds_annotate": t_ann, "seconds": time.perf_counter() - t0}


def _pad(a: np.ndarray, value: Any) -> np.ndarray:
    out = np.full((MAX_POINTS, *a.shape[1:]), value, dtype=a.dtype)
    out[: len(a)] = a
    return out


def _shard_ok(path: Path) -> bool:
    try:
        with np.load(path) as z:
            return "success" in z.files
    except (OSError, ValueError, EOFError):
        return False


def generate(out: str | os.PathLike[str], cfg: DexDataConfig, *, jobs: int = 1, backend: str = "local",
             address: str | None = None, progress: bool = True) -> dict[str, Any]:
    """Write every missing shard of the data set into `out`, then manifest.json; returns the manifest."""
    from handoverkit.batch import run_batch

    outdir = Path(out)
    outdir.mkdir(parents=True, exist_ok=True)
    mfile = outdir / "manifest.json"
    old = json.loads(mfile.read_text()) if mfile.exists() else {}
    conf = _config_dict(cfg)
    # Only the object count may change between runs: a data set grows by more objects.
    if old and {**old.get("config", {}), "objects": cfg.objects} != conf:
        raise ConfigError(f"{outdir} holds a data set made with other settings; use another --out or the same options")
    stats = {s["index"]: s for s in old.get("shards", []) if _shard_ok(shard_path(outdir, s["index"]))}
    todo = [i for i in range(cfg.objects) if i not in stats]
    if not todo and old.get("objects_done") == cfg.objects:
        return old  # complete: its manifest keeps the run that made it (jobs, wall time)
    t0 = time.perf_counter()
    for s in run_batch(make_shard, todo, workers=jobs, desc="dexterous objects", unit="object", kwargs={"cfg": cfg, "out": str(outdir)},
                       progress=progress, backend=backend, address=address):
        stats[s["index"]] = s
        _write_manifest(mfile, conf, stats, old.get("wall_seconds", 0.0) + time.perf_counter() - t0, jobs)
    return _write_manifest(mfile, conf, stats, old.get("wall_seconds", 0.0) + time.perf_counter() - t0, jobs)


def _config_dict(cfg: DexDataConfig) -> dict[str, Any]:
    return json.loads(json.dumps(asdict(cfg)))


def _write_manifest(path: Path, conf: dict, stats: dict[int, dict], wall_s: float, jobs: int) -> dict[str, Any]:
    shards = [stats[k] for k in sorted(stats)]
    core_h = sum(s["seconds"] for s in shards) / 3600
    m = {"config": conf, "shards": shards, "objects_done": len(shards),
         "attempts": sum(s["attempts"] for s in shards), "successes": sum(s["successes"] for s in shards),
         "clouds": sum(s["clouds"] for s in shards), "registered": sum(s["registered"] for s in shards),
         "core_seconds": core_h * 3600, "wall_seconds": wall_s, "jobs": jobs}
    m["successes_per_core_hour"] = m["successes"] / core_h if core_h else 0.0
    m["registered_per_core_hour"] = m["registered"] / core_h if core_h else 0.0
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(m, indent=1))
    tmp.replace(path)
    return m


__all__ = ["SPLITS", "DexDataConfig", "generate", "make_shard", "object_for", "shard_path"]
