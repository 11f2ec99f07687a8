"""Score an affordance segmenter on a folder of a user's own labelled images (UMD's layout).

A sample is an `<id>_rgb.jpg|png` with, beside it, its labels: `<id>_label_rank.npy` (UMD-i's
H x W x 7 ranks, channel k for affordance k + 1, the pixel's label the channel holding 1) or
`<id>_label.png|npy` (H x W affordance ids 0-7); `<id>_depth.png` (16-bit millimetres) is read
when the segmenter uses depth (depth-input weights, or the parts' shapes). Folders are searched recursively; a sample whose labels are missing,
unreadable or of another size is reported and skipped, never scored as empty.

Figures, per affordance present in the ground truth: F1 pooled over all pixels of all images
(2 TP / (2 TP + FP + FN)) and the weighted F-measure F^w (`learning.fwb`, averaged over the
images holding the affordance: UMD's and AffNet-DR's score); their means over the affordances.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.affordance import UMD_AFFORDANCES
from handoverkit.core.errors import ConfigError
from handoverkit.learning.fwb import FwbAccumulator

_N = len(UMD_AFFORDANCES)


@dataclass(frozen=True, kw_only=True)
class LabelledImage:
    name: str
    rgb_path: Path
    label_path: Path
    depth_path: Path | None


def find_samples(folder: str | Path) -> tuple[list[LabelledImage], list[str]]:
    """(samples, problems): every `*_rgb.*` under `folder` with a label file beside it."""
    root = Path(folder)
    if not root.is_dir():
        raise ConfigError(f"no folder at {root}; pass a folder of <id>_rgb.jpg images with <id>_label_rank.npy labels")
    samples, problems = [], []
    for rgb in sorted(p for p in root.rglob("*_rgb.*") if p.suffix.lower() in (".jpg", ".jpeg", ".png")):
        stem = rgb.name[: rgb.name.rfind("_rgb.")]
        labels = [rgb.with_name(f"{stem}{s}") for s in ("_label_rank.npy", "_label.npy", "_label.png")]
        found = next((p for p in labels if p.is_file()), None)
        if found is None:
            problems.append(f"{rgb}: no {stem}_label_rank.npy, _label.npy or _label.png beside it; skipped")
            continue
        depth = rgb.with_name(f"{stem}_depth.png")
        samples.append(LabelledImage(name=str(rgb.relative_to(root).with_name(stem)), rgb_path=rgb, label_path=found,
                                     depth_path=depth if depth.is_file() else None))
    if not samples:
        raise ConfigError(f"{root} holds no labelled image (<id>_rgb.jpg|png with <id>_label_rank.npy, _label.npy or "
                          f"_label.png beside it){'; ' + problems[0] if problems else ''}")
    return samples, problems


def read_labels(path: Path) -> NDArray[np.uint8]:
    """H x W affordance ids (0 background) from UMD-i ranks (H x W x 7) or an id map."""
    import cv2

    if path.suffix == ".png":
        ids = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        if ids is None:
            raise ConfigError(f"{path} is not a readable PNG")
    else:
        try:
            ids = np.load(path, allow_pickle=False)
        except (OSError, ValueError) as exc:
            raise ConfigError(f"{path} is not a readable .npy array ({exc})") from None
    ids = np.asarray(ids)
    if ids.ndim == 3 and ids.shape[2] == _N - 1:  # ranks: the primary affordance holds 1
        primary = ids == 1
        out = np.where(primary.any(axis=2), primary.argmax(axis=2) + 1, 0)
        return out.astype(np.uint8)
    if ids.ndim == 2 and np.issubdtype(ids.dtype, np.integer) and ids.size and 0 <= ids.min() and ids.max() < _N:
        return ids.astype(np.uint8)
    raise ConfigError(f"{path} holds a {ids.dtype} array of shape {ids.shape}; accepted: H x W x 7 UMD ranks or an "
                      f"H x W map of ids 0-{_N - 1}")


def read_depth_png(path: Path | None, shape: tuple[int, int]) -> NDArray[np.float32] | None:
    """A 16-bit millimetre PNG in metres (NaN where 0); None when absent, unreadable or not `shape`."""
    import cv2

    if path is None:
        return None
    d = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if d is None or d.shape[:2] != shape:
        return None
    return np.where(d > 0, d.astype(np.float32) * 0.001, np.nan).astype(np.float32)


class AffordanceScores:
    """F1 pooled over pixels and F^w averaged over images, per affordance, added image by image."""

    def __init__(self) -> None:
        self.tp, self.fp, self.fn = (np.zeros(_N, np.int64) for _ in range(3))
        self.fwb = FwbAccumulator()

    def add(self, pred: NDArray[np.uint8], truth: NDArray[np.uint8]) -> None:
        for c in range(1, _N):
            p, g = pred == c, truth == c
            self.tp[c] += int((p & g).sum())
            self.fp[c] += int((p & ~g).sum())
            self.fn[c] += int((~p & g).sum())
        self.fwb.add(pred, truth)

    def summary(self) -> dict[str, float]:
        """mean_f1, mean_fwb and f1_<name>, fwb_<name> for the affordances the truth held."""
        tp, fp, fn = self.tp, self.fp, self.fn
        present = [c for c in range(1, _N) if tp[c] + fn[c] > 0]
        f1 = {UMD_AFFORDANCES[c]: round(float(2 * tp[c] / max(2 * tp[c] + fp[c] + fn[c], 1)), 4) for c in present}
        fw = {k: round(v, 4) for k, v in self.fwb.result().items() if not k.endswith("_images") and k in f1}
        return {"mean_f1": round(float(np.mean(list(f1.values()))), 4) if f1 else float("nan"),
                "mean_fwb": round(float(np.mean(list(fw.values()))), 4) if fw else float("nan"),
                **{f"f1_{k}": v for k, v in f1.items()}, **{f"fwb_{k}": v for k, v in fw.items()}}


def evaluate_folder(folder: str | Path, segmenter, *, on_image: Callable[[LabelledImage, NDArray, NDArray, NDArray],
                                                                            None] | None = None,
                    progress: Callable[[str], None] | None = None) -> dict:
    """{"summary": figures, "per_image": rows, "problems": skipped samples} of `segmenter` (anything
    with `segment(rgb, depth_m)` and `config.depth_input`) on the labelled images under `folder`.
    `on_image(sample, rgb, truth, prediction)` sees every scored image (pictures)."""
    from handoverkit.sensors.image_files import read_rgb

    samples, problems = find_samples(folder)
    scores = AffordanceScores()
    rows = []
    for k, s in enumerate(samples):
        try:
            rgb = read_rgb(s.rgb_path)
            truth = read_labels(s.label_path)
        except ConfigError as exc:
            problems.append(f"{s.name}: {exc}; skipped")
            continue
        if truth.shape != rgb.shape[:2]:
            problems.append(f"{s.name}: labels {truth.shape} do not match the image {rgb.shape[:2]}; skipped")
            continue
        reads = getattr(segmenter, "reads_depth", getattr(segmenter.config, "depth_input", False))
        depth = read_depth_png(s.depth_path, (truth.shape[0], truth.shape[1])) if reads else None
        pred = segmenter.segment(rgb, depth)
        scores.add(pred, truth)
        rows.append({"image": s.name, "pixel_accuracy_object": round(float((pred == truth)[truth > 0].mean()), 4)
                     if (truth > 0).any() else None,
                     "present": [UMD_AFFORDANCES[c] for c in np.unique(truth) if c]})
        if on_image is not None:
            on_image(s, rgb, truth, pred)
        if progress is not None:
            progress(f"{k + 1}/{len(samples)} {s.name}")
    summary = {"images": len(rows), "skipped": len(problems), **scores.summary()}
    return {"summary": summary, "per_image": rows, "problems": problems}


def segment_objects_as_pipeline(segmenter, rgb: NDArray[np.uint8], labels: NDArray[np.uint8],
                                margin: float = 0.25, depth_m: NDArray | None = None,
                                focal_px: float | None = None) -> NDArray[np.uint8]:
    """A whole-image prediction made as the robot-to-human pipeline makes it: each object's square
    crop (its box grown by `margin` a side, plus 8 px) segmented alone, with its depth when given,
    and pasted back. The boxes come from the true labels here (the pipeline finds them from depth)."""
    from handoverkit.learning.affordance_crops import object_boxes

    h, w = labels.shape
    out = np.zeros((h, w), np.uint8)
    for x0, y0, x1, y1 in object_boxes(labels, min_px=30):
        half = 0.5 * max(x1 - x0, y1 - y0) * (1 + 2 * margin) + 8
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        a, b = int(max(0, cx - half)), int(min(w, cx + half + 1))
        c, d = int(max(0, cy - half)), int(min(h, cy + half + 1))
        crop = segmenter.segment(np.ascontiguousarray(rgb[c:d, a:b]),
                                 None if depth_m is None else np.ascontiguousarray(depth_m[c:d, a:b], np.float32),
                                 focal_px=focal_px)
        region = out[c:d, a:b]
        region[crop > 0] = crop[crop > 0]
    return out


def evaluate_renders(rgb: NDArray[np.uint8], labels: NDArray[np.uint8], segmenter,
                     depth_m: NDArray | None = None, focal_px: float | None = None) -> dict[str, float]:
    """F1 and F^w per affordance of `segment_objects_as_pipeline` over rendered views (N x H x W),
    with their depth (N x H x W metres, taken by a camera of `focal_px`) when given."""
    scores = AffordanceScores()
    for k, (image, truth) in enumerate(zip(rgb, labels)):
        scores.add(segment_objects_as_pipeline(segmenter, image, truth, depth_m=None if depth_m is None else depth_m[k],
                                               focal_px=focal_px), truth)
    return {"images": len(rgb), **scores.summary()}


__all__ = ["AffordanceScores", "LabelledImage", "evaluate_folder", "evaluate_renders", "find_samples", "read_depth_png", "read_labels",
           "segment_objects_as_pipeline"]
