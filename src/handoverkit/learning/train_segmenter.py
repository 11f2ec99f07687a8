"""Train the hand/object segmenter on the generated crops, and the command that does it all.

`train_segmenter` fits the network with class-weighted cross-entropy (AdamW, one-cycle learning
rate, flips and colour gains as augmentation), holding out whole scenes for validation (views of
one scene look alike, so a per-view split would flatter the metrics). Each epoch prints the
training loss and the validation loss and IoU of hand and object. The weights saved are those of
the last epoch (no selection on the validation set), evaluated after rounding to float16.

`main` is the command: generate the data set (`segmentation_data`), train, write
`segmenter.pt` + `segmenter.json` where `handoverkit.perception.segmenter` loads them:

    .venv/bin/python scripts/train_segmenter.py --samples 2400 --epochs 14 --threads 1
"""
from __future__ import annotations

import argparse
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import ConfigError
from handoverkit.learning.segmentation_data import SegmentationDataConfig, generate_dataset, load_dataset, load_depth
from handoverkit.learning.segmenter_model import (
    SegmenterNetConfig,
    build_segmenter_net,
    class_weights,
    confusion_matrix,
    count_parameters,
    iou_per_class,
    rgb_to_input,
    save_segmenter,
)
from handoverkit.perception.segmenter import DEFAULT_WEIGHTS, SEGMENTER_CLASSES, TRAIN_COMMAND, depth_feature

DEFAULT_DATA_DIR = Path("runs/segmenter_data")


@dataclass(frozen=True, kw_only=True)
class TrainSegmenterConfig:
    epochs: int = 14
    batch_size: int = 16
    learning_rate: float = 3e-3  # peak of the one-cycle schedule
    weight_decay: float = 1e-4
    val_fraction: float = 0.15  # of the scenes
    class_weight_power: float = 0.5  # cross-entropy weight ~ class frequency^-power; 0 = unweighted
    seed: int = 0
    threads: int = 2
    net: SegmenterNetConfig = field(default_factory=SegmenterNetConfig)

    def __post_init__(self) -> None:
        check_schedule(self)


def check_schedule(c) -> None:
    """The checks every per-pixel training schedule here shares (epochs, batch, split, rates, threads)."""
    if not 1 <= c.epochs <= 1000 or not 1 <= c.batch_size <= 1024:
        raise ConfigError(f"epochs must be in [1, 1000] and batch_size in [1, 1024], got {c.epochs}, {c.batch_size}")
    if not 0.0 < c.val_fraction < 1.0:
        raise ConfigError(f"val_fraction must be in (0, 1), got {c.val_fraction}")
    if not 0.0 < c.learning_rate < 1.0 or c.weight_decay < 0 or not 0 <= c.class_weight_power <= 1:
        raise ConfigError("learning_rate must be in (0, 1), weight_decay >= 0, class_weight_power in [0, 1]")
    if c.threads < 1:
        raise ConfigError(f"threads must be >= 1, got {c.threads}")


def flip_batch(rgb: NDArray[np.uint8], labels: NDArray[np.uint8], depth: NDArray | None, rng: np.random.Generator):
    """Copies of a batch with half its images (drawn from `rng`) mirrored left to right."""
    rgb, labels = rgb.copy(), labels.copy()
    flip = rng.uniform(size=len(rgb)) < 0.5
    rgb[flip], labels[flip] = rgb[flip, :, ::-1], labels[flip, :, ::-1]
    if depth is not None:
        depth = np.array(depth, np.float32)
        depth[flip] = depth[flip, :, ::-1]
    return rgb, labels, depth


def adamw_one_cycle(params, config, n_train: int):
    """AdamW under a one-cycle schedule peaking at `config.learning_rate` over `config.epochs` of
    `n_train` samples in batches of `config.batch_size`."""
    import torch

    opt = torch.optim.AdamW(params, lr=config.learning_rate, weight_decay=config.weight_decay)
    steps = config.epochs * int(np.ceil(n_train / config.batch_size))
    return opt, torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=config.learning_rate, total_steps=steps, pct_start=0.2)


def fit_epoch(net, order: NDArray, batch_size: int, weight, opt, sched, batch: Callable) -> float:
    """One epoch of weighted per-pixel cross-entropy over `order` in batches (each sorted, made by
    `batch(indices)` as (input, labels)); the mean training loss."""
    from torch.nn import functional as F

    net.train()
    total, seen = 0.0, 0
    for i in range(0, len(order), batch_size):
        b = np.sort(order[i:i + batch_size])
        x, y = batch(b)
        loss = F.cross_entropy(net(x), y, weight=weight)
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
        total += float(loss.detach()) * len(b)
        seen += len(b)
    return total / seen


def split_by_scene(scene: NDArray, val_fraction: float, seed: int) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Sample indices (train, validation); every view of a scene falls on one side."""
    scenes = np.unique(scene)
    if len(scenes) < 2:
        raise ConfigError(f"the data set holds {len(scenes)} scene(s); at least 2 are needed to hold one out")
    rng = np.random.default_rng(seed)
    n_val = min(len(scenes) - 1, max(1, round(val_fraction * len(scenes))))
    val = np.isin(scene, rng.choice(scenes, n_val, replace=False))
    return np.flatnonzero(~val), np.flatnonzero(val)


def _augment(rgb: NDArray[np.uint8], labels: NDArray[np.uint8], rng: np.random.Generator,
             depth: NDArray | None = None):
    """Horizontal flips and per-image brightness, contrast and colour gains (colour only)."""
    rgb, labels, depth = flip_batch(rgb, labels, depth, rng)
    x = rgb_to_input(rgb, depth)
    import torch

    n = len(rgb)
    gain = torch.from_numpy(rng.uniform(0.75, 1.25, (n, 1, 1, 1)) * rng.uniform(0.9, 1.1, (n, 3, 1, 1))).float()
    shift = torch.from_numpy(rng.uniform(-0.1, 0.1, (n, 1, 1, 1))).float()
    x[:, :3] = ((x[:, :3] + 0.5) * gain + shift).clamp_(0, 1) - 0.5
    return x, torch.from_numpy(np.ascontiguousarray(labels)).long()


def evaluate(net, rgb: NDArray[np.uint8], labels: NDArray[np.uint8], batch_size: int = 64,
             weight=None, depth: NDArray | None = None) -> dict[str, float]:
    """Validation loss and per-class IoU over all pixels of the set."""
    import torch
    from torch.nn import functional as F

    net.eval()
    conf, loss, n = np.zeros((len(SEGMENTER_CLASSES),) * 2, np.int64), 0.0, 0
    with torch.inference_mode():
        for i in range(0, len(rgb), batch_size):
            logits = net(rgb_to_input(rgb[i:i + batch_size], None if depth is None else depth[i:i + batch_size]))
            target = torch.from_numpy(labels[i:i + batch_size]).long()
            loss += float(F.cross_entropy(logits, target, weight=weight)) * len(target)
            n += len(target)
            conf += confusion_matrix(logits.argmax(1).numpy(), labels[i:i + batch_size])
    iou = iou_per_class(conf)
    return {"loss": round(loss / max(n, 1), 4), **{f"iou_{c}": round(float(v), 4) for c, v in zip(SEGMENTER_CLASSES, iou)}}


def train_segmenter(rgb: NDArray[np.uint8], labels: NDArray[np.uint8], scene: NDArray, config: TrainSegmenterConfig,
                    log: Callable[[str], None] = print, depth: NDArray | None = None):
    """(net, history, split): the trained network, per-epoch metrics and the (train, val) indices.
    `depth`: N x S x S `depth_feature` of the crops, required when `config.net.depth_input`."""
    if config.net.depth_input != (depth is not None):
        raise ConfigError("pass depth features exactly when the network reads depth (net.depth_input)")
    import torch

    torch.manual_seed(config.seed)
    torch.set_num_threads(config.threads)
    rng = np.random.default_rng(config.seed)
    train_idx, val_idx = split_by_scene(scene, config.val_fraction, config.seed)
    net = build_segmenter_net(config.net)
    weight = torch.from_numpy(class_weights(labels[train_idx], power=config.class_weight_power))
    opt, sched = adamw_one_cycle([p for p in net.parameters() if p.requires_grad], config, len(train_idx))
    log(f"segmenter ({config.net.encoder}): {count_parameters(net)} parameters "
        f"({count_parameters(net, trainable=True)} trained), {len(train_idx)} training and {len(val_idx)} validation "
        f"crops ({len(np.unique(scene[val_idx]))} held-out scenes), class weights {np.round(weight.numpy(), 2).tolist()}")
    history = []
    for epoch in range(config.epochs):
        t0 = time.perf_counter()
        train_loss = fit_epoch(net, rng.permutation(train_idx), config.batch_size, weight, opt, sched,
                               lambda b: _augment(rgb[b], labels[b], rng, None if depth is None else depth[b]))
        val = evaluate(net, rgb[val_idx], labels[val_idx], weight=weight,
                       depth=None if depth is None else depth[val_idx])
        row = {"epoch": epoch + 1, "train_loss": round(train_loss, 4), **{f"val_{k}": v for k, v in val.items()},
               "seconds": round(time.perf_counter() - t0, 1)}
        history.append(row)
        log(f"epoch {row['epoch']:3d}/{config.epochs}  train loss {row['train_loss']:.4f}  val loss {row['val_loss']:.4f}  "
            f"IoU hand {row['val_iou_hand']:.3f}  object {row['val_iou_object']:.3f}  ({row['seconds']:.0f} s)")
    return net, history, (train_idx, val_idx)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description="Generate the segmenter's simulated data set and train it; writes the "
                                            "weights where handoverkit.perception.segmenter loads them.")
    p.add_argument("--samples", type=int, default=2400, help="crops to generate (default 2400)")
    p.add_argument("--epochs", type=int, default=14, help="training epochs (default 14)")
    p.add_argument("--out", type=Path, default=DEFAULT_WEIGHTS,
                   help="weights file to write; its .json goes beside it (default: the package's shipped weights)")
    p.add_argument("--data", type=Path, default=DEFAULT_DATA_DIR, help="data set folder (default runs/segmenter_data)")
    p.add_argument("--reuse-data", action="store_true", help="train on the data set already in --data")
    p.add_argument("--seed", type=int, default=0, help="seed of data generation and training")
    p.add_argument("--size", type=int, default=128, help="network input side in pixels (default 128)")
    p.add_argument("--batch-size", type=int, default=16)
    p.add_argument("--threads", type=int, default=2, help="torch threads (default 2)")
    p.add_argument("--jobs", type=int, default=1, help="processes generating the data set (default 1)")
    p.add_argument("--encoder", choices=("unet", "efficientnet-lite0"), default="unet",
                   help="unet: the compact U-Net trained from scratch (default); efficientnet-lite0: the frozen "
                        "ImageNet encoder with a decoder trained here")
    p.add_argument("--decoder-channels", type=int, default=48, help="efficientnet-lite0: the decoder's width (48)")
    p.add_argument("--no-depth", dest="depth", action="store_false",
                   help="train on colour only (default: colour and the crop's depth relative to the hand)")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    out = args.out if args.out.suffix == ".pt" else args.out / "segmenter.pt"
    data_cfg = SegmentationDataConfig(samples=args.samples, seed=args.seed, size_px=args.size)
    train_cfg = TrainSegmenterConfig(epochs=args.epochs, batch_size=args.batch_size, seed=args.seed, threads=args.threads,
                                     net=SegmenterNetConfig(input_size_px=args.size, depth_input=args.depth,
                                                            encoder=args.encoder, decoder_channels=args.decoder_channels))
    if not args.reuse_data:
        manifest = generate_dataset(args.data, data_cfg, jobs=args.jobs)
        print(f"data: {manifest['count']} crops from {manifest['scenes']} scenes in {manifest['seconds']:.0f} s -> {args.data}")
    rgb, labels, scene, manifest = load_dataset(args.data)
    depth = depth_feature(*load_depth(args.data)).astype(np.float16) if args.depth else None
    t0 = time.perf_counter()
    net, history, (_, val_idx) = train_segmenter(rgb, labels, scene, train_cfg, depth=depth)
    train_s = time.perf_counter() - t0
    net.load_state_dict({k: v.half().float() if v.is_floating_point() else v for k, v in net.state_dict().items()})
    final = evaluate(net, rgb[val_idx], labels[val_idx], depth=None if depth is None else depth[val_idx])
    meta = {"command": f"{TRAIN_COMMAND} --samples {args.samples} --epochs {args.epochs} --batch-size {args.batch_size} "
                       f"--threads {args.threads} --seed {args.seed} --jobs {args.jobs}" + ("" if args.depth else " --no-depth")
                       + ("" if args.encoder == "unet" else f" --encoder {args.encoder} --decoder-channels "
                                                             f"{args.decoder_channels}"),
            "data": {k: manifest[k] for k in ("seed", "count", "scenes", "seconds", "class_fractions")},
            "training": {**asdict(train_cfg), "seconds": round(train_s, 1), "parameters": count_parameters(net),
                         "trained_parameters": count_parameters(net, trainable=True)},
            "validation": {"crops": int(len(val_idx)), **final, "note": "last epoch, float16 weights, pixel IoU "
                           "over held-out scenes, at the network's input size"},
            "history": history}
    meta["training"].pop("net")
    paths = save_segmenter(net, train_cfg.net, out, meta)
    print(f"training: {train_s:.0f} s; validation IoU hand {final['iou_hand']:.3f}, object {final['iou_object']:.3f}, "
          f"background {final['iou_background']:.3f}; wrote {paths[0]} ({paths[0].stat().st_size / 1e6:.2f} MB) and {paths[1].name}")
    return 0


__all__ = ["TrainSegmenterConfig", "evaluate", "main", "split_by_scene", "train_segmenter"]
