"""`handoverkit grasp predict MODEL --rgb RGB --depth DEPTH --intrinsics fx,fy,cx,cy`: HANet's best
parallel-jaw grasps on one RGB-D image (seed 001), as JSON and an overlay of the four theta maps.

MODEL is a .pt (with its .pt.json) or a shipped name: fed-hanet, fed-hanet-depth, central-hanet.
RGB is any image (grayscale and RGBA converted); DEPTH a 16-bit PNG in units of --depth-scale
metres (default 0.001: millimetres) or a float .npy in metres (H x W or H x W x 1); zeros and NaN
are missing. The intrinsics are the RGB image's (depth registered to it). A depth image of another
size is resized (nearest) when only the scale differs (same aspect ratio within 1 %); otherwise it
is an error. --depth-quality: auto (default) fits the table plane and, when one is found with an
object on it, keeps only grasps on objects standing out of it, away from the image border (the
robot's own parts), narrow enough for the 80 mm opening; tabletop always does; off ranks HANet's
maps alone. Bad input ends as one line, exit 2.
"""
from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from handoverkit.core.errors import ConfigError

__all__ = ["add_grasp_parser", "cmd_predict", "parse_intrinsics", "read_depth", "read_rgb"]


def parse_intrinsics(text: str) -> tuple[float, float, float, float]:
    try:
        vals = tuple(float(v) for v in text.split(","))
    except ValueError:
        vals = ()
    if len(vals) != 4 or not all(np.isfinite(vals)) or vals[0] <= 0 or vals[1] <= 0:
        raise ConfigError(f"--intrinsics {text!r}: expected fx,fy,cx,cy (pixels, finite, fx and fy > 0), "
                          "e.g. 615.0,615.0,320.0,240.0")
    return vals[0], vals[1], vals[2], vals[3]


def _imread(path: Path, what: str) -> np.ndarray:
    import imageio.v3 as iio

    if not path.is_file():
        raise ConfigError(f"{what} {path} does not exist" + (" as a file (it is a folder)" if path.is_dir() else ""))
    if path.stat().st_size == 0:
        raise ConfigError(f"{what} {path} is an empty file")
    try:
        return np.asarray(iio.imread(path))
    except Exception as exc:  # imageio raises many types for a file it cannot decode
        raise ConfigError(f"{what} {path} is not a readable image: corrupt, truncated or not PNG, JPEG, TIFF or another "
                          f"format imageio decodes ({type(exc).__name__})") from None


def read_rgb(path: str | Path, what: str = "--rgb") -> np.ndarray:
    """H x W x 3 uint8 from a gray, RGB or RGBA image of 8 or 16 bits; errors name it as `what`."""
    img = _imread(Path(path), what)
    if img.dtype == np.uint16:
        img = (img >> 8).astype(np.uint8)
    if img.dtype != np.uint8:
        raise ConfigError(f"{what} {path}: pixel type {img.dtype}, accepted 8- or 16-bit images")
    if img.ndim == 2:
        img = np.repeat(img[:, :, None], 3, axis=2)
    elif img.ndim == 3 and img.shape[2] in (1, 2, 4):
        img = np.repeat(img[:, :, :1], 3, axis=2) if img.shape[2] < 3 else img[:, :, :3]
    if img.ndim != 3 or img.shape[2] != 3 or min(img.shape[:2]) < 8:
        raise ConfigError(f"{what} {path}: shape {img.shape}, expected H x W (x 1, 3 or 4) with H, W >= 8")
    return np.ascontiguousarray(img)


def read_depth(path: str | Path, depth_scale_m: float) -> np.ndarray:
    """H x W float32 metres (0 missing) from a float .npy in metres or an integer PNG times the scale."""
    path = Path(path)
    if not (depth_scale_m > 0 and np.isfinite(depth_scale_m)):
        raise ConfigError(f"--depth-scale must be a positive number of metres per unit, got {depth_scale_m}")
    if path.suffix.lower() == ".npy":
        if not path.is_file():
            raise ConfigError(f"--depth {path} does not exist")
        try:
            depth = np.load(path, allow_pickle=False)
        except (OSError, ValueError) as exc:
            raise ConfigError(f"--depth {path} is not a readable .npy array ({exc})") from None
        if depth.dtype.kind != "f":
            raise ConfigError(f"--depth {path}: dtype {depth.dtype}; a .npy depth must be float metres")
    else:
        depth = _imread(path, "--depth")
        if depth.dtype.kind not in "ui":
            raise ConfigError(f"--depth {path}: pixel type {depth.dtype}, expected a 16-bit PNG (or a float .npy)")
        depth = depth.astype(np.float64) * depth_scale_m
    if depth.ndim == 3 and depth.shape[2] == 1:
        depth = depth[:, :, 0]
    if depth.ndim != 2 or min(depth.shape) < 2:
        raise ConfigError(f"--depth {path}: shape {depth.shape}, expected H x W or H x W x 1 with H, W >= 2")
    depth = np.where(np.isfinite(depth) & (depth > 0), depth, 0.0)
    return depth.astype(np.float32)


def _match_size(depth: np.ndarray, rgb_shape: tuple[int, ...]) -> np.ndarray:
    (hd, wd), (h, w) = depth.shape, rgb_shape[:2]
    if (hd, wd) == (h, w):
        return depth
    if abs(wd / hd - w / h) > 0.01 * (w / h):
        raise ConfigError(f"--depth is {wd}x{hd} but --rgb is {w}x{h}; they must match or differ by one scale factor")
    rows = np.minimum((np.arange(h) + 0.5) * hd / h, hd - 1).astype(int)
    cols = np.minimum((np.arange(w) + 0.5) * wd / w, wd - 1).astype(int)
    return depth[rows][:, cols]


def _atomic_write(path: Path, write: Any) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp{path.suffix}")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def overlay(rgb: np.ndarray, maps: np.ndarray, thetas: tuple[float, ...], candidates: list) -> np.ndarray:
    """2 x 2 panels: the RGB under each theta's graspable map (colour scaled to the frame's best score:
    red = the best), candidates drawn as jaw lines across theta; the best one thick and yellow on every panel."""
    import cv2

    h, w = rgb.shape[:2]
    panels = []
    top = max(float(maps.max()), 1e-6)  # an untrained or unsure net scores low everywhere; show where, not how much
    for k, theta in enumerate(thetas):
        heat = cv2.applyColorMap((255 * np.clip(maps[k] / top, 0, 1)).astype(np.uint8), cv2.COLORMAP_JET)[:, :, ::-1]
        panel = np.ascontiguousarray((0.55 * rgb + 0.45 * heat).astype(np.uint8))
        half = max(4, min(h, w) // 20)
        for i, c in enumerate(candidates):
            if c.theta_deg != theta and i > 0:
                continue
            t = np.radians(c.theta_deg)
            du, dv = int(round(half * np.cos(t))), int(round(-half * np.sin(t)))
            u, v = c.pixel
            colour, width = ((255, 255, 0), 2) if i == 0 else ((255, 255, 255), 1)
            cv2.line(panel, (u - du, v - dv), (u + du, v + dv), colour, width)
            cv2.circle(panel, (u, v), max(2, half // 4), colour, width)
        scale = max(0.35, min(h, w) / 480)
        cv2.putText(panel, f"theta {theta:+.0f} deg", (4, int(18 * scale) + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.6 * scale,
                    (255, 255, 255), 1, cv2.LINE_AA)
        panels.append(panel)
    return np.concatenate([np.concatenate(panels[:2], axis=1), np.concatenate(panels[2:], axis=1)], axis=0)


def cmd_predict(args: argparse.Namespace) -> int:
    from dataclasses import asdict

    from handoverkit.learning.hanet.predict import load_model, predict_frame

    intrinsics = parse_intrinsics(args.intrinsics)
    if args.top_k < 1 or (args.min_separation_px is not None and args.min_separation_px < 0):
        raise ConfigError(f"--top-k must be >= 1 and --min-separation-px >= 0, got {args.top_k} and "
                          f"{args.min_separation_px}")
    rgb = read_rgb(args.rgb)
    depth = _match_size(read_depth(args.depth, args.depth_scale), rgb.shape)
    import torch

    torch.set_num_threads(1)
    model = load_model(args.model)
    sep = args.min_separation_px if args.min_separation_px is not None else max(8, rgb.shape[1] // 20)
    pred = predict_frame(model, rgb, depth, intrinsics, depth_quality=args.depth_quality, top_k=args.top_k,
                         min_separation_px=sep)
    cands, quality = pred.candidates, pred.quality
    maps = pred.maps if quality is None else pred.maps * quality.gate  # what was ranked
    dq = {"mode": args.depth_quality, "used": quality is not None, **(quality.summary() if quality else {})}
    doc = {"model": str(args.model), "image_size": [int(rgb.shape[1]), int(rgb.shape[0])],
           "intrinsics": list(intrinsics), "min_separation_px": sep, "depth_quality": dq,
           "candidates": [{**asdict(c), "pixel": list(c.pixel), "position_m": list(c.position_m),
                           "quat_wxyz": list(c.quat_wxyz)} for c in cands]}
    text = json.dumps(doc, indent=2)
    if args.out:
        _atomic_write(Path(args.out), lambda p: p.write_text(text + "\n"))
    else:
        print(text)
    if args.overlay:
        import imageio.v3 as iio

        img = overlay(rgb, maps, model.config.thetas_deg, cands)
        _atomic_write(Path(args.overlay), lambda p: iio.imwrite(p, img, extension=".png"))
    if args.out:
        best = cands[0] if cands else None
        print(f"{len(cands)} candidates -> {args.out}" + (f"; best {best.pixel} theta {best.theta_deg:+.0f} deg "
                                                          f"score {best.score:.3f} ({best.source})" if best else "")
              + ("" if quality is None else f"; depth quality: {len(quality.accepted)} object(s) on the table"))
    return 0


def add_grasp_parser(sub: argparse._SubParsersAction) -> None:
    grasp = sub.add_parser("grasp", help="parallel-jaw grasp prediction with HANet (seed 001)")
    gsub = grasp.add_subparsers(dest="grasp_cmd", required=True)
    p = gsub.add_parser("predict", help="best grasps of one RGB-D image as JSON (and an overlay PNG)",
                        description=__doc__.split("\n\n")[1])
    p.add_argument("model", metavar="MODEL", help="a .pt (with .pt.json) or fed-hanet, fed-hanet-depth, central-hanet")
    p.add_argument("--rgb", required=True, help="colour image (any size; gray and RGBA converted)")
    p.add_argument("--depth", required=True, help="16-bit PNG (times --depth-scale) or float .npy in metres")
    p.add_argument("--intrinsics", required=True, help="fx,fy,cx,cy of the RGB image (pixels)")
    p.add_argument("--depth-scale", type=float, default=0.001, help="metres per PNG unit (default 0.001)")
    p.add_argument("--top-k", type=int, default=10, help="candidates to keep (default 10)")
    p.add_argument("--min-separation-px", type=int, default=None,
                   help="least distance between candidates (default max(8, image width / 20): 32 px at 640)")
    p.add_argument("--depth-quality", choices=("auto", "tabletop", "off"), default="auto",
                   help="gate grasps by the table plane: auto (when a table with an object is found; default), "
                        "tabletop (always), off (HANet's maps alone)")
    p.add_argument("--out", help="JSON file (default: print it)")
    p.add_argument("--overlay", help="PNG of the four theta maps with the candidates")
    p.set_defaults(func=cmd_predict)
