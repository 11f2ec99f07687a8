"""HANet inference on any RGB-D frame: the four graspable-probability maps at the frame's size and
the best parallel-jaw grasp candidates (seed 001 Sec. III-B: the best pixel of the four maps is the
grasp point; its depth gives the 3-D target, theta the jaws' closing direction).

A frame of any size is resized to the net's input (`BackboneSpec.input_size_px`; area for RGB,
nearest for depth so that missing depth stays missing) and the maps are upsampled straight to the
frame's size, so pixels are in the input image. Imports torch (not handoverkit.sim): load it to run
a net, not to describe one.

With a `grasping.depth_quality.DepthQuality` (tabletop views), the maps are multiplied by its gate
(a grasp must be on an object standing out of the table, away from the border, within the jaws'
opening), and where the net prefers no feasible pixel over its typical pixel the component's
geometric grasp comes first (`source` "geometry").

Grasp frame (camera frame, quaternion w, x, y, z): z is the approach, along the camera ray through
the pixel (away from the camera); y is the jaws' closing direction, the image direction theta
(counter-clockwise from image +x, 90 deg = image up) made orthogonal to z; x = y cross z.
"""
from __future__ import annotations

import json
import math
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import torch
from numpy.typing import NDArray
from torch.nn import functional as F

from handoverkit.core.errors import ConfigError, HandoverkitError
from handoverkit.core.geometry import matrix_to_quat
from handoverkit.learning.hanet.model import HANet, load_hanet, preprocess

if TYPE_CHECKING:
    from handoverkit.grasping.depth_quality import DepthQuality

__all__ = ["DEPTH_SEARCH_PX", "SHIPPED_WEIGHTS", "WEIGHTS_DIR", "FramePrediction", "GraspCandidate", "candidate_pose",
           "graspable_maps", "load_model", "predict_frame", "predict_grasps", "resolve_weights"]

DEPTH_SEARCH_PX = 4  # a candidate without depth takes the nearest valid depth within this many pixels
WEIGHTS_DIR = Path(__file__).with_name("weights")
# Shipped weights (made by scripts/train_hanet.py; each sidecar names the command and its time).
SHIPPED_WEIGHTS = {"fed-hanet": "fed-hanet.pt", "fed-hanet-depth": "fed-hanet-depth.pt",
                   "central-hanet": "central-hanet.pt"}


def resolve_weights(ref: str | Path) -> Path:
    """A shipped name (fed-hanet, fed-hanet-depth, central-hanet) or a path to a .pt with its .pt.json."""
    name = str(ref)
    if name in SHIPPED_WEIGHTS:
        return WEIGHTS_DIR / SHIPPED_WEIGHTS[name]
    path = Path(name)
    if path.suffix != ".pt" or not path.is_file():
        raise ConfigError(f"model {name!r} is neither a shipped name ({', '.join(SHIPPED_WEIGHTS)}) nor an existing "
                          ".pt file (with its .pt.json sidecar)")
    return path


def load_model(ref: str | Path) -> HANet:
    """The HANet of a shipped name or a .pt path, in eval mode; ConfigError naming the file otherwise."""
    path = resolve_weights(ref)
    _check_sidecar_types(path.with_suffix(path.suffix + ".json"))
    if path.is_file() and not zipfile.is_zipfile(path):  # torch.save writes a zip archive
        what = "an empty file" if path.stat().st_size == 0 else "not a PyTorch weights file (torch.save writes a zip archive)"
        raise ConfigError(f"{path} is {what}; accepted: HANet weights saved by handoverkit, with their .pt.json")
    try:
        return load_hanet(path).eval()
    except HandoverkitError:
        raise
    except Exception as exc:  # torch.load of a damaged or foreign file raises many kinds
        first = " ".join(str(exc).split())[:200] or type(exc).__name__
        raise ConfigError(f"{path} does not hold HANet weights ({type(exc).__name__}: {first})") from None


def _check_sidecar_types(sidecar: Path) -> None:
    """The sidecar's config fields of the wrong type, named (load_hanet checks the rest)."""
    try:
        cfg = json.loads(sidecar.read_text()).get("config")
    except Exception:  # unreadable or not an object: load_hanet says what is wrong with it
        return
    if not isinstance(cfg, dict):
        return
    problems = {"backbone": not isinstance(cfg.get("backbone", ""), str),
                "rgb_encoder": not isinstance(cfg.get("rgb_encoder", ""), str),
                "depth_only": not isinstance(cfg.get("depth_only", False), bool),
                "thetas_deg": not (isinstance(cfg.get("thetas_deg", []), list) and all(
                    isinstance(t, int | float) and not isinstance(t, bool) and math.isfinite(t)
                    for t in cfg.get("thetas_deg", [])))}
    accepted = {"backbone": "a backbone name", "rgb_encoder": "an encoder name", "depth_only": "true or false",
                "thetas_deg": "a list of finite angles (deg)"}
    for key, bad in problems.items():
        if bad:
            raise ConfigError(f"{sidecar}: config.{key}: expected {accepted[key]}, got {cfg[key]!r}"[:300])


@dataclass(frozen=True, kw_only=True)
class GraspCandidate:
    pixel: tuple[int, int]  # (u, v) in the input image (px; u right, v down)
    theta_deg: float  # jaws' closing direction in the image, counter-clockwise from +u (a map's theta; any
    # angle for a geometric grasp: across the object's narrow side)
    psi_deg: float | None  # approach direction of the view the candidate came from (multi-view); None: single view
    score: float  # graspable probability of that map at that pixel, in [0, 1]
    position_m: tuple[float, float, float]  # grasp point in the camera frame (m), from depth
    quat_wxyz: tuple[float, float, float, float]  # gripper orientation in the camera frame (see module doc)
    source: str = "hanet"  # "hanet": a peak of the (gated) maps; "geometry": the depth-quality fallback


def _as_batch(rgb: NDArray[np.uint8], depth_m: NDArray[np.floating]) -> tuple[NDArray[np.uint8], NDArray[np.float32]]:
    rgb = np.asarray(rgb)
    depth = np.asarray(depth_m, dtype=np.float32)
    if rgb.ndim == 3:
        rgb, depth = rgb[None], depth[None]
    if rgb.ndim != 4 or rgb.shape[-1] != 3 or rgb.dtype != np.uint8:
        raise ConfigError(f"rgb must be H x W x 3 (or N x H x W x 3) uint8, got {rgb.shape} {rgb.dtype}")
    if depth.shape != rgb.shape[:3]:
        raise ConfigError(f"depth must be {' x '.join(map(str, rgb.shape[:3]))} to match rgb, got {depth.shape}")
    depth = np.where(np.isfinite(depth) & (depth > 0), depth, 0.0).astype(np.float32)
    return rgb, depth


def _resize(rgb: torch.Tensor, depth: torch.Tensor, size: tuple[int, int]) -> tuple[torch.Tensor, torch.Tensor]:
    """To the net's (W, H): box-averaged RGB (thin parts keep their colour), nearest depth (a hole
    stays a hole instead of halving its neighbours' depth)."""
    h, w = rgb.shape[1:3]
    x = rgb.permute(0, 3, 1, 2).float()
    if h % size[1] == 0 and w % size[0] == 0:
        x = F.avg_pool2d(x, kernel_size=(h // size[1], w // size[0]))  # an integer factor: several times faster than "area"
    else:
        x = F.interpolate(x, size=(size[1], size[0]), mode="area")
    rgb_small = x.round_().clamp_(0, 255).to(torch.uint8).permute(0, 2, 3, 1)
    return rgb_small, F.interpolate(depth[:, None], size=(size[1], size[0]), mode="nearest")[:, 0]


def graspable_maps(model: HANet, rgb: NDArray[np.uint8], depth_m: NDArray[np.floating]) -> NDArray[np.float32]:
    """Graspable probability per theta: (N x) T x H x W at the frame's size for rgb (N x) H x W x 3
    uint8 and depth (N x) H x W metres (0 or NaN missing)."""
    single = np.asarray(rgb).ndim == 3
    rgb_b, depth_b = _as_batch(rgb, depth_m)
    h, w = rgb_b.shape[1:3]
    size = model.config.spec.input_size_px
    with torch.inference_mode():
        rgb_t, depth_t = torch.from_numpy(rgb_b), torch.from_numpy(depth_b)
        if size is not None and (w, h) != size:
            rgb_t, depth_t = _resize(rgb_t, depth_t, size)
        x_rgb, x_depth = preprocess(rgb_t, depth_t)
        was_training = model.training
        model.eval()
        try:
            probs = model.graspable_probs(x_rgb, x_depth, out_size=(h, w))
        finally:
            model.train(was_training)
    out = probs.numpy().astype(np.float32, copy=False)
    return out[0] if single else out


def _peaks(score: NDArray[np.float32]) -> list[tuple[int, int]]:
    """(v, u) of the 3 x 3 local maxima that rise above a neighbour, best first; the global best
    when the map is flat."""
    from scipy import ndimage

    peak = (score == ndimage.maximum_filter(score, size=3, mode="nearest")) & (
        score > ndimage.minimum_filter(score, size=3, mode="nearest"))
    vs, us = np.nonzero(peak)
    if vs.size == 0:
        v, u = np.unravel_index(int(np.argmax(score)), score.shape)
        return [(int(v), int(u))]
    order = np.argsort(-score[vs, us], kind="stable")
    return [(int(vs[k]), int(us[k])) for k in order]


def _nearest_depth(depth: NDArray[np.float32], u: int, v: int, radius: int) -> float | None:
    h, w = depth.shape
    v0, v1, u0, u1 = max(0, v - radius), min(h, v + radius + 1), max(0, u - radius), min(w, u + radius + 1)
    win = depth[v0:v1, u0:u1]
    vs, us = np.nonzero(win > 0)
    if vs.size == 0:
        return None
    k = int(np.argmin((vs + v0 - v) ** 2 + (us + u0 - u) ** 2))
    return float(win[vs[k], us[k]])


def candidate_pose(u: float, v: float, z_m: float, theta_deg: float,
                   intrinsics: tuple[float, float, float, float]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Camera-frame position (m) and quaternion (w, x, y, z) of a grasp at pixel (u, v), depth z_m."""
    fx, fy, cx, cy = intrinsics
    p = np.array([(u - cx) * z_m / fx, (v - cy) * z_m / fy, z_m])
    z_axis = p / np.linalg.norm(p)
    t = np.radians(theta_deg)
    closing = np.array([np.cos(t), -np.sin(t), 0.0])  # image up is camera -y
    y_axis = closing - z_axis * float(closing @ z_axis)
    y_axis /= np.linalg.norm(y_axis)  # never degenerate: the ray has z > 0, the closing direction z = 0
    x_axis = np.cross(y_axis, z_axis)
    return p, matrix_to_quat(np.column_stack([x_axis, y_axis, z_axis]))


def _check_intrinsics(intrinsics: tuple[float, float, float, float]) -> tuple[float, float, float, float]:
    vals = tuple(float(x) for x in intrinsics)
    if len(vals) != 4 or not all(np.isfinite(vals)) or vals[0] <= 0 or vals[1] <= 0:
        raise ConfigError(f"intrinsics must be four finite numbers fx, fy, cx, cy with fx, fy > 0, got {intrinsics}")
    return vals[0], vals[1], vals[2], vals[3]


def predict_grasps(model: HANet, rgb: NDArray[np.uint8], depth_m: NDArray[np.floating],
                   intrinsics: tuple[float, float, float, float], *, top_k: int = 10, min_separation_px: int = 8,
                   psi_deg: float | None = None, maps: NDArray[np.float32] | None = None,
                   quality: DepthQuality | None = None) -> list[GraspCandidate]:
    """Up to `top_k` candidates, best first: the local maxima of the best theta's map, each at least
    `min_separation_px` from every better one (any theta). A peak without depth takes the nearest
    valid depth within DEPTH_SEARCH_PX; with none it is dropped.
    `maps` (T x H x W from graspable_maps) skips the network when the caller already ran it.
    `quality` gates the maps (module doc); with it, only feasible pixels are candidates and a frame
    without an accepted component gives none."""
    fx, fy, cx, cy = _check_intrinsics(intrinsics)
    if top_k < 1 or min_separation_px < 0:
        raise ConfigError(f"top_k must be >= 1 and min_separation_px >= 0, got {top_k} and {min_separation_px}")
    rgb_b, depth_b = _as_batch(rgb, depth_m)
    if rgb_b.shape[0] != 1:
        raise ConfigError(f"predict_grasps takes one frame, got a batch of {rgb_b.shape[0]}")
    depth = depth_b[0]
    if maps is None:
        maps = graspable_maps(model, rgb_b[0], depth)
    thetas = model.config.thetas_deg
    chosen: list[GraspCandidate] = []
    taken: list[tuple[int, int]] = []
    sep2 = min_separation_px ** 2

    def add(u: int, v: int, theta: float, score: float, source: str) -> None:
        taken.append((u, v))  # a peak without depth still blocks its neighbourhood: it is the same grasp
        z = _nearest_depth(depth, u, v, DEPTH_SEARCH_PX)
        if z is None:
            return
        p, q = candidate_pose(u, v, z, theta, (fx, fy, cx, cy))
        chosen.append(GraspCandidate(pixel=(u, v), theta_deg=theta, psi_deg=psi_deg, score=score,
                                     position_m=(float(p[0]), float(p[1]), float(p[2])),
                                     quat_wxyz=(float(q[0]), float(q[1]), float(q[2]), float(q[3])), source=source))

    if quality is not None:
        gate = _gate_for(quality, thetas, maps.shape)
        ungated_best = maps.max(axis=0)
        maps = maps * gate
        if not gate.any():
            return []
        # The net "prefers" a feasible grasp only if it scores one above its median pixel; otherwise its
        # ranking on the object is noise and the object's geometry decides.
        if float(maps.max()) <= float(np.median(ungated_best)):
            for g in quality.fallback:
                u, v = g.pixel
                if len(chosen) < top_k:
                    add(u, v, float(g.theta_deg), float(ungated_best[v, u]), "geometry")
    best_t = maps.argmax(axis=0)
    best = maps.max(axis=0)
    # Only local maxima (3 x 3) can be chosen: walking every pixel of a 640 x 480 map in Python costs
    # a quarter second, the peaks of an upsampled map are a few dozen.
    for v, u in _peaks(best):
        if len(chosen) >= top_k:
            break
        if quality is not None and best[v, u] <= 0:
            break  # peaks come best first: the rest are off every feasible pixel
        if any((u - a) ** 2 + (v - b) ** 2 < sep2 for a, b in taken):
            continue
        add(u, v, float(thetas[int(best_t[v, u])]), float(best[v, u]), "hanet")
    return chosen


def _gate_for(quality: DepthQuality, thetas: tuple[float, ...], shape: tuple[int, ...]) -> NDArray[np.float32]:
    if tuple(quality.thetas_deg) != tuple(float(t) for t in thetas) or quality.gate.shape != tuple(shape):
        raise ConfigError(f"depth quality was computed for thetas {quality.thetas_deg} and maps "
                          f"{quality.gate.shape}; the model has thetas {tuple(thetas)} and maps {tuple(shape)}")
    return quality.gate


@dataclass(frozen=True, kw_only=True)
class FramePrediction:
    maps: NDArray[np.float32]  # T x H x W graspable probability, as the net gave it
    quality: DepthQuality | None  # the gate that ranked the candidates; None: the maps alone
    candidates: list[GraspCandidate]


def predict_frame(model: HANet, rgb: NDArray[np.uint8], depth_m: NDArray[np.floating],
                  intrinsics: tuple[float, float, float, float], *, depth_quality: str = "off", top_k: int = 10,
                  min_separation_px: int = 8) -> FramePrediction:
    """The maps, the depth quality chosen by mode (`grasping.depth_quality.quality_for_mode`: off,
    auto, tabletop) and the candidates of one frame."""
    from handoverkit.grasping.depth_quality import quality_for_mode

    intrinsics = _check_intrinsics(intrinsics)
    rgb_b, depth_b = _as_batch(rgb, depth_m)
    maps = graspable_maps(model, rgb_b[0], depth_b[0])
    quality = quality_for_mode(depth_quality, depth_b[0], intrinsics, model.config.thetas_deg)
    cands = predict_grasps(model, rgb_b[0], depth_b[0], intrinsics, top_k=top_k, min_separation_px=min_separation_px,
                           maps=maps, quality=quality)
    return FramePrediction(maps=maps, quality=quality, candidates=cands)
