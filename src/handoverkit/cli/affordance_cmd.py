"""`handoverkit affordance segment RGB --out OUT.npy`: pixel-wise UMD affordances of one image.

RGB: a PNG or JPG of any size (grayscale and RGBA are converted to RGB; 8-bit only). DEPTH, read
only by weights trained with depth: a 16-bit PNG in units of --depth-scale metres (default 0.001,
millimetres) or a float .npy in metres, H x W or H x W x 1; zeros and NaN are missing readings.
Writes OUT.npy, an H x W uint8 array of affordance ids (0 background, 1 grasp, 2 cut, 3 scoop,
4 contain, 5 pound, 6 support, 7 wrap-grasp), and with --overlay a PNG of the labels over the
image with a legend. Files are written atomically (a temporary file renamed over the target), and
a replaced file is said so. Bad input is one line on stderr, `error: ...`, exit 2.
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.affordance import UMD_AFFORDANCES
from handoverkit.core.errors import ConfigError, HandoverkitError
from handoverkit.sensors.image_files import read_depth, read_rgb

# RGB colours of the ids, background unused (the image shows through).
PALETTE = np.array([(0, 0, 0), (230, 25, 75), (255, 225, 25), (60, 180, 75), (0, 130, 200), (245, 130, 48),
                    (145, 30, 180), (70, 240, 240)], np.uint8)


def draw_affordance_overlay(rgb: NDArray[np.uint8], labels: NDArray[np.uint8]) -> NDArray[np.uint8]:
    """The labels tinted over the image, with a legend strip (colour, name, share of the image) below."""
    import cv2

    img = rgb.astype(np.float32)
    fg = labels > 0
    img[fg] = 0.45 * img[fg] + 0.55 * PALETTE[labels[fg]]
    h, w = labels.shape
    row = 18
    legend = np.full((row * 4 + 6, max(w, 360), 3), 255, np.uint8)
    for k, name in enumerate(UMD_AFFORDANCES[1:], start=1):
        x, y = 6 + ((k - 1) // 4) * 180, 4 + ((k - 1) % 4) * row
        cv2.rectangle(legend, (x, y), (x + 12, y + 12), tuple(int(c) for c in PALETTE[k]), -1)
        cv2.putText(legend, f"{k} {name} {100 * (labels == k).mean():.1f}%", (x + 18, y + 11),
                    cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1, cv2.LINE_AA)
    top = np.full((h, legend.shape[1], 3), 255, np.uint8)
    top[:, :w] = img.clip(0, 255).astype(np.uint8)
    return np.concatenate([top, legend], axis=0)


def _atomic_write(path: Path, write) -> str:
    """Write through a temporary file in the target's folder, then rename; returns a note."""
    if not path.parent.is_dir():
        raise ConfigError(f"the folder of {path} does not exist")
    existed = path.exists()
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp{path.suffix}")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return f"{path} (replaced)" if existed else str(path)


def add_geometry_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--no-geometry", action="store_true",
                   help="keep the network's part names (default: a scoop, pound or support part is renamed by its "
                        "shape in the depth image when that is decisive)")
    p.add_argument("--focal-px", type=float, default=None,
                   help="the depth camera's focal length in pixels, for the parts' shapes (default 525, Kinect-class)")


def geometry_option(args: argparse.Namespace):
    """The `PartGeometryConfig` the options ask for (None with --no-geometry)."""
    from handoverkit.perception.affordance_geometry import PartGeometryConfig

    if args.no_geometry:
        return None
    return PartGeometryConfig() if args.focal_px is None else PartGeometryConfig(focal_px=args.focal_px)


def cmd_affordance_segment(args: argparse.Namespace) -> int:
    try:
        return _segment(args)
    except HandoverkitError as exc:
        print(f"error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2


def _segment(args: argparse.Namespace) -> int:
    import cv2

    from handoverkit.perception.affordance_segmenter import AffordanceSegmenter

    out = Path(args.out)
    if out.suffix.lower() != ".npy":
        raise ConfigError(f"--out must name a .npy file, got {out}")
    overlay = Path(args.overlay) if args.overlay else None
    if overlay is not None and overlay.suffix.lower() != ".png":
        raise ConfigError(f"--overlay must name a .png file, got {overlay}")
    if not (args.depth_scale > 0 and np.isfinite(args.depth_scale)):
        raise ConfigError(f"--depth-scale must be a positive number of metres per unit, got {args.depth_scale}")
    rgb = read_rgb(args.rgb)
    depth = None
    if args.depth:
        depth = read_depth(args.depth, args.depth_scale)
        if depth.shape != rgb.shape[:2]:
            raise ConfigError(f"depth {args.depth} is {depth.shape[1]} x {depth.shape[0]} but the image is "
                              f"{rgb.shape[1]} x {rgb.shape[0]}; they must match")
    seg = AffordanceSegmenter(args.weights, mirror=not args.no_mirror, geometry=geometry_option(args))
    labels = seg.segment(rgb, depth)
    notes = [_atomic_write(out, lambda p: np.save(p, labels))]
    if overlay is not None:
        img = draw_affordance_overlay(rgb, labels)

        def write_png(p: Path) -> None:
            if not cv2.imwrite(str(p), img[..., ::-1]):
                raise ConfigError(f"cannot write {overlay}")

        notes.append(_atomic_write(overlay, write_png))
    found = ", ".join(f"{UMD_AFFORDANCES[k]} {100 * (labels == k).mean():.1f}%" for k in range(1, len(UMD_AFFORDANCES))
                      if (labels == k).any()) or "no affordance found"
    print(f"{labels.shape[1]} x {labels.shape[0]}: {found}; wrote {', '.join(notes)}")
    return 0


def add_affordance_parser(subparsers: argparse._SubParsersAction) -> None:
    """Add `affordance segment` to a command line's subcommands."""
    aff = subparsers.add_parser("affordance", help="pixel-wise object affordances (UMD ids) of an image")
    sub = aff.add_subparsers(dest="affordance_cmd", required=True)
    p = sub.add_parser("segment", help="write an H x W uint8 .npy of affordance ids, optionally an overlay PNG")
    p.add_argument("rgb", metavar="RGB", help="colour image (PNG or JPG, any size; grayscale and RGBA converted)")
    p.add_argument("--depth", metavar="DEPTH", help="16-bit PNG (times --depth-scale) or float .npy in metres")
    p.add_argument("--depth-scale", type=float, default=0.001, metavar="S",
                   help="metres per unit of a depth PNG (default 0.001)")
    p.add_argument("--out", required=True, metavar="OUT.npy", help="the label array to write")
    p.add_argument("--overlay", metavar="OUT.png", help="also write the labels over the image, with a legend")
    p.add_argument("--weights", metavar="W", help="affordance weights .pt (default: the shipped ones)")
    p.add_argument("--no-mirror", action="store_true",
                   help="segment the image only (default: also its mirror image, the probabilities averaged)")
    add_geometry_options(p)
    p.set_defaults(func=cmd_affordance_segment)


__all__ = ["PALETTE", "add_affordance_parser", "add_geometry_options", "cmd_affordance_segment", "draw_affordance_overlay",
           "geometry_option", "read_depth", "read_rgb"]
