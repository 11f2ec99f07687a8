"""Train the affordance segmenter on the pretrained encoder (`perception.affordance_lite`) for transfer
to real images, from the project's domain-randomised renders only.

What makes it transfer (as AffNet-DR and Dex-Net did from synthetic data): the encoder keeps its
ImageNet weights and statistics (frozen, batch norm in inference mode, so renders cannot pull its
features away from real images) and the decoder learns, optionally with the encoder's last blocks
(`tune_encoder_blocks`, at a tenth of the decoder's rate, their batch-norm statistics kept); the training images are object
crops sized as real crops are (`learning.affordance_crops`), with a camera's effects randomised on
top of the renderer's randomised textures and lights; vessels are labelled by face as UMD's
annotators did (`AffordanceDataConfig.umd_vessel_faces`).

Each of `augment_rounds` draws one randomised crop of every object of every training view and runs
it through the encoder once; the decoder's epochs then train on those cached features
(class-weighted cross-entropy, AdamW, warm-up and cosine schedule). The caches and a checkpoint
after every epoch stay in `--work-dir`, and a rerun resumes from them. The weights kept are the
last epoch's; they are scored on crops of the held-out test split (unseen object instances) with
IoU and the weighted F-measure. A folder of real images (`--real-dir`, UMD layout) is scored for
the report only: nothing is chosen on it.

    .venv/bin/python scripts/train_affordance_lite.py --data runs/aff2/train runs/aff_umd/train \
        --test runs/aff_umd/test --epochs 10 --augment-rounds 2 --decoder-channels 64
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.affordance import UMD_AFFORDANCES
from handoverkit.core.errors import ConfigError
from handoverkit.learning.affordance_crops import CropConfig, geometric, object_boxes, photometric, sample_crop
from handoverkit.learning.affordance_data import load_dataset
from handoverkit.learning.fwb import FwbAccumulator
from handoverkit.learning.segmenter_model import class_weights, confusion_matrix, count_parameters, iou_per_class
from handoverkit.perception.affordance_segmenter import LITE_WEIGHTS, TUNABLE_ENCODER_BLOCKS, to_input
from handoverkit.perception.encoders import BLOCKS

_LEVELS = ("f4", "f8", "f16", "f32")
# The cached level (index into _LEVELS) the tuned blocks start from, per `tune_encoder_blocks`.
_TUNED_FROM_LEVEL = {5: 2, 11: 1, 13: 0}

_N = len(UMD_AFFORDANCES)


@dataclass(frozen=True, kw_only=True)
class TrainLiteConfig:
    epochs: int = 8
    batch_size: int = 24
    learning_rate: float = 3e-3  # peak of the cosine schedule
    weight_decay: float = 1e-4
    augment_rounds: int = 1  # randomised crops of every object whose encoder features are cached
    decoder_channels: int = 48
    context: bool = False  # the decoder's image-level context branch
    # The encoder's last blocks tuned with the decoder (`TUNABLE_ENCODER_BLOCKS`; 0: all frozen), from the
    # cached features of the level before them, at `encoder_lr_scale` times the decoder's rate.
    tune_encoder_blocks: int = 0
    encoder_lr_scale: float = 0.1
    class_weight_power: float = 0.5
    # Weights (.pt) of a net of the same decoder to start from (a warm start, e.g. tuning the encoder's
    # blocks under a decoder already trained on frozen features); "": the decoder from scratch.
    init: str = ""
    seed: int = 0
    threads: int = 2
    crops: CropConfig = field(default_factory=CropConfig)

    def __post_init__(self) -> None:
        if not 1 <= self.epochs <= 500 or not 2 <= self.batch_size <= 512:
            raise ConfigError(f"epochs must be in [1, 500], batch_size in [2, 512]; got {self.epochs}, {self.batch_size}")
        if not 1 <= self.augment_rounds <= 20:
            raise ConfigError(f"augment_rounds must be in [1, 20], got {self.augment_rounds}")
        if not 0 < self.learning_rate < 1 or self.weight_decay < 0 or not 0 <= self.class_weight_power <= 1:
            raise ConfigError("learning_rate must be in (0, 1), weight_decay >= 0, class_weight_power in [0, 1]")
        if self.decoder_channels < 8 or self.decoder_channels % 2 or self.threads < 1:
            raise ConfigError("decoder_channels must be an even number >= 8 and threads >= 1")
        if self.tune_encoder_blocks not in TUNABLE_ENCODER_BLOCKS or not 0 < self.encoder_lr_scale <= 1:
            raise ConfigError(f"tune_encoder_blocks must be one of {TUNABLE_ENCODER_BLOCKS} and encoder_lr_scale in "
                              f"(0, 1]; got {self.tune_encoder_blocks}, {self.encoder_lr_scale}")


def index_objects(labels: NDArray[np.uint8], min_px: int) -> list[tuple[int, tuple[int, int, int, int]]]:
    """(view index, object box) for every object of every view."""
    return [(i, box) for i, lab in enumerate(labels) for box in object_boxes(lab, min_px)]


def make_batch(rgb: NDArray[np.uint8], labels: NDArray[np.uint8], items, crops: CropConfig, rng: np.random.Generator,
               augment: bool = True) -> tuple[NDArray[np.uint8], NDArray[np.uint8]]:
    xs, ys = [], []
    for i, box in items:
        x, y = sample_crop(rgb[i], labels[i], box, crops, rng)
        if augment:
            x = photometric(x, rng)
            x, y = geometric(x, y, rng)
        xs.append(x)
        ys.append(y)
    return np.stack(xs), np.stack(ys)


def cache_features(net, rgb, labels, items, crops: CropConfig, rng: np.random.Generator, batch_size: int = 32,
                   log: Callable[[str], None] = print) -> dict[str, NDArray]:
    """The frozen encoder's four levels (float16) and the labels at half resolution for one randomised
    crop of every object: the encoder runs once per crop, the decoder's epochs then cost little."""
    import torch

    out: dict[str, list] = {"f4": [], "f8": [], "f16": [], "f32": [], "y": []}
    t0 = time.perf_counter()
    net.eval()
    with torch.inference_mode():
        for s in range(0, len(items), batch_size):
            x, y = make_batch(rgb, labels, items[s:s + batch_size], crops, rng)
            for key, f in zip(_LEVELS, net.features(to_input(x))):
                out[key].append(f.half().numpy())
            out["y"].append(y[:, ::2, ::2])
            if (s // batch_size) % 40 == 0:
                log(f"  encoder features {s + len(y)}/{len(items)} ({time.perf_counter() - t0:.0f} s)")
    return {k: np.concatenate(v) for k, v in out.items()}


def evaluate_crops(net, rgb, labels, crops: CropConfig, seed: int = 1, batch_size: int = 32) -> dict[str, float]:
    """IoU and F^w per affordance on one fixed (seeded, unaugmented) crop of every object of a set."""
    import torch

    items = index_objects(labels, crops.min_object_px)
    rng = np.random.default_rng(seed)
    conf = np.zeros((_N, _N), np.int64)
    acc = FwbAccumulator()
    net.eval()
    with torch.inference_mode():
        for s in range(0, len(items), batch_size):
            x, y = make_batch(rgb, labels, items[s:s + batch_size], crops, rng, augment=False)
            pred = net(to_input(x)).argmax(1).numpy().astype(np.uint8)
            conf += confusion_matrix(pred, y, _N)
            for p, g in zip(pred, y):
                acc.add(p, g)
    iou = iou_per_class(conf)
    out = {f"iou_{c}": round(float(v), 4) for c, v in zip(UMD_AFFORDANCES, iou)}
    out.update({f"fwb_{k}": round(v, 4) for k, v in acc.result().items() if not k.endswith("_images")})
    out["crops"] = len(items)
    return out


def _load_cache(path: Path | None, name: str, crops: int) -> dict[str, NDArray] | None:
    """A set's cached features, or None when absent or made from another set."""
    if path is None or not path.is_file():
        return None
    with np.load(path) as f:
        if "source" not in f.files or str(f["source"]) != name or len(f["y"]) != crops:
            return None
        return {k: f[k] for k in f.files if k != "source"}


def _save_checkpoint(path: Path, net, opt, epoch: int, history: list) -> None:
    import torch

    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    torch.save({"net": net.state_dict(), "opt": opt.state_dict(), "epoch": epoch, "history": history}, tmp)
    tmp.replace(path)


def _warm_start(net, path: Path) -> None:
    import torch

    if not path.is_file():
        raise ConfigError(f"init weights {path}: no such file (a .pt written by this trainer)")
    state = {k: v.float() if v.is_floating_point() else v for k, v in torch.load(path, map_location="cpu").items()}
    try:
        net.load_state_dict(state, strict=False)
    except RuntimeError as exc:
        raise ConfigError(f"init weights {path} do not fit this net (decoder_channels, context): "
                          f"{str(exc).splitlines()[0]}") from None


def train_lite(sets: Sequence[tuple[str, NDArray[np.uint8], NDArray[np.uint8]]], config: TrainLiteConfig, *,
               work_dir: Path | None = None, log: Callable[[str], None] = print,
               epoch_hook: Callable[[object, int], dict] | None = None):
    """(net, history) from training sets (name, rgb, labels), used together. With `work_dir`, the
    feature caches (one per set and augmentation round, kept while the set's name and objects stay
    the same, so a set can be added or remade without recomputing the others) and a checkpoint
    after every epoch are kept there and a run resumes from them. `epoch_hook(net, epoch)` adds
    report-only figures to a row."""
    import torch
    from torch.nn import functional as F

    from handoverkit.perception.affordance_lite import build_affordance_lite_net

    torch.manual_seed(config.seed)
    torch.set_num_threads(config.threads)
    net = build_affordance_lite_net(config.decoder_channels, pretrained=True, context=config.context)
    first_tuned = BLOCKS - config.tune_encoder_blocks
    for p in net.encoder.parameters():
        p.requires_grad_(False)
    tuned = [p for block in net.encoder._blocks[first_tuned:] for p in block.parameters()]
    for p in tuned:
        p.requires_grad_(True)
    decoder = [p for n, p in net.named_parameters() if not n.startswith("encoder.")]
    groups = [{"params": decoder, "scale": 1.0}]
    if tuned:
        groups.append({"params": tuned, "scale": config.encoder_lr_scale})
    opt = torch.optim.AdamW(groups, lr=config.learning_rate, weight_decay=config.weight_decay)
    if config.init:
        _warm_start(net, Path(config.init))
        log(f"decoder started from {config.init}")
    caches = []
    for k, (name, rgb, labels) in enumerate(sets):
        items = index_objects(labels, config.crops.min_object_px)
        for r in range(config.augment_rounds):
            path = work_dir / f"features_{k}_{r}.npz" if work_dir is not None else None
            cache = _load_cache(path, name, len(items))
            if cache is None:
                log(f"set {name}, augmentation round {r + 1}/{config.augment_rounds}: {len(items)} crops through the "
                    "encoder")
                cache = cache_features(net, rgb, labels, items, config.crops,
                                       np.random.default_rng([config.seed, 1000 + 100 * k + r]), log=log)
                if path is not None:
                    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp.npz")
                    np.savez(tmp, source=np.array(name), **cache)
                    tmp.replace(path)
            caches.append(cache)
    if not sum(len(c["y"]) for c in caches):
        raise ConfigError("the training views hold no object large enough to crop")
    data = {k: np.concatenate([c[k] for c in caches]) for k in caches[0]}
    n = len(data["y"])
    weight = torch.from_numpy(class_weights(data["y"], _N, power=config.class_weight_power))
    steps_per_epoch = math.ceil(n / config.batch_size)
    total_steps = config.epochs * steps_per_epoch
    history: list[dict] = []
    start = 0
    checkpoint = work_dir / "checkpoint.pt" if work_dir is not None else None
    if checkpoint is not None and checkpoint.is_file():
        state = torch.load(checkpoint, map_location="cpu", weights_only=False)
        net.load_state_dict(state["net"])
        opt.load_state_dict(state["opt"])
        start, history = int(state["epoch"]), list(state["history"])
        log(f"resumed from {checkpoint} after epoch {start}")
    log(f"affordance lite net: {count_parameters(net)} parameters ({sum(p.numel() for p in decoder + tuned)} trained), "
        f"{n} cached crops, class weights {np.round(weight.numpy(), 2).tolist()}")
    size = tuple(2 * s for s in data["y"].shape[1:])
    for epoch in range(start, config.epochs):
        t0, total, seen = time.perf_counter(), 0.0, 0
        order = np.random.default_rng([config.seed, epoch]).permutation(n)
        net.train()
        net.encoder.eval()
        for s in range(0, n, config.batch_size):
            step = epoch * steps_per_epoch + s // config.batch_size
            warm = 0.05 * total_steps
            scale = (step + 1) / warm if step < warm else 0.5 * (1 + math.cos(math.pi * (step - warm) / (total_steps - warm)))
            for g in opt.param_groups:
                g["lr"] = config.learning_rate * scale * g["scale"]
            b = np.sort(order[s:s + config.batch_size])
            levels = [torch.from_numpy(data[k][b]).float() for k in _LEVELS]
            if tuned:
                level = _TUNED_FROM_LEVEL[config.tune_encoder_blocks]
                levels = levels[:level + 1] + net.encoder.run(levels[level], first_tuned, BLOCKS)
            y = torch.from_numpy(data["y"][b]).long()
            logits = net.decode(levels, size)
            loss = F.cross_entropy(F.avg_pool2d(logits, 2), y, weight=weight)
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += float(loss.detach()) * len(b)
            seen += len(b)
        row: dict = {"epoch": epoch + 1, "train_loss": round(total / seen, 4), "seconds": round(time.perf_counter() - t0, 1)}
        if epoch_hook is not None:
            row.update(epoch_hook(net, epoch + 1))
        history.append(row)
        log(json.dumps(row))
        if checkpoint is not None:
            _save_checkpoint(checkpoint, net, opt, epoch + 1, history)
    return net, history


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--data", type=Path, nargs="+", required=True,
                   help="training render folders (`AffordanceDataConfig`, umd_vessel_faces), used together")
    p.add_argument("--test", type=Path, required=True, help="held-out test renders (split 'test')")
    p.add_argument("--real-dir", type=Path, help="a UMD-layout folder of real images, scored per epoch for the report")
    p.add_argument("--out", type=Path, default=LITE_WEIGHTS,
                   help=f"weights to write, its .json beside it (default: the package's {LITE_WEIGHTS.name})")
    p.add_argument("--work-dir", type=Path, default=Path("runs/affordance_lite/work"),
                   help="feature caches and the checkpoint (kept: a rerun resumes from them)")
    for name, default in asdict(TrainLiteConfig()).items():
        if isinstance(default, bool):
            p.add_argument(f"--{name.replace('_', '-')}", action="store_true")
        elif name != "crops":
            p.add_argument(f"--{name.replace('_', '-')}", type=type(default), default=default)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    from handoverkit.learning.affordance_model import save_affordance_net
    from handoverkit.perception.affordance_segmenter import AffordanceNetConfig

    args = build_parser().parse_args(argv)
    config = TrainLiteConfig(**{k: getattr(args, k) for k in asdict(TrainLiteConfig()) if k != "crops"})
    sets = []
    for folder in args.data:
        part = load_dataset(folder)
        sets.append((str(folder), part["rgb"], part["labels"]))
    test = load_dataset(args.test)
    args.work_dir.mkdir(parents=True, exist_ok=True)
    net_config = AffordanceNetConfig(encoder="efficientnet-lite0", decoder_channels=config.decoder_channels,
                                     context=config.context, tuned_encoder_blocks=config.tune_encoder_blocks,
                                     input_width_px=config.crops.size_px, input_height_px=config.crops.size_px)

    def hook(net, epoch: int) -> dict:
        row = {f"test_{k}": v for k, v in evaluate_crops(net, test["rgb"], test["labels"], config.crops).items()}
        if args.real_dir is not None:
            from handoverkit.learning.affordance_eval import evaluate_folder
            from handoverkit.perception.affordance_segmenter import AffordanceSegmenter

            seg = AffordanceSegmenter.from_net(net.eval(), net_config)
            real = evaluate_folder(args.real_dir, seg)
            row.update({f"real_{k}": v for k, v in real["summary"].items()})
        return row

    t0 = time.perf_counter()
    net, history = train_lite(sets, config, work_dir=args.work_dir, epoch_hook=hook)
    meta = {"command": "scripts/train_affordance_lite.py " + " ".join(argv if argv is not None else sys.argv[1:]),
            "train_config": json.loads(json.dumps(asdict(config))),
            "data": {"train": [str(f) for f in args.data], "test": str(args.test)},
            "training_seconds": round(time.perf_counter() - t0, 1), "history": history,
            "metrics": {k: v for k, v in history[-1].items() if k.startswith("test_")}}
    path, _ = save_affordance_net(net, net_config, args.out, meta)
    print(f"wrote {path}")
    return 0


__all__ = ["TrainLiteConfig", "evaluate_crops", "index_objects", "main", "make_batch", "train_lite"]
