"""The hand/object segmenter's network on the training side: metrics, class weights, saving.

The network itself (`build_segmenter_net`, `SegmenterNetConfig`, `rgb_to_input`) is defined in
`handoverkit.perception.segmenter`, because perception, which runs it, sits above learning in
the layers and may not import from here; this module re-exports it for training code.
Saved weights are a float16 state_dict (`segmenter.pt`) beside a JSON (`segmenter.json`) with
the classes, the network's config, how it was trained and its validation metrics.
"""
from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from handoverkit.perception.segmenter import (
    SEGMENTER_CLASSES,
    SegmenterNetConfig,
    build_segmenter_net,
    rgb_to_input,
    saved_segmenter_keys,
)


def count_parameters(net, *, trainable: bool = False) -> int:
    return int(sum(p.numel() for p in net.parameters() if p.requires_grad or not trainable))


def confusion_matrix(pred: NDArray, target: NDArray, num_classes: int = len(SEGMENTER_CLASSES)) -> NDArray[np.int64]:
    """num_classes x num_classes counts, rows = true class, columns = predicted class."""
    idx = np.asarray(target, np.int64).ravel() * num_classes + np.asarray(pred, np.int64).ravel()
    return np.bincount(idx, minlength=num_classes ** 2).reshape(num_classes, num_classes)


def iou_per_class(confusion: NDArray) -> NDArray[np.float64]:
    """Intersection over union of each class from a confusion matrix (NaN for an absent class)."""
    tp = np.diag(confusion).astype(float)
    union = confusion.sum(axis=0) + confusion.sum(axis=1) - tp
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(union > 0, tp / union, np.nan)


def class_weights(labels: NDArray, num_classes: int = len(SEGMENTER_CLASSES), power: float = 0.5) -> NDArray[np.float32]:
    """Cross-entropy weights ~ frequency^-power, normalised to a pixel-weighted mean of 1."""
    freq = np.bincount(np.asarray(labels).ravel(), minlength=num_classes).astype(float)
    freq = np.maximum(freq / freq.sum(), 1e-4)
    w = freq ** -power
    return (w / (w * freq).sum()).astype(np.float32)


def save_segmenter(net, config: SegmenterNetConfig, path: str | Path, meta: dict) -> tuple[Path, Path]:
    """Write `path` (float16 state_dict) and `path` with .json (classes, net config, `meta`)."""
    import torch

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    keep = set(saved_segmenter_keys(net, config))
    state = {k: v.detach().half() if v.is_floating_point() else v.detach() for k, v in net.state_dict().items() if k in keep}
    torch.save(state, path)
    json_path = path.with_suffix(".json")
    json_path.write_text(json.dumps({"classes": list(SEGMENTER_CLASSES), "net": asdict(config), **meta}, indent=2))
    return path, json_path


__all__ = ["SegmenterNetConfig", "build_segmenter_net", "class_weights", "confusion_matrix", "count_parameters",
           "iou_per_class", "rgb_to_input", "save_segmenter"]
