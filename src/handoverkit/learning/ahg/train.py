"""Train AHG-Net (seed 002 Sec. VI-B: Adam, lr 1e-3 halved every quarter of the epochs (the seed:
every 10 of 40), batch 8) on a handoverkit-dex/1 folder, validate per taxonomy, save weights and
a sidecar with the command, data, time and metrics.

    python -m handoverkit.learning.ahg.train --data runs/dex_data --out runs/ahg/ahg.pt
    python -m handoverkit.learning.ahg.train --synthetic 1200 --epochs 8 --time-limit-s 600
    ... --full (the seed-sized PointNet++)   --no-taxonomy (the "w/o taxonomy" ablation)
"""
from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch

from handoverkit.core.errors import ConfigError, HandoverkitError
from handoverkit.learning.ahg.dataset import DexSamples, load_dex_dir, read_dex_manifest
from handoverkit.learning.ahg.losses import Targets, ahg_loss, collapse_taxonomies, grasp_metrics
from handoverkit.learning.ahg.model import AhgConfig, AhgNet, build_ahg, save_ahg
from handoverkit.learning.ahg.train_options import MIN_REAL_SAMPLES, train_parser

__all__ = ["MIN_REAL_SAMPLES", "batch_tensors", "evaluate", "main", "split", "train_steps"]

def batch_tensors(data: DexSamples, idx: np.ndarray, config: AhgConfig, rng: np.random.Generator | None = None,
                  noise_m: float = 0.0, shuffle: bool = True) -> tuple[torch.Tensor, torch.Tensor, Targets]:
    """Inputs and targets of samples idx; with rng the points of each cloud are shuffled (FPS in the
    backbone starts at point 0, so this varies its centres) and, with `noise_m`, jittered by
    Gaussian noise of that sigma per coordinate (the seed's "w. noise" variant)."""
    arrays = [data.points[idx], data.normals[idx], data.graspable[idx], data.depth_m[idx], data.quat_wxyz[idx],
              data.joints_rad[idx]]
    if rng is not None and shuffle:
        perm = np.stack([rng.permutation(arrays[0].shape[1]) for _ in idx])
        arrays = [np.take_along_axis(a, perm.reshape(perm.shape + (1,) * (a.ndim - 2)), axis=1) for a in arrays]
    if rng is not None and noise_m > 0:
        arrays[0] = (arrays[0] + rng.normal(0.0, noise_m, arrays[0].shape)).astype(arrays[0].dtype)
    pts, nrm, g, d, q, j = (torch.from_numpy(np.ascontiguousarray(a)) for a in arrays)
    t = Targets(graspable=g.long(), depth_m=d, quat_wxyz=q, joints_rad=j)
    return pts, nrm, (t if config.per_taxonomy else collapse_taxonomies(t))


def train_steps(model: AhgNet, data: DexSamples, *, steps: int, batch_size: int = 8, lr: float = 1e-3,
                seed: int = 0, optimizer: torch.optim.Optimizer | None = None,
                shuffle_points: bool = True, noise_m: float = 0.0) -> list[dict[str, float]]:
    """`steps` Adam steps on random batches (with replacement across epochs); the loss parts per step.
    Pass `optimizer` to keep Adam's moments across calls (its learning rate is set to `lr`);
    `shuffle_points` varies the backbone's FPS centres from step to step (an augmentation);
    `noise_m` jitters the input points (batch_tensors)."""
    rng = np.random.default_rng(seed)
    opt = optimizer or torch.optim.Adam(model.parameters(), lr=lr)
    for group in opt.param_groups:
        group["lr"] = lr
    model.train()
    history = []
    for _ in range(steps):
        idx = rng.choice(len(data), size=min(batch_size, len(data)), replace=False)
        pts, nrm, t = batch_tensors(data, idx, model.config, rng, noise_m=noise_m, shuffle=shuffle_points)
        loss, parts = ahg_loss(model(pts, nrm), t)
        opt.zero_grad()
        loss.backward()
        opt.step()
        history.append(parts)
    return history


@torch.no_grad()
def evaluate(model: AhgNet, data: DexSamples, batch_size: int = 16) -> dict[str, dict[str, float | None]]:
    """grasp_metrics over `data` (eval mode; batch norm uses its running statistics)."""
    model.eval()
    chunks: dict[str, list[np.ndarray]] = {k: [] for k in ("score", "depth_m", "quat_wxyz", "joints_rad", "g", "d", "q", "j")}
    for start in range(0, len(data), batch_size):
        idx = np.arange(start, min(start + batch_size, len(data)))
        pts, nrm, t = batch_tensors(data, idx, model.config)
        out = model(pts, nrm)
        for key, val in (("score", out.score()), ("depth_m", out.depth_m), ("quat_wxyz", out.quat_wxyz),
                         ("joints_rad", out.joints_rad), ("g", t.graspable), ("d", t.depth_m), ("q", t.quat_wxyz),
                         ("j", t.joints_rad)):
            chunks[key].append(val.numpy())
    cat = {k: np.concatenate(v) for k, v in chunks.items()}
    return grasp_metrics(cat["score"], {k: cat[k] for k in ("depth_m", "quat_wxyz", "joints_rad")},
                         {"graspable": cat["g"], "depth_m": cat["d"], "quat_wxyz": cat["q"], "joints_rad": cat["j"]},
                         model.config.output_names)


def split(data: DexSamples, val_fraction: float, seed: int) -> tuple[DexSamples, DexSamples]:
    if not 0 < val_fraction < 1 or len(data) < 2:
        raise ConfigError(f"val fraction must be in (0, 1) and the data hold >= 2 samples; got {val_fraction}, {len(data)}")
    order = np.random.default_rng(seed).permutation(len(data))
    n_val = max(1, int(round(val_fraction * len(data))))
    return data.subset(np.sort(order[n_val:])), data.subset(np.sort(order[:n_val]))


def _pick_data(a: argparse.Namespace) -> tuple[DexSamples, str]:
    if a.synthetic is None and a.data is not None:
        m = read_dex_manifest(a.data)
        if m["count"] >= MIN_REAL_SAMPLES or a.data_only:
            return load_dex_dir(a.data, limit=a.limit), f"{a.data} ({m['count']} samples, frame {m['frame']})"
        print(f"{a.data} holds only {m['count']} samples (< {MIN_REAL_SAMPLES}): training on synthetic data", flush=True)
    from handoverkit.learning.ahg.synthetic import make_synthetic, write_synthetic

    count = a.synthetic or 1200
    what = f"synthetic {count} (seed {a.seed}{', rotated' if a.synthetic_rotate else ''})"
    if a.synthetic_dir:
        write_synthetic(a.synthetic_dir, count, seed=a.seed, rotate=a.synthetic_rotate)
        return load_dex_dir(a.synthetic_dir), f"{what} in {a.synthetic_dir}"
    return make_synthetic(count, seed=a.seed, rotate=a.synthetic_rotate), what


def run(a: argparse.Namespace, argv: Sequence[str], command: str = "python -m handoverkit.learning.ahg.train") -> Path:
    if not 0.0 <= a.noise_m <= 0.05:
        raise ConfigError(f"--noise-m must be in [0, 0.05] m, got {a.noise_m}")
    if a.epochs < 1 or a.batch_size < 1 or a.threads < 1 or a.lr <= 0 or a.time_limit_s <= 0:
        raise ConfigError(f"epochs, batch-size and threads must be >= 1, lr and time-limit-s > 0; got epochs={a.epochs}, "
                          f"batch-size={a.batch_size}, threads={a.threads}, lr={a.lr}, time-limit-s={a.time_limit_s}")
    if a.synthetic is not None and a.synthetic < 2:
        raise ConfigError(f"--synthetic needs >= 2 samples (train and validation), got {a.synthetic}")
    torch.set_num_threads(a.threads)
    torch.manual_seed(a.seed)
    data, source = _pick_data(a)
    if a.val_data:
        train, val = data, load_dex_dir(a.val_data)
        if val.taxonomies != train.taxonomies:
            raise ConfigError(f"--val-data {a.val_data} has taxonomies {val.taxonomies}, --data {train.taxonomies}")
        source += f"; validation {a.val_data} ({len(val)} samples)"
    else:
        train, val = split(data, a.val_fraction, a.seed)
    config = AhgConfig(size="full" if a.full else "small", per_taxonomy=not a.no_taxonomy, taxonomies=data.taxonomies,
                       quat_frame=a.quat_frame)
    model = build_ahg(config)
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    log = out.with_suffix(".history.jsonl")
    log.write_text("")
    steps_per_epoch = max(1, len(train) // a.batch_size)
    lr_step = max(1, a.epochs // 4)
    print(f"{source}: {len(train)} train, {len(val)} val; {config.size}, per_taxonomy={config.per_taxonomy}, "
          f"{sum(p.numel() for p in model.parameters())} params", flush=True)
    opt = torch.optim.Adam(model.parameters(), lr=a.lr)
    t0, epochs_done = time.perf_counter(), 0
    for epoch in range(a.epochs):
        lr = a.lr * 0.5 ** (epoch // lr_step)
        hist = []
        for chunk in range(0, steps_per_epoch, 25):  # check the time limit every 25 steps
            hist += train_steps(model, train, steps=min(25, steps_per_epoch - chunk), batch_size=a.batch_size, lr=lr,
                                seed=a.seed + 1000 * epoch + chunk, optimizer=opt, noise_m=a.noise_m)
            if time.perf_counter() - t0 > a.time_limit_s:
                break
        epochs_done = epoch + 1
        mean = {k: round(float(np.mean([h[k] for h in hist])), 4) for k in hist[0]}
        metrics = evaluate(model, val)
        rec = {"epoch": epochs_done, "lr": lr, "elapsed_s": round(time.perf_counter() - t0, 1), "train": mean,
               "val_all": metrics["all"]}
        with log.open("a") as f:
            f.write(json.dumps(rec) + "\n")
        print(json.dumps(rec), flush=True)
        if time.perf_counter() - t0 > a.time_limit_s:
            print(f"time limit {a.time_limit_s:.0f} s reached after epoch {epochs_done}", flush=True)
            break
    seconds = time.perf_counter() - t0
    metrics = evaluate(model, val)
    path = save_ahg(out, model, command=f"{command} {shlex.join(argv)}".strip(), data=source,
                    train_samples=len(train), val_samples=len(val), epochs=epochs_done, batch_size=a.batch_size,
                    lr=a.lr, train_seconds=round(seconds, 1), machine="2-core shared CPU VM, torch "
                    f"{a.threads} thread(s)", val_metrics=metrics)
    print(f"saved {path} ({path.stat().st_size / 1e6:.2f} MB) after {seconds:.0f} s; val {json.dumps(metrics)}", flush=True)
    return path


def main(argv: Sequence[str] | None = None, command: str = "python -m handoverkit.learning.ahg.train") -> int:
    """The command line; `command` is what the sidecar records as having been run (with argv)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    a = train_parser(prog=command).parse_args(argv)
    try:
        run(a, argv, command)
    except HandoverkitError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
