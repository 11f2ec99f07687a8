"""`handoverkit evaluate grasp DIR [--weights W ...] [--depth-quality MODE] [--out DIR]`: where HANet's
best grasp lands on a folder of real RGB-D frames, and a picture per frame.

DIR holds, per frame, a colour image (PNG/JPG, name with color, colour or rgb), a depth image
(name with depth: a float .npy in metres, H x W or H x W x 1, or an integer PNG times --depth-scale
metres) and optionally a mask (name with mask; non-zero = the object), plus one intrinsics JSON
(`*.intr` or `*.json`: fx, fy, cx, cy or the `_fx`, `_fy`, `_cx`, `_cy` of the GQ-CNN/autolab
`.intr` files, or K as a 3 x 3 matrix), or --intrinsics fx,fy,cx,cy. Files pair by what is left of
their name without the role word: color_3.png, depth_3.npy and segmask_3.png are frame "3".

For every frame and model it prints where the best candidate lies: on the object (the mask), on the
border or the robot (a pixel of the border region or of a raised component touching it), on the
table (the support plane), elsewhere, or no candidate; then each model's totals. A frame with a
missing or unreadable file is reported and skipped.
"""
from __future__ import annotations

import argparse
import json
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from handoverkit.cli.messages import fail
from handoverkit.core.errors import ConfigError, HandoverkitError

__all__ = ["PLACES", "add_parser", "classify", "find_frames", "intrinsics_for_size", "read_intrinsics_json", "run"]

PLACES = ("object", "border/robot", "table", "other", "none")
_ROLE = re.compile(r"segmask|mask|colou?r|rgb|depth", re.IGNORECASE)
_IMAGE = {".png", ".jpg", ".jpeg"}
_SHIPPED = ("fed-hanet", "fed-hanet-depth", "central-hanet")


@dataclass(frozen=True, kw_only=True)
class FrameFiles:
    key: str
    colour: Path | None
    depth: Path | None
    mask: Path | None


def _role(path: Path) -> str | None:
    name = path.stem.lower()
    ext = path.suffix.lower()
    if "mask" in name and ext in _IMAGE | {".npy"}:
        return "mask"
    if "depth" in name and ext in {".png", ".npy", ".tif", ".tiff"}:
        return "depth"
    if re.search(r"colou?r|rgb", name) and ext in _IMAGE:
        return "colour"
    return None


def _key(path: Path) -> str:
    return _ROLE.sub("", path.stem).strip("_-. ") or "-"


def find_frames(folder: Path) -> list[FrameFiles]:
    """Frames of a folder, paired by name without the role word, sorted naturally (2 before 10)."""
    groups: dict[str, dict[str, Path]] = {}
    for path in sorted(folder.iterdir()):
        role = _role(path) if path.is_file() else None
        if role is None:
            continue
        slot = groups.setdefault(_key(path), {})
        if role in slot:  # two files of one role for one frame: keep the first, the second is reported
            slot.setdefault("dup_" + role, path)
            continue
        slot[role] = path

    def natural(key: str) -> list[Any]:
        return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", key)]

    return [FrameFiles(key=k, colour=g.get("colour"), depth=g.get("depth"), mask=g.get("mask"))
            for k, g in sorted(groups.items(), key=lambda kv: natural(kv[0]))]


def read_intrinsics_json(path: Path) -> tuple[tuple[float, float, float, float], tuple[int, int] | None]:
    """(fx, fy, cx, cy) and the (width, height) it is for, when stated, from one JSON file."""
    try:
        doc = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise ConfigError(f"intrinsics {path}: not readable JSON ({type(exc).__name__})") from None
    if isinstance(doc, dict) and isinstance(doc.get("intrinsics"), dict):
        doc = doc["intrinsics"]
    if not isinstance(doc, dict):
        raise ConfigError(f"intrinsics {path}: expected a JSON object with fx, fy, cx, cy (or _fx, _fy, _cx, _cy, or K)")
    vals: list[Any] | None = None
    for prefix in ("", "_"):
        if all(prefix + k in doc for k in ("fx", "fy", "cx", "cy")):
            vals = [doc[prefix + k] for k in ("fx", "fy", "cx", "cy")]
            break
    if vals is None and "K" in doc:
        k = np.asarray(doc["K"], dtype=object).reshape(-1) if isinstance(doc["K"], list) else np.array([])
        if k.size == 9:
            vals = [k[0], k[4], k[2], k[5]]
    if vals is None:
        raise ConfigError(f"intrinsics {path}: no fx, fy, cx, cy (accepted keys: fx/fy/cx/cy, _fx/_fy/_cx/_cy, "
                          "or K as a 3 x 3 matrix)")
    try:
        fx, fy, cx, cy = (float(v) for v in vals)
    except (TypeError, ValueError):
        raise ConfigError(f"intrinsics {path}: fx, fy, cx, cy must be numbers, got {vals}") from None
    if not (np.isfinite([fx, fy, cx, cy]).all() and fx > 0 and fy > 0):
        raise ConfigError(f"intrinsics {path}: fx, fy must be > 0 and all finite, got {fx}, {fy}, {cx}, {cy}")
    size = None
    for prefix in ("", "_"):
        w, h = doc.get(prefix + "width"), doc.get(prefix + "height")
        if isinstance(w, int | float) and isinstance(h, int | float) and w > 0 and h > 0:
            size = (int(w), int(h))
            break
    return (fx, fy, cx, cy), size


def _find_intrinsics(folder: Path) -> tuple[tuple[float, float, float, float], tuple[int, int] | None]:
    """The one `*.intr` / `*.json` of the folder that holds intrinsics (others, e.g. results, are ignored)."""
    files = sorted(p for p in folder.iterdir() if p.is_file() and p.suffix.lower() in {".intr", ".json"})
    if not files:
        raise ConfigError(f"{folder}: no intrinsics file (*.intr or *.json with fx, fy, cx, cy); or give "
                          "--intrinsics fx,fy,cx,cy")
    if len(files) == 1:
        return read_intrinsics_json(files[0])
    found = []
    for path in files:
        try:
            found.append((path, read_intrinsics_json(path)))
        except ConfigError:
            continue
    if len(found) != 1:
        names = ", ".join(p.name for p, _ in found[:4]) if found else ", ".join(p.name for p in files[:4])
        raise ConfigError(f"{folder}: {'several' if found else 'no'} intrinsics among the JSON files ({names}); "
                          "give --intrinsics fx,fy,cx,cy or keep one")
    return found[0][1]


def intrinsics_for_size(intrinsics: tuple[float, float, float, float], size: tuple[int, int] | None,
              image: tuple[int, int]) -> tuple[float, float, float, float]:
    """The intrinsics for an image of (W, H): as given, or scaled when the JSON names another size of
    the same aspect (pixel centres at integers); ConfigError otherwise."""
    if size is None or size == image:
        return intrinsics
    sx, sy = image[0] / size[0], image[1] / size[1]
    if abs(sx - sy) > 0.01 * sx:
        raise ConfigError(f"the intrinsics are for {size[0]}x{size[1]} but the colour image is {image[0]}x{image[1]}")
    fx, fy, cx, cy = intrinsics
    return fx * sx, fy * sy, (cx + 0.5) * sx - 0.5, (cy + 0.5) * sy - 0.5


def _read_mask(path: Path, shape: tuple[int, int]) -> np.ndarray:
    if path.suffix.lower() == ".npy":
        try:
            mask = np.load(path, allow_pickle=False)
        except (OSError, ValueError) as exc:
            raise ConfigError(f"mask {path} is not a readable .npy ({type(exc).__name__})") from None
    else:
        from handoverkit.cli.grasp_cmd import _imread

        mask = _imread(path, "mask")
    mask = np.asarray(mask)
    if mask.ndim == 3:
        mask = mask.max(axis=2)
    if path.suffix.lower() in {".jpg", ".jpeg"}:
        return _checked_shape(mask, path, shape) > 127  # JPEG rings around the edges: not "non-zero"
    return _checked_shape(mask, path, shape) > 0


def _checked_shape(mask: np.ndarray, path: Path, shape: tuple[int, int]) -> np.ndarray:
    if mask.shape != shape:
        raise ConfigError(f"mask {path.name} is {mask.shape[1]}x{mask.shape[0]} but the colour image is "
                          f"{shape[1]}x{shape[0]}")
    return mask


def classify(pixel: tuple[int, int] | None, mask: np.ndarray | None, quality: Any) -> str:
    """Where a pixel lies (one of PLACES): on the mask, on the border or a component touching it, on
    the support plane, or elsewhere. Without a mask "object" is never said."""
    if pixel is None:
        return "none"
    u, v = pixel
    if mask is not None and mask[v, u]:
        return "object"
    lab = int(quality.labels[v, u])
    border_labels = {c.label for c in quality.components if c.reason == "border"}
    if quality.border[v, u] or lab in border_labels:
        return "border/robot"
    if quality.on_plane[v, u]:
        return "table"
    return "other"


def _picture(rgb: np.ndarray, panels: list[tuple[str, np.ndarray, Any, Any]], mask: np.ndarray | None,
             quality: Any, intrinsics: tuple[float, float, float, float]) -> np.ndarray:
    """One panel per model: colour under its ranked map (scaled to its best), components outlined
    (green accepted, red rejected), the mask in white, the best grasp as a yellow jaw line as long
    as the open gripper (80 mm at the grasp's depth)."""
    import cv2

    from handoverkit.grasping.depth_quality import GripperGeometry

    out = []
    labels = quality.labels
    edges = labels != np.roll(labels, 1, axis=0)
    edges |= labels != np.roll(labels, 1, axis=1)
    accepted = np.isin(labels, [c.label for c in quality.components if c.accepted])
    for title, score, cand, place in panels:
        top = max(float(score.max()), 1e-9)
        heat = cv2.applyColorMap((255 * np.clip(score / top, 0, 1)).astype(np.uint8), cv2.COLORMAP_JET)[:, :, ::-1]
        img = np.ascontiguousarray((0.6 * rgb + 0.4 * heat).astype(np.uint8))
        img[edges & (labels > 0) & accepted] = (0, 255, 0)
        img[edges & (labels > 0) & ~accepted] = (255, 0, 0)
        if mask is not None:
            m = mask.astype(np.uint8)
            img[(m != np.roll(m, 1, axis=0)) | (m != np.roll(m, 1, axis=1))] = (255, 255, 255)
        if cand is not None:
            u, v = cand.pixel
            z = cand.position_m[2]
            half = 0.5 * GripperGeometry().opening_m * intrinsics[0] / max(z, 1e-3)
            t = np.radians(cand.theta_deg)
            du, dv = int(round(half * np.cos(t))), int(round(-half * np.sin(t)))
            cv2.line(img, (u - du, v - dv), (u + du, v + dv), (255, 255, 0), 2)
            cv2.circle(img, (u, v), 4, (255, 255, 0), 2)
        label = f"{title}: {place}" + (f" ({cand.source})" if cand is not None else "")
        cv2.putText(img, label, (6, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (0, 0, 0), 3, cv2.LINE_AA)
        cv2.putText(img, label, (6, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (255, 255, 255), 1, cv2.LINE_AA)
        out.append(img)
    return np.concatenate(out, axis=1)


def run(args: argparse.Namespace) -> int:
    import torch

    from handoverkit.cli.grasp_cmd import _match_size, parse_intrinsics, read_depth, read_rgb
    from handoverkit.grasping.depth_quality import depth_quality
    from handoverkit.learning.hanet.predict import load_model, predict_frame

    folder = Path(args.dir)
    if not folder.is_dir():
        raise ConfigError(f"{folder} is not a folder" + (" (it is a file)" if folder.exists() else " (it does not exist)"))
    frames = find_frames(folder)
    if not frames:
        raise ConfigError(f"{folder}: no frames (expected colour *color*/*rgb* .png/.jpg with *depth* .npy/.png beside)")
    if args.intrinsics:
        intrinsics, size = parse_intrinsics(args.intrinsics), None
    else:
        intrinsics, size = _find_intrinsics(folder)
    out = Path(args.out) if args.out else None
    if out is not None:
        if out.exists() and not out.is_dir():
            raise ConfigError(f"--out {out} is a file; give a folder")
        out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(max(1, min(2, torch.get_num_threads())))
    weights = args.weights or list(_SHIPPED)
    models = {w: load_model(w) for w in weights}
    tally = {w: dict.fromkeys(PLACES, 0) for w in weights}
    rows: list[dict[str, Any]] = []
    done = 0
    for fr in frames:
        missing = [r for r, p in (("colour", fr.colour), ("depth", fr.depth)) if p is None]
        if missing:
            print(f"frame {fr.key}: skipped, no {' or '.join(missing)} file")
            continue
        assert fr.colour is not None and fr.depth is not None
        try:
            rgb = read_rgb(fr.colour)
            depth = _match_size(read_depth(fr.depth, args.depth_scale), rgb.shape)
            k_frame = intrinsics_for_size(intrinsics, size, (rgb.shape[1], rgb.shape[0]))
            mask = _read_mask(fr.mask, (rgb.shape[0], rgb.shape[1])) if fr.mask is not None else None
        except HandoverkitError as exc:
            print(f"frame {fr.key}: skipped, {' '.join(str(exc).split())}")
            continue
        # The judge of where a grasp lies uses the depth geometry whatever mode ranked the grasps.
        judge = depth_quality(depth, k_frame, next(iter(models.values())).config.thetas_deg)
        sep = max(8, rgb.shape[1] // 20)
        panels = []
        row: dict[str, Any] = {"frame": fr.key, "colour": fr.colour.name, "mask": fr.mask.name if fr.mask else None}
        parts = []
        for w, model in models.items():
            pred = predict_frame(model, rgb, depth, k_frame, depth_quality=args.depth_quality, top_k=1,
                                 min_separation_px=sep)
            best = pred.candidates[0] if pred.candidates else None
            place = classify(best.pixel if best else None, mask, judge)
            tally[w][place] += 1
            score = pred.maps.max(axis=0) if pred.quality is None else (pred.maps * pred.quality.gate).max(axis=0)
            panels.append((w, score, best, place))
            row[w] = {"place": place, "pixel": list(best.pixel) if best else None,
                      "theta_deg": best.theta_deg if best else None, "score": best.score if best else None,
                      "source": best.source if best else None, "gated": pred.quality is not None}
            parts.append(f"{w} {place}" + (f" at {best.pixel} ({best.source})" if best else ""))
        n_obj = sum(c.accepted for c in judge.components)
        print(f"frame {fr.key}: " + "; ".join(parts) + f" [{n_obj} object(s) found in depth"
              + ("" if mask is not None else ", no mask") + "]")
        rows.append(row)
        done += 1
        if out is not None:
            import imageio.v3 as iio

            iio.imwrite(out / f"grasp_{fr.key}.png", _picture(rgb, panels, mask, judge, k_frame))
    if done == 0:
        raise ConfigError(f"{folder}: no frame could be evaluated (see the lines above)")
    for w in weights:
        t = tally[w]
        print(f"{w} ({args.depth_quality}): best on object {t['object']}/{done} ({100 * t['object'] / done:.0f} %), "
              f"border/robot {t['border/robot']}, table {t['table']}, other {t['other']}, none {t['none']}")
    if out is not None:
        (out / "grasp_eval.json").write_text(json.dumps({"folder": str(folder), "depth_quality": args.depth_quality,
                                                         "intrinsics": list(intrinsics), "totals": tally,
                                                         "frames": rows}, indent=2) + "\n")
        print(f"pictures and grasp_eval.json -> {out}")
    return 0


def _cmd(args: argparse.Namespace) -> int:
    try:
        return run(args)
    except HandoverkitError as exc:
        return fail(str(exc))
    except OSError as exc:  # an unwritable --out, a folder removed while reading
        return fail(f"{type(exc).__name__}: {exc.strerror or exc} ({exc.filename})")


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("grasp", help="HANet's best grasp on a folder of real RGB-D frames (with masks)",
                              description=__doc__.split("\n\n")[1])
    p.add_argument("dir", metavar="DIR", help="folder of color/rgb, depth, optional mask files and an intrinsics JSON")
    p.add_argument("--weights", nargs="+", metavar="W",
                   help=f"shipped names or .pt files (default: all shipped: {', '.join(_SHIPPED)})")
    p.add_argument("--depth-quality", choices=("auto", "tabletop", "off"), default="auto",
                   help="as in `grasp predict`: auto (default), tabletop, off (the maps alone)")
    p.add_argument("--intrinsics", help="fx,fy,cx,cy instead of the folder's JSON")
    p.add_argument("--depth-scale", type=float, default=0.001, help="metres per depth PNG unit (default 0.001)")
    p.add_argument("--out", help="folder for a picture per frame and grasp_eval.json")
    p.set_defaults(func=_cmd)
