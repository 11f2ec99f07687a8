"""Turn the generator's per-object shards (`object-NNNNN.npz`, generate.py) into AHG-Net's sample
format `handoverkit-dex/1` (docs/dexterous_net.md): one sample per partial cloud.

Per cloud: the points go into the optical frame of the camera that saw them (z forward, x right,
y down: the frame a pipeline's clouds are in), farthest-point sampled to 256 (repeated when fewer);
normals estimated as at inference (`predict.estimate_normals`, PCA of 12 neighbours among the cloud's
points, turned towards the camera) so the net trains on the normals it will see; per point and
taxonomy the registered grasp: graspable, the tcp orientation (the generator stores the hand base's:
R_tcp = R_base @ TCP_QUAT), depth and 20 joints. Depth is the registered tcp's offset from this
point along this point's normal, (p - tcp) . n: the registered grasp belongs to a surface point up to
2 cm away, and a grasp is executed at `p - depth * n` (the format's convention), so the projection
is what puts the tcp back where the annotation had it along the approach.

    python -m handoverkit.learning.dex_data.export runs/dex_sim_data/train runs/dex_sim_ahg/train --objects 0:100
"""
from __future__ import annotations

import argparse
import json
import re
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import ConfigError, HandoverkitError
from handoverkit.core.geometry import matrix_to_quat, quat_to_matrix
from handoverkit.learning.ahg.dataset import NUM_POINTS, DexSamples, validate_dex_dir, write_dex_dir
from handoverkit.learning.dex_data.taxonomy import TAXONOMIES
from handoverkit.learning.dex_data.views import CAMERAS, camera_eyes, look_at

MJCAM_TO_OPTICAL = np.diag([1.0, -1.0, -1.0])  # MuJoCo's camera looks along -z with y up
MIN_VIEW_POINTS = 16  # AHG-Net's minimum (predict.MIN_POINTS)


def camera_optical_pose(camera: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """World position and rotation (columns x right, y down, z forward) of data-set camera `camera`."""
    eye = camera_eyes()[camera % CAMERAS]
    return eye, look_at(eye) @ MJCAM_TO_OPTICAL


def snake(name: str) -> str:
    """The generator's taxonomy name (`pen-pinch`) as the sample format spells it (`pen_pinch`)."""
    return name.replace("-", "_")


def view_sample(z: dict[str, NDArray], view: int, columns: Sequence[int], rng: np.random.Generator) -> dict[str, NDArray] | None:
    """One handoverkit-dex/1 sample (camera frame) from view `view` of a loaded object shard; None
    when the cloud has fewer than MIN_VIEW_POINTS points."""
    from handoverkit.learning.ahg.predict import estimate_normals, resample_indices

    n = int(z["view_count"][view])
    if n < MIN_VIEW_POINTS:
        return None
    pts_w = z["view_points_m"][view, :n]
    eye, R_wc = camera_optical_pose(view)
    # a random start for FPS: another cover of the cloud per view (the first point is arbitrary anyway)
    order = rng.permutation(n)
    idx = order[resample_indices(n, NUM_POINTS, pts_w[order])]
    nrm_w = estimate_normals(pts_w[idx], pts_w, viewpoint_m=eye)
    cols = np.asarray(columns)
    g = z["view_graspable"][view, idx][:, cols].astype(bool)  # 256 x T
    base_q = z["view_hand_quat_wxyz"][view, idx][:, cols]
    base_p = z["view_hand_pos_m"][view, idx][:, cols]
    from handoverkit.sim.effectors.dexterous import TCP_POS, TCP_QUAT

    R_base_tcp = quat_to_matrix(np.array(TCP_QUAT))
    quat = np.zeros((NUM_POINTS, len(cols), 4))
    quat[..., 0] = 1.0
    depth = np.zeros((NUM_POINTS, len(cols)))
    for i, t in zip(*np.nonzero(g)):
        R_wb = quat_to_matrix(base_q[i, t])
        tcp_w = base_p[i, t] + R_wb @ np.array(TCP_POS)
        quat[i, t] = matrix_to_quat(R_wc.T @ R_wb @ R_base_tcp)
        depth[i, t] = float((pts_w[idx[i]] - tcp_w) @ nrm_w[i])
    joints = np.where(g[..., None], np.nan_to_num(z["view_joints_rad"][view, idx][:, cols]), 0.0)
    return {"points": ((pts_w[idx] - eye) @ R_wc).astype(np.float32), "normals": (nrm_w @ R_wc).astype(np.float32),
            "graspable": g.astype(np.uint8), "depth_m": depth.astype(np.float32), "quat_wxyz": quat.astype(np.float32),
            "joints_rad": joints.astype(np.float32)}


def _object_shards(src: Path, objects: Sequence[int] | None) -> list[Path]:
    # exactly object-NNNNN.npz: a generator killed mid-write leaves object-NNNNN.PID.tmp.npz beside them
    found = sorted(p for p in src.glob("object-*.npz") if re.fullmatch(r"object-\d+\.npz", p.name))
    if not found:
        raise ConfigError(f"{src} holds no object-NNNNN.npz shards (made by `handoverkit dataset dexterous`)")
    if objects is None:
        return found
    wanted = {int(i) for i in objects}
    return [p for p in found if int(p.stem.split("-")[1]) in wanted]


def export_ahg(src: str | Path, out: str | Path, *, objects: Sequence[int] | None = None, seed: int = 0,
               shard_size: int = 64, progress: bool = True) -> dict:
    """Convert the generator's folder `src` (all its objects, or the indices `objects`) into a
    handoverkit-dex/1 folder `out` (camera frame), checked by validate_dex_dir; returns its manifest."""
    src = Path(src)
    conf = {}
    if (src / "manifest.json").is_file():
        conf = json.loads((src / "manifest.json").read_text()).get("config", {})
    names = conf.get("annotation", {}).get("taxonomies") or [t.name for t in TAXONOMIES]
    taxes = [t for t in TAXONOMIES if t.name in names]
    columns = [t.index for t in taxes]
    rng = np.random.default_rng(seed)
    samples: list[dict[str, NDArray]] = []
    used: list[str] = []
    from tqdm import tqdm

    shards = _object_shards(src, objects)
    for shard in tqdm(shards, desc=f"export to {Path(out).name}", unit="object", disable=not progress or len(shards) < 2):
        with np.load(shard, allow_pickle=False) as npz:
            z = {k: npz[k] for k in npz.files}
        if "view_count" not in z:
            continue  # made with --views 0: no partial clouds
        got = [s for v in range(len(z["view_count"])) if (s := view_sample(z, v, columns, rng)) is not None]
        samples += got
        if got:
            used.append(str(z["object_name"]))
    if not samples:
        raise ConfigError(f"{src}: no partial cloud with >= {MIN_VIEW_POINTS} points among the chosen objects")
    data = DexSamples(**{k: np.stack([s[k] for s in samples]) for k in samples[0]},
                      taxonomies=tuple(snake(t.name) for t in taxes), frame="camera")
    write_dex_dir(out, data, shard_size=shard_size, source=str(src), objects=used,
                  positives=data.graspable.reshape(-1, len(taxes)).mean(0).round(4).tolist(), generator_config=conf)
    return validate_dex_dir(out)


def parse_range(text: str) -> list[int]:
    """`0:100` (start:stop), `3,5,8` or `7` as object indices."""
    try:
        if ":" in text:
            a, b = text.split(":")
            return list(range(int(a), int(b)))
        return [int(v) for v in text.split(",")]
    except ValueError:
        raise ConfigError(f"--objects takes START:STOP or comma-separated indices, got {text!r}") from None


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m handoverkit.learning.dex_data.export",
                                 description="generator shards -> AHG-Net handoverkit-dex/1 samples (camera frame)")
    ap.add_argument("src", help="a folder made by `handoverkit dataset dexterous`")
    ap.add_argument("out", help="the handoverkit-dex/1 folder to write")
    ap.add_argument("--objects", help="object indices START:STOP or a,b,c (default all)")
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args(argv)
    try:
        m = export_ahg(a.src, a.out, objects=parse_range(a.objects) if a.objects else None, seed=a.seed)
    except HandoverkitError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"{a.out}: {m['count']} samples from {len(m['objects'])} objects, taxonomies {m['taxonomies']}, "
          f"positives per taxonomy {m['positives']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())


__all__ = ["camera_optical_pose", "export_ahg", "main", "parse_range", "snake", "view_sample"]
