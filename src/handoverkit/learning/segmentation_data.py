"""A seeded, domain-randomised data set for the hand/object segmenter (stands in for the seed 004's
YOLOv8, III-A2 and Algorithm 1, whose pretrained weights cannot be had here).

Each sample is what the soft-handover pipeline hands its segmenter: the image region onto which a
0.30 m cube around the hand projects (`object_mask.cube_region`), resized to `size_px` square,
with per-pixel labels 0 background, 1 hand (the giver: hand, skin and sleeve), 2 object.

For every scene: a random object (`sim.objects.OBJECTS`), hold (pinch, multi-finger, open palm),
presentation, offer point, roll and pitch, arm and end-effector; `randomize_config` jitters it and
`randomize_appearance` repaints it (except in `plain_prob` of the scenes, left as registered, the
look of the benchmark's scenes; in the others the hand keeps its skin texture with probability
`natural_skin_prob`, else gets a random pattern as every other texture). `views_per_scene`
cameras look at the offered object from 0.4-1.2 m (the registered scene cameras sit 0.9-1.2 m
away), from anywhere but behind the giver's forearm, with the project's camera models (RealSense
D435, Kinect v1) rendered at a width drawn from `render_widths_px`; between views the colours,
skin tone and lights are drawn again (the textures stay: they are uploaded once per renderer). The crop is centred on the
ground-truth palm (between keypoints 9 and 13) with a jitter of `crop_jitter_m` per axis, standing
in for the error of the estimated hand position; ground truth is used for data generation only.

Output: `shard_NNN.npz` files (compressed; `rgb` N x S x S x 3 uint8, `labels` N x S x S uint8,
`scene` N int32 (views of one scene share it: split train and validation by it), optionally
`depth_m` N x S x S float16, the noisy depth of the crop, and `hand_depth_m` N float32, the depth of
the jittered hand position the crop is centred on) and `manifest.json` (seed, count, classes,
config, time). `jobs` > 1 generates in that many processes, each from its own seed sequence
(`numpy.random.SeedSequence([seed, job])`), into the same folder.
"""
from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.camera import RGBDFrame
from handoverkit.core.errors import ConfigError, HandoverkitError, PerceptionError
from handoverkit.core.geometry import Pose, Vec3, matrix_to_quat
from handoverkit.core.observations import FINGERTIPS, HandObservation
from handoverkit.perception.object_mask import CUBE_SIDE_M, ImageRegion, cube_region
from handoverkit.sim.arms import ARMS
from handoverkit.sim.config import CameraMount, GiverConfig, HoldType, Presentation, SceneConfig
from handoverkit.sim.effectors import EFFECTORS
from handoverkit.sim.giver import place_giver
from handoverkit.sim.objects import OBJECTS
from handoverkit.sim.randomize import RandomizationConfig, randomize_appearance, randomize_config
from handoverkit.sim.scene import build_scene
from handoverkit.sim.world import ENTITIES, SimWorld, instance_mask

CLASSES = ("background", "hand", "object")
SEGMENTER_CAMERA_MODELS = ("realsense-d435", "kinect-v1")
_GIVER, _OBJECT = ENTITIES.index("giver"), ENTITIES.index("object")


@dataclass(frozen=True, kw_only=True)
class SegmentationDataConfig:
    samples: int = 2400
    seed: int = 0
    size_px: int = 128  # side of the square network input
    views_per_scene: int = 10  # cameras per compiled scene (compiling, settling and a renderer cost ~0.5 s)
    distance_range_m: tuple[float, float] = (0.4, 1.2)  # camera to offered object
    render_widths_px: tuple[int, ...] = (320, 320, 320, 320, 320, 640)  # drawn per scene: 320 is cheap, 640 as at test time
    camera_models: tuple[str, ...] = SEGMENTER_CAMERA_MODELS
    cube_side_m: float = CUBE_SIDE_M
    crop_jitter_m: float = 0.02  # uniform, per axis, of the cube centre around the true palm
    natural_skin_prob: float = 0.6  # scenes whose hand keeps its skin texture (else a random pattern)
    plain_prob: float = 0.2  # scenes left as the scene registry paints them (no appearance randomisation)
    min_hand_fraction: float = 0.003  # views whose crop shows less of the hand are dropped
    store_depth: bool = True  # the noisy depth crop and the hand's depth, for a network that reads depth
    shard_size: int = 500

    def __post_init__(self) -> None:
        if not 1 <= self.samples <= 1_000_000:
            raise ConfigError(f"samples must be in [1, 1e6], got {self.samples}")
        if not 32 <= self.size_px <= 512 or self.size_px % 16:
            raise ConfigError(f"size_px must be a multiple of 16 in [32, 512], got {self.size_px}")
        if not 1 <= self.views_per_scene <= 16:
            raise ConfigError(f"views_per_scene must be in [1, 16], got {self.views_per_scene}")
        lo, hi = self.distance_range_m
        if not 0.2 <= lo <= hi <= 3.0:
            raise ConfigError(f"distance_range_m must satisfy 0.2 <= low <= high <= 3 m, got {self.distance_range_m}")
        if not self.render_widths_px or not all(64 <= w <= 1920 for w in self.render_widths_px):
            raise ConfigError(f"render_widths_px must be widths in [64, 1920], got {self.render_widths_px}")
        if not 0.0 <= self.crop_jitter_m <= 0.1:
            raise ConfigError(f"crop_jitter_m must be in [0, 0.1] m, got {self.crop_jitter_m}")
        for name in ("natural_skin_prob", "plain_prob"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ConfigError(f"{name} must be in [0, 1], got {getattr(self, name)}")
        if self.shard_size < 1:
            raise ConfigError(f"shard_size must be positive, got {self.shard_size}")
        if not self.camera_models:
            raise ConfigError("camera_models must name at least one camera model")


# ---- scenes -------------------------------------------------------------------------------------
def _random_giver(rng: np.random.Generator) -> GiverConfig:
    hold = list(HoldType)[rng.integers(len(HoldType))]
    presentation = Presentation.LATERAL if rng.uniform() < 0.25 else Presentation.FRONTAL
    if presentation is Presentation.LATERAL:
        p = (rng.uniform(0.35, 0.55), rng.uniform(0.15, 0.35), rng.uniform(0.9, 1.25))
    else:
        p = (rng.uniform(0.40, 0.70), rng.uniform(-0.20, 0.20), rng.uniform(0.9, 1.3))
    return GiverConfig(hold=hold, presentation=presentation, object_position_m=cast(Vec3, tuple(float(v) for v in p)),
                       roll_deg=float(rng.uniform(-35, 35)), pitch_deg=float(rng.uniform(-25, 25)))


def _random_cameras(config: SceneConfig, data: SegmentationDataConfig, rng: np.random.Generator) -> tuple[CameraMount, ...]:
    """Cameras 0.4-1.0 m from the offered object, not behind the giver's forearm, above the table."""
    obj = OBJECTS.get(config.object)
    placement = place_giver(cast(GiverConfig, config.giver), obj.bounds_m, obj.grip_point_m)  # scenes with a giver
    target = np.asarray(placement.object_position_m, float)
    forearm = np.asarray(placement.root_position_m, float) - target
    forearm /= np.linalg.norm(forearm)
    mounts: list[CameraMount]
    mounts, width = [], int(data.render_widths_px[rng.integers(len(data.render_widths_px))])
    while len(mounts) < data.views_per_scene:
        v = rng.normal(size=3)
        v /= np.linalg.norm(v)
        position = target + rng.uniform(*data.distance_range_m) * v
        if v @ forearm > np.cos(np.radians(75)) or v[2] < -0.35 or position[2] < 0.85:
            continue
        look_at = target + rng.uniform(-0.05, 0.05, 3)
        mounts.append(CameraMount(name=f"seg{len(mounts)}", model=data.camera_models[rng.integers(len(data.camera_models))],
                                  position_m=cast(Vec3, tuple(float(x) for x in position)),
                                  look_at_m=cast(Vec3, tuple(float(x) for x in look_at)),
                                  width_px=width))
    return tuple(mounts)


def random_scene(data: SegmentationDataConfig, rng: np.random.Generator) -> SceneConfig:
    """A random human-to-robot scene with `data.views_per_scene` cameras aimed at the object."""
    config = SceneConfig(arm=ARMS.names()[rng.integers(len(ARMS))],
                         effector=EFFECTORS.names()[rng.integers(len(EFFECTORS))],
                         object=OBJECTS.names()[rng.integers(len(OBJECTS))], giver=_random_giver(rng), cameras=())
    config = randomize_config(config, rng)
    return replace(config, cameras=_random_cameras(config, data, rng))


# ---- one view -----------------------------------------------------------------------------------
def ground_truth_hand(world: SimWorld, frame: RGBDFrame, rng: np.random.Generator | None = None,
                      jitter_m: float = 0.0) -> HandObservation:
    """The giver's hand as the pipeline would estimate it, from the simulator's keypoints: the
    position between keypoints 9 and 13 (plus a uniform jitter), z the keypoint plane's normal
    toward the camera, x from the wrist toward keypoint 9."""
    T = frame.T_world_camera.matrix
    kp = (world.ground_truth().hand_keypoints_m - T[:3, 3]) @ T[:3, :3]
    plane = kp[[i for i in range(21) if i not in FINGERTIPS]]
    _, _, vt = np.linalg.svd(plane - plane.mean(axis=0))
    z = vt[2] if vt[2] @ plane.mean(axis=0) < 0 else -vt[2]
    x = kp[9] - kp[0]
    x -= (x @ z) * z
    x /= np.linalg.norm(x)
    R = np.column_stack([x, np.cross(z, x), z])
    position = (kp[9] + kp[13]) / 2
    if rng is not None and jitter_m > 0:
        position = position + rng.uniform(-jitter_m, jitter_m, 3)
    return HandObservation(keypoints_px=frame.intrinsics.project(kp), keypoints_camera_m=kp,
                           keypoint_valid=np.ones(21, bool), plane_inlier=np.ones(21, bool), handedness="Right",
                           score=1.0, position_camera_m=position,
                           T_camera_hand=Pose(position_m=tuple(position), quat_wxyz=tuple(matrix_to_quat(R))),
                           plane_residual_m=0.0, camera_name=frame.camera_name)


def resize_crop(image: NDArray, region: ImageRegion, size_px: int, *, nearest: bool = False) -> NDArray:
    """`image[region]` resized to size_px x size_px (area averaging, or nearest for labels)."""
    import cv2

    crop = np.ascontiguousarray(image[region.slices])
    return cv2.resize(crop, (size_px, size_px), interpolation=cv2.INTER_NEAREST if nearest else cv2.INTER_AREA)


def labels_from_entities(entities: NDArray[np.int32]) -> NDArray[np.uint8]:
    """Per-pixel CLASSES index from the simulator's entity image (giver -> hand, object -> object)."""
    out = np.zeros(entities.shape, np.uint8)
    out[entities == _GIVER] = CLASSES.index("hand")
    out[entities == _OBJECT] = CLASSES.index("object")
    return out


def render_sample(world: SimWorld, camera: str, data: SegmentationDataConfig, rng: np.random.Generator
                  ) -> dict[str, Any] | None:
    """One crop (rgb, labels, optionally depth) from `camera`, or None when the crop misses the
    hand (the cube projects outside the image, or the hand is hidden)."""
    frame, seg = world.render(camera, noise=data.store_depth, segmentation=True)
    hand = ground_truth_hand(world, frame, rng, data.crop_jitter_m)
    try:
        region = cube_region(hand, frame.intrinsics, data.cube_side_m)
    except PerceptionError:
        return None
    if min(region.shape) < 16:
        return None
    labels = labels_from_entities(instance_mask(world, seg))
    crop_labels = labels[region.slices]
    if (crop_labels == CLASSES.index("hand")).mean() < data.min_hand_fraction:
        return None  # (a view whose object the hand hides is kept: the segmenter must then find none)
    sample: dict[str, Any] = {"rgb": resize_crop(frame.rgb, region, data.size_px),
              "labels": resize_crop(labels, region, data.size_px, nearest=True)}
    if data.store_depth:
        sample["depth_m"] = resize_crop(frame.depth_m, region, data.size_px, nearest=True).astype(np.float16)
        sample["hand_depth_m"] = np.float32(hand.position_camera_m[2])
    return sample


def _randomize(model, rng: np.random.Generator, *, natural_skin: bool) -> None:
    """`randomize_appearance`, which repaints every texture, the hand's skin included; with
    `natural_skin` the skin texture is put back (the skin tone still varies, through its material)."""
    skin = [t for t in range(model.ntex) if model.texture(t).name.endswith("skin")] if natural_skin else []
    spans = [(int(model.tex_adr[t]), int(model.tex_width[t] * model.tex_height[t] * model.tex_nchannel[t])) for t in skin]
    saved = [model.tex_data[a:a + n].copy() for a, n in spans]
    randomize_appearance(model, rng)
    for (a, n), data in zip(spans, saved):
        model.tex_data[a:a + n] = data


def scene_samples(data: SegmentationDataConfig, rng: np.random.Generator) -> list[dict[str, Any]]:
    """All accepted views of one random scene (empty if the scene cannot be built)."""
    config = random_scene(data, rng)
    try:
        scene = build_scene(config)
    except HandoverkitError:  # an impossible pose (object inside the hand): draw another scene
        return []
    plain = rng.uniform() < data.plain_prob
    if not plain:
        _randomize(scene.model, rng, natural_skin=rng.uniform() < data.natural_skin_prob)
    world = SimWorld(scene, seed=int(rng.integers(2**31)))
    recolour = RandomizationConfig(textures=False)
    out = []
    try:
        for k, cam in enumerate(config.cameras):
            if k and not plain:
                randomize_appearance(scene.model, rng, recolour)
            sample = render_sample(world, cam.name, data, rng)
            if sample is not None:
                out.append(sample)
    finally:
        world.close()
    return out


# ---- the data set -------------------------------------------------------------------------------
def _generate_part(folder: Path, data: SegmentationDataConfig, samples: int, part: int | None,
                   progress: bool) -> tuple[list[str], int]:
    """`samples` samples into shards of `folder`; (shard names, scenes). `part` None: the
    single-process stream from `data.seed`; else part `part` of a parallel run."""
    from tqdm import tqdm

    rng = np.random.default_rng(data.seed if part is None else [data.seed, part])
    prefix = "shard_" if part is None else f"shard_p{part}_"
    scene_base = 0 if part is None else part * 1_000_000  # scene ids stay unique across parts
    shards: list[str]
    shards, pending, count, scenes = [], [], 0, 0
    desc = "segmentation data" if part is None else f"segmentation data, part {part}"
    with tqdm(total=samples, desc=desc, unit="sample", disable=not progress, position=part or 0) as bar:
        while count < samples:
            new = scene_samples(data, rng)[:samples - count]
            for sample in new:
                sample["scene"] = np.int32(scene_base + scenes)
            scenes += 1
            pending += new
            count += len(new)
            bar.update(len(new))
            while len(pending) >= data.shard_size or (pending and count >= samples):
                name = f"{prefix}{len(shards):03d}.npz"
                np.savez_compressed(folder / name, **{k: np.stack([s[k] for s in pending[:data.shard_size]])
                                                      for k in pending[0]})
                shards.append(name)
                pending = pending[data.shard_size:]
    return shards, scenes


def _part_worker(args: tuple) -> tuple[list[str], int]:
    import threading

    from tqdm import tqdm

    import handoverkit  # noqa: F401  (MUJOCO_GL in the child)

    # tqdm's default lock is a multiprocessing one, which the spawned child leaks at exit
    # (a resource_tracker warning); bars in one child need only a thread lock.
    tqdm.set_lock(threading.RLock())
    return _generate_part(*args)


def generate_dataset(folder: str | Path, data: SegmentationDataConfig = SegmentationDataConfig(), *,
                     progress: bool = True, jobs: int = 1) -> dict:
    """Write `data.samples` samples as shards plus manifest.json into `folder`; returns the manifest."""
    if not (isinstance(jobs, int) and 1 <= jobs <= 64):
        raise ConfigError(f"jobs must be an integer in [1, 64], got {jobs!r}")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    for old in folder.glob("shard_*.npz"):
        old.unlink()
    t0 = time.perf_counter()
    if jobs == 1:
        shards, scenes = _generate_part(folder, data, data.samples, None, progress)
    else:
        import multiprocessing as mp

        sizes = [data.samples // jobs + (k < data.samples % jobs) for k in range(jobs)]
        from handoverkit.plugins import load_plugins, loaded_plugins

        # Spawned workers start with the built-in registries: they load the same user plugins first.
        with mp.get_context("spawn").Pool(jobs, initializer=load_plugins, initargs=(list(loaded_plugins()),)) as pool:
            parts = pool.map(_part_worker, [(folder, data, n, k, progress) for k, n in enumerate(sizes)])
        shards, scenes = [s for p in parts for s in p[0]], sum(p[1] for p in parts)
    labels = np.concatenate([np.load(folder / s)["labels"].reshape(-1) for s in shards])
    manifest = {"seed": data.seed, "jobs": jobs, "count": data.samples, "classes": list(CLASSES), "shards": shards,
                "scenes": scenes, "seconds": round(time.perf_counter() - t0, 1),
                "class_fractions": [round(float((labels == c).mean()), 4) for c in range(len(CLASSES))],
                "config": asdict(data)}
    text = json.dumps(manifest, indent=2)
    (folder / "manifest.json").write_text(text)
    return json.loads(text)


def load_dataset(folder: str | Path) -> tuple[NDArray[np.uint8], NDArray[np.uint8], NDArray[np.int32], dict]:
    """(rgb N x S x S x 3, labels N x S x S, scene index N, manifest) of a generated data set."""
    folder = Path(folder)
    path = folder / "manifest.json"
    if not path.is_file():
        raise ConfigError(f"{folder} holds no manifest.json; generate the data set first "
                          "(.venv/bin/python scripts/train_segmenter.py)")
    manifest = json.loads(path.read_text())
    parts = [np.load(folder / s) for s in manifest["shards"]]
    return tuple(np.concatenate([p[k] for p in parts]) for k in ("rgb", "labels", "scene")) + (manifest,)


def load_depth(folder: str | Path) -> tuple[NDArray[np.float16], NDArray[np.float32]]:
    """(depth N x S x S in metres, hand depth N) of a data set generated with `store_depth`."""
    folder = Path(folder)
    manifest = json.loads((folder / "manifest.json").read_text())
    parts = [np.load(folder / s) for s in manifest["shards"]]
    if not all("depth_m" in p and "hand_depth_m" in p for p in parts):
        raise ConfigError(f"the data set in {folder} holds no depth (generated with store_depth=False); "
                          "generate it again to train a network that reads depth")
    return np.concatenate([p["depth_m"] for p in parts]), np.concatenate([p["hand_depth_m"] for p in parts])


__all__ = ["CLASSES", "SegmentationDataConfig", "generate_dataset", "ground_truth_hand", "labels_from_entities",
           "load_dataset", "load_depth", "random_scene", "render_sample", "resize_crop", "scene_samples"]
