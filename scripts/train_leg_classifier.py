"""Train the shipped leg classifier (src/handoverkit/perception/weights/leg_classifier.json) on simulated
scans only, and write its sidecar (leg_classifier.meta.json: the command, the data, the metrics).

    OMP_NUM_THREADS=1 .venv/bin/python scripts/train_leg_classifier.py

Defaults reproduce the shipped file: 1200 training scenes (seed 1), 300 validation scenes (seed 2),
4 scans each (handoverkit.learning.leg_classifier); the P(leg) threshold is the one with the best F1
on the validation scenes. No real data is read.
"""
from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np

from handoverkit.learning.leg_classifier import (
    SimScanConfig,
    best_threshold,
    binary_metrics,
    fit_gbdt,
    simulated_segments,
)
from handoverkit.perception.leg_model import LegClassifier

WEIGHTS = Path(__file__).resolve().parents[1] / "src/handoverkit/perception/weights/leg_classifier.json"


def _rounded(doc: dict) -> dict:
    # 6 significant digits keep the file small; the trees' decisions do not change at that precision.
    for t in doc["trees"]:
        t["threshold"] = [float(f"{v:.6g}") for v in t["threshold"]]
        t["value"] = [float(f"{v:.6g}") for v in t["value"]]
    doc["base_score"] = float(f"{doc['base_score']:.6g}")
    return doc


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--train-scenes", type=int, default=1200)
    ap.add_argument("--val-scenes", type=int, default=300)
    ap.add_argument("--train-seed", type=int, default=1)
    ap.add_argument("--val-seed", type=int, default=2)
    ap.add_argument("--trees", type=int, default=150)
    ap.add_argument("--depth", type=int, default=3)
    ap.add_argument("--out", type=Path, default=WEIGHTS)
    args = ap.parse_args(argv)
    sim = SimScanConfig()
    t0 = time.perf_counter()
    X, y, _ = simulated_segments(args.train_scenes, args.train_seed, sim)
    Xv, yv, _ = simulated_segments(args.val_scenes, args.val_seed, sim)
    t1 = time.perf_counter()
    doc = _rounded(fit_gbdt(X, y, n_trees=args.trees, depth=args.depth))
    t2 = time.perf_counter()
    pv = LegClassifier(doc).proba(Xv)
    doc["threshold"] = best_threshold(yv, pv)
    clf = LegClassifier(doc)
    metrics = {"train": binary_metrics(y, clf.proba(X), clf.threshold), "val": binary_metrics(yv, pv, clf.threshold)}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(doc, separators=(",", ":")))
    meta = {
        "command": "OMP_NUM_THREADS=1 .venv/bin/python scripts/train_leg_classifier.py " + " ".join(sys.argv[1:] if argv is None else argv),
        "data": {"source": "simulated scans only (handoverkit.learning.leg_classifier.simulated_segments)",
                 "train": {"scenes": args.train_scenes, "seed": args.train_seed, "segments": int(len(y)),
                           "legs": int(y.sum())},
                 "val": {"scenes": args.val_scenes, "seed": args.val_seed, "segments": int(len(yv)),
                         "legs": int(yv.sum())},
                 "sim": {k: v for k, v in vars(sim).items()}},
        "model": {"kind": "gradient-boosted trees, logistic loss", "trees": args.trees, "depth": args.depth,
                  "threshold": clf.threshold, "threshold_rule": "best F1 on the simulated validation scenes"},
        "metrics": metrics,
        "time_s": {"data": round(t1 - t0, 1), "fit": round(t2 - t1, 1)},
        "machine": f"{platform.machine()}, {platform.processor() or 'cpu'}, numpy {np.__version__}",
    }
    args.out.with_suffix(".meta.json").write_text(json.dumps(meta, indent=1) + "\n")
    print(json.dumps({"threshold": clf.threshold, **metrics["val"]}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
