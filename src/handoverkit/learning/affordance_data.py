"""A seeded, domain-randomised data set for the affordance segmenter (the robot-to-human seed's
AffNet-DR, which is likewise trained on synthetic, domain-randomised renders only).

Each scene is the robot-to-human layout (`sim.scene`: table top at 0.75 m, a random arm and
end-effector at the origin) with 1-3 random instances of the seed's 12 categories
(`sim.affordance_instances`) lying on the table at random positions and yaws, never touching
each other or the robot's base. Appearance is randomised with `sim.randomize` (procedural
textures on floor, table and sky, lights) and per-object colours (kept as built, one colour, or a
colour per part). `views_per_scene` cameras look at the table: the registered robot-to-human table
camera (`sim.scenes.TABLE_CAMERA`, jittered), close-ups of one object from 0.4-0.6 m, and views of
the objects from 0.4-1.2 m, all from above the table top. Labels come from MuJoCo's segmentation
rendering: geom -> part -> UMD affordance id (`core.affordance`); robot, table and floor are 0.

Views are rendered at `render_width_px` and stored at `width_px` x `height_px` (area-averaged
colour, nearest labels and depth). Output: `shard_NNN.npz` (compressed; `rgb` N x H x W x 3 uint8,
`labels` N x H x W uint8, `scene` N int32 (views of one scene share it: split by it), `depth_m`
N x H x W float16 with the camera model's noise) and `manifest.json`. Shard k is drawn from its
own generator (`SeedSequence([split base + seed, k])`), so generation is resumable (shards present
are kept) and `jobs` processes share the shards without changing the result. Split "test" draws
from a disjoint seed range: its object instances are unseen by any "train" set.
"""
from __future__ import annotations

import json
import os
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from handoverkit.core.affordance import AFFORDANCE_ID, R2H_CATEGORIES, UMD_AFFORDANCES
from handoverkit.core.errors import ConfigError
from handoverkit.core.geometry import axis_angle_to_quat
from handoverkit.sim.affordance_instances import TEST_SEED_BASE, TRAIN_SEED_BASE, category_instance
from handoverkit.sim.arms import ARMS
from handoverkit.sim.camera_models import CAMERA_MODELS
from handoverkit.sim.depth_noise import apply_depth_noise
from handoverkit.sim.effectors import EFFECTORS
from handoverkit.sim.objects import ObjectModel, add_object_body
from handoverkit.sim.randomize import RandomizationConfig, _random_colour, randomize_appearance
from handoverkit.sim.rendering import sized_renderer
from handoverkit.sim.scene import TABLE_TOP_M, _add_environment, _add_robot, look_at_quat
from handoverkit.sim.scenes import TABLE_CAMERA
from handoverkit.sim.umd_tools import TRAINING_CATEGORIES, tool_instance

_SPLIT_BASE = {"train": TRAIN_SEED_BASE, "test": TEST_SEED_BASE}
# The table top (sim.scene): x in [-0.2, 0.4], y in [-0.45, 0.45]; objects keep off its edges and the base.
_TABLE_X, _TABLE_Y, _BASE_CLEAR_M = (-0.12, 0.36), (-0.40, 0.40), 0.13


@dataclass(frozen=True, kw_only=True)
class AffordanceDataConfig:
    samples: int = 4000
    seed: int = 0
    split: str = "train"  # "train" or "test": disjoint instance draws
    width_px: int = 192  # stored (network) resolution, 4:3 as the 640 x 480 table camera
    height_px: int = 144
    render_width_px: int = 320  # rendered, then area-averaged down
    views_per_scene: int = 8
    objects_per_scene: tuple[int, int] = (1, 3)
    distance_range_m: tuple[float, float] = (0.4, 1.2)
    table_camera_prob: float = 0.2  # views from the registered table camera (jittered)
    closeup_prob: float = 0.3  # views of one object from 0.4-0.6 m
    camera_models: tuple[str, ...] = ("realsense-d435", "kinect-v1")
    min_object_fraction: float = 0.002  # views showing less object than this are dropped
    shard_size: int = 200
    # Label a cup's or mug's wall by the face the camera sees, as UMD's annotators did: the inside
    # "contain", the outside "wrap-grasp" (one slab per wall otherwise carries one label for both).
    umd_vessel_faces: bool = False
    # "seed": the robot-to-human seed's 12 categories; "umd": those and UMD's further 7 (sim.umd_tools).
    categories: str = "seed"

    def __post_init__(self) -> None:
        if not 1 <= self.samples <= 1_000_000:
            raise ConfigError(f"samples must be in [1, 1e6], got {self.samples}")
        if self.split not in _SPLIT_BASE:
            raise ConfigError(f"split must be one of {', '.join(_SPLIT_BASE)}, got {self.split!r}")
        if not 0 <= self.seed < 1_000_000:
            raise ConfigError(f"seed must be in [0, 1e6), got {self.seed}")
        if not (32 <= self.width_px <= 640 and 32 <= self.height_px <= 480) or self.width_px % 16 or self.height_px % 8:
            raise ConfigError(f"width_px must be a multiple of 16 in [32, 640] and height_px a multiple of 8 in "
                              f"[32, 480], got {self.width_px} x {self.height_px}")
        if not self.width_px <= self.render_width_px <= 1280:
            raise ConfigError(f"render_width_px must be in [width_px, 1280], got {self.render_width_px}")
        lo, hi = self.objects_per_scene
        if not 1 <= lo <= hi <= 4:
            raise ConfigError(f"objects_per_scene must satisfy 1 <= low <= high <= 4, got {self.objects_per_scene}")
        dlo, dhi = self.distance_range_m
        if not 0.2 <= dlo <= dhi <= 3.0:
            raise ConfigError(f"distance_range_m must satisfy 0.2 <= low <= high <= 3 m, got {self.distance_range_m}")
        if not 1 <= self.views_per_scene <= 32 or self.shard_size < 1:
            raise ConfigError("views_per_scene must be in [1, 32] and shard_size positive")
        for name in ("table_camera_prob", "closeup_prob", "min_object_fraction"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ConfigError(f"{name} must be in [0, 1], got {getattr(self, name)}")
        if self.categories not in ("seed", "umd"):
            raise ConfigError(f"categories must be 'seed' or 'umd', got {self.categories!r}")
        unknown = [m for m in self.camera_models if m not in CAMERA_MODELS.names()]
        if not self.camera_models or unknown:
            raise ConfigError(f"camera_models must name models of {', '.join(CAMERA_MODELS.names())}, got {self.camera_models}")


_FACE_CATEGORIES = ("cup", "mug", "pot")


def vessel_walls(model: mujoco.MjModel, objects: list[PlacedObject]) -> list[tuple[PlacedObject, list[int]]]:
    """The wall geoms of each cup, mug or pot of a scene (what `vessel_face_labels` relabels)."""
    return [(o, [g for g in range(model.ngeom) if model.geom(g).name.startswith(f"{o.body}/wall-")])
            for o in objects if o.model.category in _FACE_CATEGORIES]


def vessel_face_labels(labels: NDArray[np.uint8], geom: NDArray[np.int64], depth_m: NDArray[np.float32],
                       model: mujoco.MjModel, mjdata: mujoco.MjData, camera: str,
                       walls: list[tuple[PlacedObject, list[int]]]) -> NDArray[np.uint8]:
    """`labels` with each visible wall pixel of an upright vessel (`vessel_walls`) relabelled by the face it lies on:
    the camera sees an inner face where the ray runs away from the vessel's axis (contain), an
    outer face where it runs towards it (wrap-grasp). Points come from the clean depth render."""
    h, w = labels.shape
    cam = model.camera(camera).id
    fy = 0.5 * h / np.tan(0.5 * np.deg2rad(model.cam_fovy[cam]))
    v, u = np.mgrid[0:h, 0:w]
    ray_cam = np.stack([(u + 0.5 - 0.5 * w) / fy, -(v + 0.5 - 0.5 * h) / fy, -np.ones_like(u, float)], -1)
    ray_world = ray_cam @ mjdata.cam_xmat[cam].reshape(3, 3).T  # camera -> world directions, z-depth scaled
    out = labels.copy()
    for o, geoms in walls:
        mask = np.isin(geom, geoms) & (depth_m > 0)
        if not mask.any():
            continue
        points = mjdata.cam_xpos[cam] + ray_world[mask] * depth_m[mask, None]
        radial = points[:, :2] - np.asarray(o.position_m[:2])
        inner = np.einsum("ij,ij->i", radial, ray_world[mask][:, :2]) > 0
        out[mask] = np.where(inner, AFFORDANCE_ID["contain"], AFFORDANCE_ID["wrap-grasp"]).astype(np.uint8)
    return out


# ---- scenes -------------------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class PlacedObject:
    body: str
    model: ObjectModel
    position_m: tuple[float, float, float]  # object frame origin, world
    yaw_rad: float

    @property
    def center_world_m(self) -> NDArray[np.float64]:
        c = np.asarray(self.model.center_m)
        cz, sz = np.cos(self.yaw_rad), np.sin(self.yaw_rad)
        return np.asarray(self.position_m) + np.array([cz * c[0] - sz * c[1], sz * c[0] + cz * c[1], c[2]])


def place_objects(models: list[ObjectModel], rng: np.random.Generator) -> list[PlacedObject]:
    """Positions and yaws on the table top: apart from each other (bounding circles) and the base."""
    placed: list[PlacedObject] = []
    for k, m in enumerate(models):
        r = 0.5 * float(np.hypot(*m.size_m[:2]))
        for _ in range(200):
            xy = np.array([rng.uniform(*_TABLE_X), rng.uniform(*_TABLE_Y)])
            if k == 0 and rng.uniform() < 0.4:  # near the registered robot-to-human object place
                xy = np.array([0.28, -0.22]) + rng.uniform(-0.06, 0.06, 2)
            if np.hypot(*xy) < _BASE_CLEAR_M + r:
                continue
            if all(np.hypot(*(xy - p.position_m[:2])) > r + 0.5 * np.hypot(*p.model.size_m[:2]) + 0.01 for p in placed):
                break
        else:
            continue  # no room left on the table for this one
        c = np.asarray(m.center_m[:2])
        yaw = float(rng.uniform(-np.pi, np.pi))
        cz, sz = np.cos(yaw), np.sin(yaw)
        origin = xy - np.array([cz * c[0] - sz * c[1], sz * c[0] + cz * c[1]])  # the centre, not the origin, at xy
        placed.append(PlacedObject(body="object" if not placed else f"object-{len(placed)}", model=m,
                                   position_m=(float(origin[0]), float(origin[1]), TABLE_TOP_M + m.bottom_offset_m),
                                   yaw_rad=yaw))
    return placed


def random_cameras(objects: list[PlacedObject], data: AffordanceDataConfig, rng: np.random.Generator
                   ) -> list[tuple[str, NDArray, NDArray]]:
    """(camera model, position, look-at point) of each view: the table camera, close-ups, overviews."""
    views: list[tuple[str, NDArray, NDArray]] = []
    centres = np.array([o.center_world_m for o in objects])
    while len(views) < data.views_per_scene:
        u = rng.uniform()
        model = data.camera_models[rng.integers(len(data.camera_models))]
        if u < data.table_camera_prob:
            views.append((TABLE_CAMERA.model, np.asarray(TABLE_CAMERA.position_m) + rng.uniform(-0.04, 0.04, 3),
                          np.asarray(TABLE_CAMERA.look_at_m) + rng.uniform(-0.05, 0.05, 3)))
            continue
        if u < data.table_camera_prob + data.closeup_prob:
            target = centres[rng.integers(len(centres))] + rng.uniform(-0.02, 0.02, 3)
            dist = rng.uniform(data.distance_range_m[0], min(data.distance_range_m[1], data.distance_range_m[0] + 0.2))
        else:
            target = centres.mean(axis=0) + rng.uniform(-0.08, 0.08, 3)
            dist = rng.uniform(*data.distance_range_m)
        v = rng.normal(size=3)
        v[2] = abs(v[2])
        v /= np.linalg.norm(v)
        if v[2] < 0.35:  # at least ~20 degrees above the table top
            continue
        position = target + dist * v
        if position[2] < TABLE_TOP_M + 0.15:
            continue
        views.append((model, position, target))
    return views


def build_affordance_scene(objects: list[PlacedObject], views, data: AffordanceDataConfig, rng: np.random.Generator
                           ) -> mujoco.MjModel:
    """Compile the table, a random robot, the objects and one camera per view (cam0, cam1, ...)."""
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    _add_environment(spec)
    arm = ARMS.get(ARMS.names()[rng.integers(len(ARMS))])
    _add_robot(spec, arm, EFFECTORS.get(EFFECTORS.names()[rng.integers(len(EFFECTORS))]))
    for o in objects:
        add_object_body(spec.worldbody, o.model, name=o.body, pos_m=o.position_m,
                        quat_wxyz=tuple(axis_angle_to_quat([0.0, 0.0, 1.0], o.yaw_rad)))
    for k, (cam_model, position, target) in enumerate(views):
        fovy = CAMERA_MODELS.get(cam_model).intrinsics.fovy_deg
        spec.worldbody.add_camera(name=f"cam{k}", pos=list(position), fovy=fovy,
                                  quat=list(look_at_quat(position, target, np.array([0.0, 0.0, 1.0]))))
    model = spec.compile()
    data_ = mujoco.MjData(model)
    joints = [j for j in range(model.njnt) if model.joint(j).name.startswith("arm/")]
    for j, v in zip(joints, arm.home_qpos_rad):
        data_.qpos[model.jnt_qposadr[j]] = v
    model.qpos0[:] = data_.qpos  # the arm at home in every render (nothing is simulated)
    return model


def affordance_lut(model: mujoco.MjModel, objects: list[PlacedObject]) -> NDArray[np.uint8]:
    """Geom id -> UMD affordance id (0 for everything but the objects' parts)."""
    parts = {f"{o.body}/{p.name}": AFFORDANCE_ID[p.affordance.value] for o in objects for p in o.model.parts}
    return np.array([parts.get(model.geom(g).name, 0) for g in range(model.ngeom)], np.uint8)


def _recolour(model: mujoco.MjModel, objects: list[PlacedObject], base_rgba: NDArray, rng: np.random.Generator) -> None:
    """Per object: its built colours (restored from `base_rgba`), one random colour, or one per part."""
    for o in objects:
        geoms = [g for g in range(model.ngeom) if model.geom(g).name.startswith(o.body + "/")]
        mode = rng.integers(3)
        colour = _random_colour(rng, saturation=(0.0, 1.0), value=(0.15, 1.0))
        for g in geoms:
            if mode == 0:
                model.geom_rgba[g] = base_rgba[g]
            else:
                model.geom_rgba[g, :3] = colour if mode == 1 else _random_colour(rng, saturation=(0.0, 1.0), value=(0.15, 1.0))
                model.geom_rgba[g, 3] = 1.0


def _resize(image: NDArray, w: int, h: int, nearest: bool) -> NDArray:
    import cv2

    return cv2.resize(np.ascontiguousarray(image), (w, h), interpolation=cv2.INTER_NEAREST if nearest else cv2.INTER_AREA)


def scene_samples(data: AffordanceDataConfig, rng: np.random.Generator) -> list[dict[str, Any]]:
    """The accepted views of one random scene."""
    n = int(rng.integers(data.objects_per_scene[0], data.objects_per_scene[1] + 1))
    if data.categories == "umd":
        models = [tool_instance(TRAINING_CATEGORIES[rng.integers(len(TRAINING_CATEGORIES))], rng) for _ in range(n)]
    else:
        models = [category_instance(R2H_CATEGORIES[rng.integers(len(R2H_CATEGORIES))], rng) for _ in range(n)]
    objects = place_objects(models, rng)
    views = random_cameras(objects, data, rng)
    model = build_affordance_scene(objects, views, data, rng)
    lut = affordance_lut(model, objects)
    base_rgba = model.geom_rgba.copy()
    randomize_appearance(model, rng, RandomizationConfig(colours=False, skin_tone=False))
    mjdata = mujoco.MjData(model)
    mujoco.mj_forward(model, mjdata)
    walls = vessel_walls(model, objects) if data.umd_vessel_faces else []
    dark = {g for o in objects if o.model.dark_or_shiny
            for g in range(model.ngeom) if model.geom(g).name.startswith(o.body + "/")}
    out = []
    renderers: dict[tuple[int, int], mujoco.Renderer] = {}
    relight = RandomizationConfig(textures=False, colours=False, skin_tone=False)
    try:
        for k, (cam_model, _, _) in enumerate(views):
            cm = CAMERA_MODELS.get(cam_model).scaled(data.render_width_px)
            w, h = cm.intrinsics.width_px, cm.intrinsics.height_px
            if (w, h) not in renderers:
                renderers[(w, h)] = sized_renderer(model, w, h)
            r = renderers[(w, h)]
            if k:
                randomize_appearance(model, rng, relight)
            _recolour(model, objects, base_rgba, rng)
            r.update_scene(mjdata, camera=f"cam{k}")
            rgb = r.render().copy()
            r.enable_depth_rendering()
            r.update_scene(mjdata, camera=f"cam{k}")
            depth = r.render().astype(np.float32)
            r.disable_depth_rendering()
            r.enable_segmentation_rendering()
            r.update_scene(mjdata, camera=f"cam{k}")
            raw = r.render()
            r.disable_segmentation_rendering()
            geom = np.where(raw[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM), raw[..., 0], -1)
            labels = np.where(geom >= 0, lut[np.clip(geom, 0, None)], 0).astype(np.uint8)
            if (labels > 0).mean() < data.min_object_fraction:
                continue
            if data.umd_vessel_faces:
                labels = vessel_face_labels(labels, geom, depth, model, mjdata, f"cam{k}", walls)
            depth[depth > cm.depth_max_m * 2] = 0.0
            depth = apply_depth_noise(depth, cm.noise, rng, dark_or_shiny_mask=np.isin(geom, list(dark)),
                                      depth_min_m=cm.depth_min_m, depth_max_m=cm.depth_max_m)
            W, H = data.width_px, data.height_px
            out.append({"rgb": _resize(rgb, W, H, False), "labels": _resize(labels, W, H, True),
                        "depth_m": _resize(depth, W, H, True).astype(np.float16)})
    finally:
        for r in renderers.values():
            r.close()
    return out


# ---- the data set -------------------------------------------------------------------------------
def _shard_sizes(data: AffordanceDataConfig) -> list[int]:
    full, rest = divmod(data.samples, data.shard_size)
    return [data.shard_size] * full + ([rest] if rest else [])


def _write_shard(folder: Path, data: AffordanceDataConfig, index: int, size: int) -> tuple[str, int]:
    """Shard `index` (skipped when present); returns (name, scenes drawn)."""
    name = f"shard_{index:03d}.npz"
    if (folder / name).is_file():
        with np.load(folder / name) as f:
            return name, int(len(np.unique(f["scene"])))
    rng = np.random.default_rng([_SPLIT_BASE[data.split] + data.seed, index])
    samples: list[dict[str, Any]] = []
    scenes = 0
    while len(samples) < size:
        new = scene_samples(data, rng)[:size - len(samples)]
        for s in new:
            s["scene"] = np.int32(index * 100_000 + scenes)
        samples += new
        scenes += 1
    tmp = folder / f".{name}.{os.getpid()}.tmp.npz"
    np.savez_compressed(tmp, **{k: np.stack([s[k] for s in samples]) for k in samples[0]})
    tmp.replace(folder / name)  # atomic: an interrupted run leaves no half shard to resume from
    return name, scenes


def _worker(args: tuple) -> tuple[str, int]:
    import handoverkit  # noqa: F401  (MUJOCO_GL in the spawned child)

    return _write_shard(*args)


def generate_dataset(folder: str | Path, data: AffordanceDataConfig = AffordanceDataConfig(), *,
                     jobs: int = 1, progress: bool = True) -> dict:
    """Write (or complete) the data set in `folder`; returns the manifest. Shards already present
    are kept, so an interrupted run resumes; a folder made with another config is refused."""
    if not (isinstance(jobs, int) and 1 <= jobs <= 64):
        raise ConfigError(f"jobs must be an integer in [1, 64], got {jobs!r}")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    manifest_path = folder / "manifest.json"
    config = json.loads(json.dumps(asdict(data)))
    old: dict = {}
    if manifest_path.is_file():
        old = json.loads(manifest_path.read_text())
        if old.get("config") != config:
            raise ConfigError(f"{folder} holds a data set made with another config; use an empty folder "
                              f"(old: {old.get('config')}, new: {config})")
    else:
        manifest_path.write_text(json.dumps({"complete": False, "config": config}, indent=2))
    sizes = _shard_sizes(data)
    t0 = time.perf_counter()
    tasks = [(folder, data, k, n) for k, n in enumerate(sizes)]
    done: list[tuple[str, int]] = []
    if jobs == 1:
        for t in tasks:
            done.append(_write_shard(*t))
            if progress:
                print(f"affordance data: shard {len(done)}/{len(tasks)} ({time.perf_counter() - t0:.0f} s)", flush=True)
    else:
        import multiprocessing as mp

        with mp.get_context("spawn").Pool(jobs) as pool:
            for res in pool.imap(_worker, tasks):
                done.append(res)
                if progress:
                    print(f"affordance data: shard {len(done)}/{len(tasks)} ({time.perf_counter() - t0:.0f} s)", flush=True)
    labels = np.concatenate([np.load(folder / s)["labels"].reshape(-1) for s, _ in done])
    manifest = {"complete": True, "seed": data.seed, "split": data.split, "jobs": jobs, "count": data.samples,
                "classes": list(UMD_AFFORDANCES), "shards": [s for s, _ in done], "scenes": sum(n for _, n in done),
                # a resumed run adds its time to that of the run it completes
                "seconds": round(time.perf_counter() - t0 + float(old.get("seconds", 0.0)), 1),
                "class_fractions": [round(float((labels == c).mean()), 5) for c in range(len(UMD_AFFORDANCES))],
                "config": config}
    manifest_path.write_text(json.dumps(manifest, indent=2))
    return manifest


def load_dataset(folder: str | Path, *, depth: bool = False) -> dict[str, Any]:
    """{"rgb", "labels", "scene", "manifest"} (and "depth_m" with `depth`) of a complete data set."""
    folder = Path(folder)
    path = folder / "manifest.json"
    manifest = json.loads(path.read_text()) if path.is_file() else {}
    if not manifest.get("complete"):
        raise ConfigError(f"{folder} holds no complete affordance data set (manifest.json missing or the "
                          "generation unfinished); generate it with scripts/train_affordance.py")
    keys = ("rgb", "labels", "scene") + (("depth_m",) if depth else ())
    parts = [np.load(folder / s) for s in manifest["shards"]]
    out: dict[str, Any] = {k: np.concatenate([p[k] for p in parts]) for k in keys}
    out["manifest"] = manifest
    return out


__all__ = ["AffordanceDataConfig", "PlacedObject", "affordance_lut", "build_affordance_scene", "generate_dataset",
           "load_dataset", "place_objects", "random_cameras", "scene_samples"]
