"""`handoverkit evaluate affordance DIR [--weights W] [--out OUT]`: the affordance segmenter on a
folder of your own labelled images (UMD's layout: `<id>_rgb.jpg`, `<id>_label_rank.npy`, optional
`<id>_depth.png`; see `handoverkit.learning.affordance_eval`).

Prints F1 and the weighted F-measure per affordance and their means, and with --out writes
`summary.json` (figures, per-image rows, skipped samples) and one picture per image: the image,
the true labels and the prediction side by side. Exit codes: 0 done, 2 bad input (no folder, no
labelled image in it, unusable weights). A sample that cannot be read is listed and skipped.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from handoverkit.cli.affordance_cmd import add_geometry_options, geometry_option
from handoverkit.cli.messages import fail
from handoverkit.core.affordance import UMD_AFFORDANCES
from handoverkit.core.errors import HandoverkitError


def comparison_picture(rgb: np.ndarray, truth: np.ndarray, pred: np.ndarray) -> np.ndarray:
    """Image | true labels | predicted labels, each over the image, with the legend below."""
    import cv2

    from handoverkit.cli.affordance_cmd import PALETTE

    h, w = truth.shape
    scale = max(1.0, 200 / max(h, w))
    size = (int(round(w * scale)), int(round(h * scale)))
    tiles = []
    for labels, title in ((np.zeros_like(truth), "image"), (truth, "truth"), (pred, "prediction")):
        img = rgb.astype(np.float32)
        fg = labels > 0
        img[fg] = 0.35 * img[fg] + 0.65 * PALETTE[labels[fg]]
        tile = cv2.resize(img.astype(np.uint8), size, interpolation=cv2.INTER_NEAREST)
        cv2.putText(tile, title, (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 1, cv2.LINE_AA)
        tiles.append(tile)
    row = np.hstack(tiles)
    legend = np.full((22 * 2 + 4, row.shape[1], 3), 255, np.uint8)
    for k, name in enumerate(UMD_AFFORDANCES[1:], start=1):
        x, y = 4 + ((k - 1) % 4) * max(1, row.shape[1] // 4), 4 + ((k - 1) // 4) * 22
        cv2.rectangle(legend, (x, y), (x + 12, y + 12), tuple(int(c) for c in PALETTE[k]), -1)
        cv2.putText(legend, name, (x + 16, y + 11), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1, cv2.LINE_AA)
    return np.vstack([row, legend])


def cmd_evaluate_affordance(args: argparse.Namespace) -> int:
    from handoverkit.bench.visuals import save_png
    from handoverkit.learning.affordance_eval import evaluate_folder
    from handoverkit.perception.affordance_segmenter import AffordanceSegmenter

    out = Path(args.out) if args.out else None

    def picture(sample, rgb, truth, pred) -> None:
        if out is not None:
            save_png(out / "images" / f"{sample.name.replace('/', '__')}.png", comparison_picture(rgb, truth, pred))

    try:
        segmenter = AffordanceSegmenter(args.weights, threads=args.threads, mirror=not args.no_mirror,
                                        geometry=geometry_option(args))
        result = evaluate_folder(args.folder, segmenter, on_image=picture,
                                 progress=lambda m: print(f"\r{m[:70]:70s}", end="", file=sys.stderr, flush=True))
    except HandoverkitError as exc:
        print(file=sys.stderr)
        return fail(str(exc))
    print(file=sys.stderr)
    s = result["summary"]
    shapes = "off" if segmenter.geometry is None else f"on, focal {segmenter.geometry.focal_px:g} px"
    print(f"weights {segmenter.weights.name} ({segmenter.config.encoder}); parts named by shape in depth: {shapes}; "
          f"{s['images']} images, {s['skipped']} skipped")
    print(f"{'affordance':12s} {'F1':>6s} {'Fw':>6s}")
    for name in UMD_AFFORDANCES[1:]:
        if f"f1_{name}" in s:
            print(f"{name:12s} {s[f'f1_{name}']:6.3f} {s[f'fwb_{name}']:6.3f}")
    print(f"{'mean':12s} {s['mean_f1']:6.3f} {s['mean_fwb']:6.3f}")
    for problem in result["problems"]:
        print(f"skipped: {problem}", file=sys.stderr)
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        (out / "summary.json").write_text(json.dumps({"weights": str(segmenter.weights), "folder": str(args.folder),
                                                       **result}, indent=2))
        print(f"wrote {out / 'summary.json'} and {s['images']} pictures under {out / 'images'}")
    return 0


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("affordance", help="the affordance segmenter on a folder of labelled images (UMD layout)")
    p.add_argument("folder", metavar="DIR", help="folder (searched recursively) of <id>_rgb.jpg|png with "
                                                 "<id>_label_rank.npy, <id>_label.npy or <id>_label.png beside each")
    p.add_argument("--weights", help="affordance weights (.pt with its .json; default: the shipped default)")
    p.add_argument("--out", metavar="OUT", help="write summary.json and a picture per image here")
    p.add_argument("--threads", type=int, default=2, help="CPU threads for the network (default 2)")
    p.add_argument("--no-mirror", action="store_true",
                   help="segment the image only (default: also its mirror image, the probabilities averaged)")
    add_geometry_options(p)
    p.set_defaults(func=cmd_evaluate_affordance)


__all__ = ["add_parser", "cmd_evaluate_affordance", "comparison_picture"]
