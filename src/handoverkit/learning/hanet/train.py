"""Centralised HANet training and evaluation (seed 001 Sec. III-A: Adam, learning rate 1e-3, batch
5, BCEWithLogits), shared by the federated clients and server.

Metrics: `loss` is the mean per-pixel BCE over labelled pixels (255 ignored); `success` is the
grasp-point proxy: the fraction of samples (with at least one good label) whose top-scoring
(theta, pixel) lies on a label-1 pixel, as the robot takes the best pixel of the four maps.
"""
from __future__ import annotations

import json
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import torch
from torch.nn import functional as F

from handoverkit.core.errors import ConfigError
from handoverkit.learning.hanet.augment import random_roll
from handoverkit.learning.hanet.dataset import IGNORE, SiteData, load_site
from handoverkit.learning.hanet.model import HANet, HANetConfig, build_hanet, graspable_logits, preprocess, save_hanet

__all__ = ["EvalResult", "TrainConfig", "evaluate", "load_sites", "masked_bce", "train_centralised", "train_epochs",
           "train_sequential"]


@dataclass(frozen=True, kw_only=True)
class TrainConfig:
    lr: float = 1e-3
    batch_size: int = 5
    epochs: int = 1
    seed: int = 0
    # Each training sample mirrored and turned by a random multiple of 45 deg (learning/hanet/augment.py),
    # an exact relabelling of a rolled camera. Off by default (the seed trains on its images as taken):
    # on the generated sites it did not raise the success on any test set (docs/federated.md).
    augment: bool = False

    def __post_init__(self) -> None:
        if self.lr <= 0 or self.batch_size < 1 or self.epochs < 0:
            raise ConfigError(f"lr must be > 0, batch_size >= 1, epochs >= 0; got lr={self.lr}, "
                              f"batch_size={self.batch_size}, epochs={self.epochs}")


@dataclass(frozen=True, kw_only=True)
class EvalResult:
    loss: float  # mean per-pixel BCE over labelled pixels
    success: float  # fraction of samples whose best (theta, pixel) is a label-1 pixel
    count: int  # samples scored for success (with at least one label-1 pixel)


def load_sites(folders: Sequence[str | Path]) -> SiteData:
    """Several site folders as one (they must share size_px)."""
    sites = [load_site(f) for f in folders]
    if not sites:
        raise ConfigError("no data folders given")
    sizes = {s.size_px for s in sites}
    if len(sizes) > 1:
        raise ConfigError(f"data folders differ in size_px {sorted(sizes)}; train on one resolution")
    if len(sites) == 1:
        return sites[0]
    return SiteData(site="+".join(s.site for s in sites), rgb=np.concatenate([s.rgb for s in sites]),
                    depth_m=np.concatenate([s.depth_m for s in sites]), labels=np.concatenate([s.labels for s in sites]))


def _batch(data: SiteData, idx: np.ndarray, rng: np.random.Generator | None = None
           ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """The samples `idx` as network inputs and labels; rolled at random (augment.random_roll) given `rng`."""
    rgb, depth_m, labels = data.rgb[idx], data.depth_m[idx], data.labels[idx]
    if rng is not None:
        rgb, depth_m, labels = random_roll(rgb, depth_m, labels, rng)
    rgb_t, depth_t = preprocess(torch.from_numpy(rgb), torch.from_numpy(depth_m.astype(np.float32)))
    return rgb_t, depth_t, torch.from_numpy(labels)


def masked_bce(logits: torch.Tensor, labels: torch.Tensor) -> tuple[torch.Tensor, int]:
    """Sum of BCE over labelled pixels and their count. logits N x T x 2 x H x W, labels N x T x H x W."""
    mask = labels != IGNORE
    z = graspable_logits(logits)[mask]
    loss = F.binary_cross_entropy_with_logits(z, labels[mask].float(), reduction="sum")
    return loss, int(mask.sum())


def train_epochs(model: HANet, data: SiteData, config: TrainConfig) -> float:
    """`config.epochs` passes of Adam over `data`; returns the last epoch's mean per-pixel loss."""
    torch.manual_seed(config.seed)
    rng = np.random.default_rng(config.seed)
    opt = torch.optim.Adam([p for p in model.parameters() if p.requires_grad], lr=config.lr)  # not a frozen encoder
    model.train()
    last = float("nan")
    for _ in range(config.epochs):
        total, pixels = 0.0, 0
        order = rng.permutation(len(data))
        for start in range(0, len(data), config.batch_size):
            idx = np.sort(order[start:start + config.batch_size])
            rgb, depth, labels = _batch(data, idx, rng if config.augment else None)
            loss_sum, n = masked_bce(model(rgb, depth), labels)
            if n == 0:
                continue
            opt.zero_grad()
            (loss_sum / n).backward()
            opt.step()
            total, pixels = total + float(loss_sum.detach()), pixels + n
        last = total / max(pixels, 1)
    return last


@torch.no_grad()
def evaluate(model: HANet, data: SiteData, batch_size: int = 8) -> EvalResult:
    model.eval()
    total, pixels, hits, scored = 0.0, 0, 0, 0
    for start in range(0, len(data), batch_size):
        idx = np.arange(start, min(start + batch_size, len(data)))
        rgb, depth, labels = _batch(data, idx)
        logits = model(rgb, depth)
        loss_sum, n = masked_bce(logits, labels)
        total, pixels = total + float(loss_sum), pixels + n
        z = graspable_logits(logits).flatten(1)
        best = z.argmax(dim=1)
        flat = labels.flatten(1)
        has_good = (flat == 1).any(dim=1)
        hit = flat.gather(1, best[:, None])[:, 0] == 1
        hits += int((hit & has_good).sum())
        scored += int(has_good.sum())
    return EvalResult(loss=total / max(pixels, 1), success=hits / max(scored, 1), count=scored)


def train_centralised(train_dirs: Sequence[str | Path], test_dirs: Sequence[str | Path], out: str | Path, *,
                      model_config: HANetConfig, train_config: TrainConfig, eval_every: int = 1,
                      **extra: object) -> Path:
    """Train on the union of the train folders, evaluate on each test folder every `eval_every` epochs
    (JSON lines in OUT/history.jsonl: epoch, test set, loss, success) and save OUT/hanet.pt (+ .json)."""
    torch.set_num_threads(1)
    torch.manual_seed(train_config.seed)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    data = load_sites(train_dirs)
    tests = {str(d): load_site(d) for d in test_dirs}
    model = build_hanet(model_config)
    history = out / "history.jsonl"
    history.write_text("")
    t0 = time.perf_counter()
    for epoch in range(1, train_config.epochs + 1):
        one = replace(train_config, epochs=1, seed=train_config.seed + epoch)
        train_loss = train_epochs(model, data, one)
        if epoch % eval_every == 0 or epoch == train_config.epochs:
            with history.open("a") as f:
                for name, test in tests.items():
                    r = evaluate(model, test)
                    f.write(json.dumps({"mode": "centralised", "epoch": epoch, "test_set": name, "loss": r.loss,
                                        "success": r.success, "count": r.count, "train_loss": train_loss,
                                        "elapsed_s": round(time.perf_counter() - t0, 2)}) + "\n")
    return save_hanet(out / "hanet.pt", model, trained_on=[str(d) for d in train_dirs], epochs=train_config.epochs,
                      lr=train_config.lr, batch_size=train_config.batch_size,
                      train_seconds=round(time.perf_counter() - t0, 1), **extra)


def train_sequential(site_dirs: Sequence[str | Path], test_dirs: Sequence[str | Path], out: str | Path, *,
                     model_config: HANetConfig, train_config: TrainConfig, label: str = "finetune") -> Path:
    """The seed's fine-tuning baseline: the first site from scratch, each next one starting from the
    previous weights (`train_config.epochs` per site). Evaluated after each site (history `stage` 1..n)."""
    torch.set_num_threads(1)
    torch.manual_seed(train_config.seed)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    sites = [load_site(d) for d in site_dirs]
    tests = {str(d): load_site(d) for d in test_dirs}
    model = build_hanet(model_config)
    history = out / "history.jsonl"
    history.write_text("")
    t0 = time.perf_counter()
    for stage, data in enumerate(sites, start=1):
        cfg = replace(train_config, seed=train_config.seed + 100 * stage)
        train_loss = train_epochs(model, data, cfg)
        with history.open("a") as f:
            for name, test in tests.items():
                r = evaluate(model, test)
                f.write(json.dumps({"mode": label, "stage": stage, "site": data.site, "test_set": name, "loss": r.loss,
                                    "success": r.success, "count": r.count, "train_loss": train_loss,
                                    "elapsed_s": round(time.perf_counter() - t0, 2)}) + "\n")
    return save_hanet(out / "hanet.pt", model, trained_on=[str(d) for d in site_dirs], sequential=True,
                      epochs_per_site=train_config.epochs, lr=train_config.lr, batch_size=train_config.batch_size,
                      train_seconds=round(time.perf_counter() - t0, 1))
