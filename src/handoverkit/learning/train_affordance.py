"""Train the affordance segmenter on the generated renders, and the command that does it all.

`train_affordance` fits the network with class-weighted cross-entropy (AdamW, one-cycle learning
rate; augmentation: horizontal flips, brightness, contrast and colour gains, pixel noise), holding
out whole scenes for validation (views of one scene look alike). Each epoch prints the training
loss, the validation loss and the validation IoU per affordance. Training windows are 80 x 80
object-centred crops (the net is fully convolutional; objects fill ~3 % of a render). The weights saved are the last
epoch's (no selection on validation), scored after rounding to float16 on a held-out test set of
unseen object instances (`AffordanceDataConfig(split="test")`) with the weighted F-measure
(`learning.fwb`), at the network's input size.

`main` is the command: generate both data sets (resumable), train, evaluate, write
`affordance.pt` + `affordance.json` where `perception.affordance_segmenter` loads them:

    .venv/bin/python scripts/train_affordance.py --samples 4000 --epochs 7 --threads 2 --jobs 2
"""
from __future__ import annotations

import argparse
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.affordance import UMD_AFFORDANCES
from handoverkit.core.errors import ConfigError
from handoverkit.learning.affordance_data import AffordanceDataConfig, generate_dataset, load_dataset
from handoverkit.learning.affordance_model import (
    AffordanceNetConfig,
    build_affordance_net,
    class_weights,
    confusion_matrix,
    count_parameters,
    depth_feature,
    iou_per_class,
    save_affordance_net,
    to_input,
)
from handoverkit.learning.fwb import FwbAccumulator
from handoverkit.learning.train_segmenter import adamw_one_cycle, check_schedule, fit_epoch, flip_batch, split_by_scene
from handoverkit.perception.affordance_segmenter import DEFAULT_WEIGHTS, TRAIN_COMMAND

DEFAULT_DATA_DIR = Path("runs/affordance_data")
DEFAULT_TEST_DIR = Path("runs/affordance_test")
_N = len(UMD_AFFORDANCES)


@dataclass(frozen=True, kw_only=True)
class TrainAffordanceConfig:
    epochs: int = 7
    batch_size: int = 16
    crop_px: int = 80  # training windows (object-centred); 0 = whole images. Validation sees whole images
    learning_rate: float = 4e-3  # peak of the one-cycle schedule
    weight_decay: float = 1e-4
    val_fraction: float = 0.1  # of the scenes
    class_weight_power: float = 0.5  # weight ~ class frequency^-power; 0 = unweighted
    seed: int = 0
    threads: int = 2
    net: AffordanceNetConfig = field(default_factory=AffordanceNetConfig)

    def __post_init__(self) -> None:
        check_schedule(self)
        if self.crop_px and self.crop_px % 16:
            raise ConfigError(f"crop_px must be 0 or a multiple of 16, got {self.crop_px}")


def object_crops(labels: NDArray[np.uint8], size_px: int, rng: np.random.Generator, object_prob: float = 0.75
                 ) -> list[tuple[slice, slice]]:
    """A size x size window per image: around a random object pixel (jittered) with `object_prob`,
    else anywhere. Objects cover ~3 % of a render: object-centred crops spend the CPU on them."""
    n, h, w = labels.shape
    s = min(size_px, h, w)
    out = []
    for k in range(n):
        ys, xs = np.nonzero(labels[k])
        if len(ys) and rng.uniform() < object_prob:
            i = rng.integers(len(ys))
            cy, cx = ys[i] + rng.integers(-s // 4, s // 4 + 1), xs[i] + rng.integers(-s // 4, s // 4 + 1)
            y0, x0 = int(np.clip(cy - s // 2, 0, h - s)), int(np.clip(cx - s // 2, 0, w - s))
        else:
            y0, x0 = int(rng.integers(h - s + 1)), int(rng.integers(w - s + 1))
        out.append((slice(y0, y0 + s), slice(x0, x0 + s)))
    return out


def augment(rgb: NDArray[np.uint8], labels: NDArray[np.uint8], rng: np.random.Generator, depth: NDArray | None = None,
            crop_px: int = 0):
    """(input tensor, label tensor) of a batch: object-centred crops (`crop_px` > 0), flips, colour
    gains and shifts, pixel noise."""
    import torch

    if crop_px:
        windows = object_crops(labels, crop_px, rng)
        rgb = np.stack([im[w] for im, w in zip(rgb, windows)])
        labels = np.stack([im[w] for im, w in zip(labels, windows)])
        if depth is not None:
            depth = np.stack([im[w] for im, w in zip(depth, windows)])
    rgb, labels, depth = flip_batch(rgb, labels, depth, rng)
    x = to_input(rgb, depth)
    n = len(rgb)
    gain = torch.from_numpy(rng.uniform(0.7, 1.3, (n, 1, 1, 1)) * rng.uniform(0.85, 1.15, (n, 3, 1, 1))).float()
    shift = torch.from_numpy(rng.uniform(-0.1, 0.1, (n, 1, 1, 1))).float()
    noise = torch.from_numpy(rng.normal(0, 1, x[:, :3].shape) * rng.uniform(0, 0.03, (n, 1, 1, 1))).float()
    x[:, :3] = ((x[:, :3] + 0.5) * gain + shift + noise).clamp_(0, 1) - 0.5
    return x, torch.from_numpy(np.ascontiguousarray(labels)).long()


def evaluate(net, rgb: NDArray[np.uint8], labels: NDArray[np.uint8], *, depth: NDArray | None = None,
             weight=None, fwb: bool = False, batch_size: int = 32) -> dict[str, float]:
    """Loss, pixel accuracy, IoU per affordance and (with `fwb`) F^w per affordance over a set."""
    import torch
    from torch.nn import functional as F

    net.eval()
    conf, loss, n = np.zeros((_N, _N), np.int64), 0.0, 0
    acc = FwbAccumulator()
    with torch.inference_mode():
        for i in range(0, len(rgb), batch_size):
            logits = net(to_input(rgb[i:i + batch_size], None if depth is None else depth[i:i + batch_size]))
            target = torch.from_numpy(labels[i:i + batch_size]).long()
            loss += float(F.cross_entropy(logits, target, weight=weight)) * len(target)
            n += len(target)
            pred = logits.argmax(1).numpy().astype(np.uint8)
            conf += confusion_matrix(pred, labels[i:i + batch_size], _N)
            if fwb:
                for p, g in zip(pred, labels[i:i + batch_size]):
                    acc.add(p, g)
    iou = iou_per_class(conf)
    out = {"loss": round(loss / max(n, 1), 4), "pixel_accuracy": round(float(np.trace(conf) / max(conf.sum(), 1)), 4),
           **{f"iou_{c}": round(float(v), 4) for c, v in zip(UMD_AFFORDANCES, iou)}}
    if fwb:
        out.update({f"fwb_{k}": round(v, 4) for k, v in acc.result().items() if not k.endswith("_images")})
        out.update({f"images_{k[:-7]}": int(v) for k, v in acc.result().items() if k.endswith("_images")})
    return out


def train_affordance(rgb: NDArray[np.uint8], labels: NDArray[np.uint8], scene: NDArray, config: TrainAffordanceConfig,
                     log: Callable[[str], None] = print, depth: NDArray | None = None,
                     split: tuple[NDArray, NDArray] | None = None):
    """(net, history, (train, val) indices). `depth`: N x H x W `depth_feature`, exactly when
    `config.net.depth_input`. `split` overrides the split by scene (e.g. train on everything)."""
    if config.net.depth_input != (depth is not None):
        raise ConfigError("pass depth features exactly when the network reads depth (net.depth_input)")
    import torch

    torch.manual_seed(config.seed)
    torch.set_num_threads(config.threads)
    rng = np.random.default_rng(config.seed)
    train_idx, val_idx = split if split is not None else split_by_scene(scene, config.val_fraction, config.seed)
    net = build_affordance_net(config.net)
    weight = torch.from_numpy(class_weights(labels[train_idx], _N, power=config.class_weight_power))
    opt, sched = adamw_one_cycle(net.parameters(), config, len(train_idx))
    log(f"affordance net: {count_parameters(net)} parameters, {len(train_idx)} training and {len(val_idx)} validation "
        f"images, class weights {np.round(weight.numpy(), 2).tolist()}")
    history = []
    for epoch in range(config.epochs):
        t0 = time.perf_counter()
        train_loss = fit_epoch(net, rng.permutation(train_idx), config.batch_size, weight, opt, sched,
                               lambda b: augment(rgb[b], labels[b], rng, None if depth is None else depth[b], config.crop_px))
        row: dict[str, float] = {"epoch": epoch + 1, "train_loss": round(train_loss, 4)}
        if len(val_idx):
            val = evaluate(net, rgb[val_idx], labels[val_idx], weight=weight,
                           depth=None if depth is None else depth[val_idx])
            row.update({f"val_{k}": v for k, v in val.items()})
        row["seconds"] = round(time.perf_counter() - t0, 1)
        history.append(row)
        ious = " ".join(f"{c} {row.get(f'val_iou_{c}', float('nan')):.2f}" for c in UMD_AFFORDANCES[1:])
        log(f"epoch {epoch + 1:3d}/{config.epochs}  train loss {row['train_loss']:.4f}  "
            f"val loss {row.get('val_loss', float('nan')):.4f}  IoU {ious}  ({row['seconds']:.0f} s)")
    return net, history, (train_idx, val_idx)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description="Generate the affordance segmenter's domain-randomised renders, train it "
                                            "and score it on unseen instances; writes the weights where "
                                            "handoverkit.perception.affordance_segmenter loads them.")
    p.add_argument("--samples", type=int, default=4000, help="training renders (default 4000)")
    p.add_argument("--test-samples", type=int, default=400, help="held-out renders of unseen instances (default 400)")
    p.add_argument("--epochs", type=int, default=7, help="training epochs (default 7)")
    p.add_argument("--crop", type=int, default=80, help="training window side, object-centred; 0 = whole images")
    p.add_argument("--out", type=Path, default=DEFAULT_WEIGHTS, help="weights file (.pt; its .json goes beside it)")
    p.add_argument("--data", type=Path, default=DEFAULT_DATA_DIR, help="training data folder")
    p.add_argument("--test-data", type=Path, default=DEFAULT_TEST_DIR, help="test data folder")
    p.add_argument("--seed", type=int, default=0, help="seed of data generation and training")
    p.add_argument("--batch-size", type=int, default=16)
    p.add_argument("--threads", type=int, default=2, help="torch threads (default 2)")
    p.add_argument("--jobs", type=int, default=1, help="processes generating the data (default 1)")
    p.add_argument("--depth", action="store_true", help="train an RGB-D network (default RGB only)")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    out = args.out if args.out.suffix == ".pt" else args.out / "affordance.pt"
    net_cfg = AffordanceNetConfig(depth_input=args.depth)
    train_cfg = TrainAffordanceConfig(epochs=args.epochs, batch_size=args.batch_size, seed=args.seed,
                                      threads=args.threads, crop_px=args.crop, net=net_cfg)
    sets = {}
    for key, folder, cfg in (("train", args.data, AffordanceDataConfig(samples=args.samples, seed=args.seed)),
                             ("test", args.test_data, AffordanceDataConfig(samples=args.test_samples, seed=args.seed,
                                                                           split="test"))):
        if (cfg.width_px, cfg.height_px) != (net_cfg.input_width_px, net_cfg.input_height_px):
            raise ConfigError("the data's resolution must be the network's input size")
        m = generate_dataset(folder, cfg, jobs=args.jobs)
        print(f"{key} data: {m['count']} renders of {m['scenes']} scenes in {m['seconds']:.0f} s -> {folder}")
        sets[key] = load_dataset(folder, depth=args.depth)
    tr, te = sets["train"], sets["test"]
    feats = {k: depth_feature(s["depth_m"]) if args.depth else None for k, s in sets.items()}
    t0 = time.perf_counter()
    net, history, (_, val_idx) = train_affordance(tr["rgb"], tr["labels"], tr["scene"], train_cfg, depth=feats["train"])
    train_s = time.perf_counter() - t0
    net.load_state_dict({k: v.half().float() if v.is_floating_point() else v for k, v in net.state_dict().items()})
    test = evaluate(net, te["rgb"], te["labels"], depth=feats["test"], fwb=True)
    command = (f"{TRAIN_COMMAND} --samples {args.samples} --test-samples {args.test_samples} --epochs {args.epochs} "
               f"--crop {args.crop} --batch-size {args.batch_size} --threads {args.threads} --seed {args.seed} --jobs {args.jobs}"
               + (" --depth" if args.depth else ""))
    meta = {"command": command,
            "data": {k: {f: s["manifest"][f] for f in ("split", "seed", "count", "scenes", "seconds", "class_fractions")}
                     for k, s in sets.items()},
            "training": {**asdict(train_cfg), "seconds": round(train_s, 1), "parameters": count_parameters(net)},
            "test": {"images": int(len(te["rgb"])), **test,
                     "note": "last epoch, float16 weights, held-out scenes of unseen object instances (split test), "
                             "at the network's input size; Fwb per affordance averaged over images holding it"},
            "history": history}
    meta["training"].pop("net")
    paths = save_affordance_net(net, net_cfg, out, meta)
    fwb = "  ".join(f"{c} {test[f'fwb_{c}']:.3f}" for c in UMD_AFFORDANCES[1:])
    print(f"training: {train_s:.0f} s; test (unseen instances) Fwb {fwb}  mean {test['fwb_mean']:.3f}; "
          f"wrote {paths[0]} ({paths[0].stat().st_size / 1e6:.2f} MB) and {paths[1].name}")
    return 0


__all__ = ["TrainAffordanceConfig", "augment", "evaluate", "main", "train_affordance"]
