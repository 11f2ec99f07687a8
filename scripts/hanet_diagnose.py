"""Where a HANet's grasp-point success is lost, per data folder (handoverkit-hanet/1).

    .venv/bin/python scripts/hanet_diagnose.py --data runs/hanet_data/test-rotated,runs/hanet_data/office
    .venv/bin/python scripts/hanet_diagnose.py --model fed-hanet --data runs/hanet_data/test-rotated

Without --model: the ceiling a net's output grid sets. The labels themselves, averaged over
stride x stride cells and upsampled bilinearly as HANet's head is, scored like a net (does the best
(theta, pixel) fall on a good pixel?): what a perfect net of that output stride would reach.
With --model (a shipped name or a .pt): each scored image's best pick sorted into a hit, the right
pixel at another orientation, within 3 px or 8 px of a good pixel of its orientation, or farther.
"""
from __future__ import annotations

import argparse
import sys

import numpy as np
import torch
from torch.nn import functional as F

from handoverkit.core.errors import ConfigError
from handoverkit.learning.hanet.dataset import load_site
from handoverkit.learning.hanet.model import graspable_logits, preprocess


def ceiling(labels: np.ndarray, strides: tuple[int, ...] = (1, 2, 4, 8)) -> dict[int, float]:
    lab = torch.from_numpy(labels.astype(np.int64))
    good = (lab == 1).float()
    n, t, h, w = good.shape
    has = good.flatten(1).any(1)
    out = {}
    for s in strides:
        g = good.view(n * t, 1, h, w)
        if s > 1:
            g = F.interpolate(F.avg_pool2d(g, s), size=(h, w), mode="bilinear", align_corners=False)
        best = g.view(n, -1).argmax(1)
        hit = lab.flatten(1).gather(1, best[:, None])[:, 0] == 1
        out[s] = float((hit & has).sum()) / max(int(has.sum()), 1)
    return out


@torch.no_grad()
def misses(model: torch.nn.Module, rgb: np.ndarray, depth_m: np.ndarray, labels: np.ndarray) -> dict[str, int]:
    kinds = {"hit": 0, "other orientation": 0, "within 3 px": 0, "within 8 px": 0, "farther": 0}
    for start in range(0, len(rgb), 16):
        sl = slice(start, start + 16)
        x_rgb, x_depth = preprocess(torch.from_numpy(rgb[sl]), torch.from_numpy(depth_m[sl].astype(np.float32)))
        z = graspable_logits(model(x_rgb, x_depth))
        for zi, lab in zip(z, labels[sl]):
            if not (lab == 1).any():
                continue
            t, v, u = np.unravel_index(int(zi.argmax()), tuple(zi.shape))
            if lab[t, v, u] == 1:
                kinds["hit"] += 1
            elif (lab[:, v, u] == 1).any():
                kinds["other orientation"] += 1
            else:
                g = np.argwhere(lab[t] == 1)
                dist = float(np.sqrt(((g - [v, u]) ** 2).sum(1)).min()) if len(g) else np.inf
                kinds["within 3 px" if dist <= 3 else "within 8 px" if dist <= 8 else "farther"] += 1
    return kinds


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", required=True, help="comma-separated data folders")
    ap.add_argument("--model", help="a shipped HANet name or a .pt with its sidecar")
    a = ap.parse_args()
    torch.set_num_threads(1)
    try:
        model = None
        if a.model:
            from handoverkit.learning.hanet.predict import load_model

            model = load_model(a.model)
        for folder in [f for f in a.data.split(",") if f]:
            site = load_site(folder)
            scored = int((site.labels == 1).reshape(len(site), -1).any(1).sum())
            line = f"{folder} ({scored} scored images): "
            if model is None:
                line += "ceiling by output stride " + ", ".join(
                    f"{s}: {100 * v:.1f} %" for s, v in ceiling(site.labels).items())
            else:
                line += ", ".join(f"{k} {v}" for k, v in misses(model, site.rgb, site.depth_m, site.labels).items())
            print(line, flush=True)
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
