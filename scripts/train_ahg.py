"""Remake the shipped AHG-Net weights (src/handoverkit/learning/ahg/weights/NAME.pt and its .pt.json
sidecar: the command, the data, the training time and the validation metrics).

    .venv/bin/python scripts/train_ahg.py                    # ahg-small: synthetic labels (13 min + 1-4 min data)
    .venv/bin/python scripts/train_ahg.py --preset sim       # ahg-sim: the simulator's hold-tested grasps
    .venv/bin/python scripts/train_ahg.py --preset noise     # ahg-small-noise: ahg-small's data, points jittered 2 mm
    .venv/bin/python scripts/train_ahg.py --preset sim200    # ahg-sim200: the seed-sized data set (200 objects, 5000 scenes)
    .venv/bin/python scripts/train_ahg.py --epochs 4 --out runs/ahg/try.pt     # any train option passes on
    .venv/bin/python scripts/train_ahg.py --full --out runs/ahg/full.pt       # the seed-sized net

small (default): runs/dex_data (handoverkit-dex/1) when it holds >= 200 samples, else 2000 synthetic
samples, each in a random frame as a camera sees held objects (handoverkit.learning.ahg.synthetic
with rotate, written to runs/ahg_synth_rot).

sim: the simulator's data (docs/dexterous_data.md), made when absent (about 30 core-minutes):
`handoverkit dataset dexterous --objects 100 --views 5 --points 16 --depths 0.02 --rotations 2
--out runs/dex_sim_data/train`, exported to handoverkit-dex/1 camera-frame samples
(`learning/dex_data/export.py`): objects 0-89 to runs/dex_sim_ahg/train, 90-99 to
runs/dex_sim_ahg/val (validation on objects never trained on; `experiment dex-sim` evaluates the
same ones as its validation split). Both: the orientation head relative to each point's approach
frame (--quat-frame normal).

sim200: the same settings at the seed's scale (issue: >= 200 training objects, >= 5000 scenes): 220
objects x 25 scenes (about 60 core-minutes), `handoverkit dataset dexterous --objects 220 --views 25
--points 16 --depths 0.02 --rotations 2 --out runs/dex_data_220/train`; objects 0-199 (5000 scenes,
20,000 partial clouds) train, 200-219 validate; 2 torch threads for 40 minutes.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

from handoverkit.learning.ahg.dataset import read_dex_manifest
from handoverkit.learning.ahg.predict import WEIGHTS_DIR
from handoverkit.learning.ahg.train import MIN_REAL_SAMPLES, main

REAL = Path("runs/dex_data")
SIM_RAW, SIM = Path("runs/dex_sim_data/train"), Path("runs/dex_sim_ahg")
SIM_OBJECTS, SIM_TRAIN_OBJECTS = 100, 90


def _weights(name: str) -> str:
    out = WEIGHTS_DIR / f"{name}.pt"
    return str(out.relative_to(Path.cwd()) if out.is_relative_to(Path.cwd()) else out)  # a portable command line


def default_args(name: str = "ahg-small") -> list[str]:
    try:
        real = read_dex_manifest(REAL)["count"] >= MIN_REAL_SAMPLES
    except Exception:  # absent or not (yet) in the format: fall back, as the docstring says
        real = False
    data = ["--data", str(REAL)] if real else ["--synthetic", "2000", "--synthetic-rotate", "--synthetic-dir",
                                               "runs/ahg_synth_rot"]
    return [*data, "--quat-frame", "normal", "--epochs", "30", "--time-limit-s", "780", "--out", _weights(name)]


@dataclass(frozen=True)
class SimPreset:
    raw: Path  # the generator's shards
    exported: Path  # handoverkit-dex/1 samples, train/ and val/
    objects: int
    train_objects: int
    views: int
    weights: str
    extra: tuple[str, ...]


SIM_PRESETS = {
    "sim": SimPreset(SIM_RAW, SIM, SIM_OBJECTS, SIM_TRAIN_OBJECTS, 5, "ahg-sim",
                     ("--epochs", "40", "--time-limit-s", "840")),
    "sim200": SimPreset(Path("runs/dex_data_220/train"), Path("runs/dex_sim200_ahg"), 220, 200, 25, "ahg-sim200",
                        ("--epochs", "40", "--time-limit-s", "2400", "--threads", "2")),
}


def sim_args(preset: SimPreset) -> list[str]:
    """Make (if absent) and export the simulator's data set; the training options of the preset."""
    from handoverkit.learning.dex_data.annotate import AnnotationConfig
    from handoverkit.learning.dex_data.export import export_ahg
    from handoverkit.learning.dex_data.generate import DexDataConfig, generate

    cfg = DexDataConfig(objects=preset.objects, views=preset.views,
                        annotation=AnnotationConfig(points=16, depths_m=(0.02,), rotations=2))
    generate(preset.raw, cfg)  # resumable: keeps every shard already there
    for part, objects in (("train", range(preset.train_objects)), ("val", range(preset.train_objects, preset.objects))):
        if not (preset.exported / part / "manifest.json").is_file():
            export_ahg(preset.raw, preset.exported / part, objects=list(objects))
    return ["--data", str(preset.exported / "train"), "--val-data", str(preset.exported / "val"), "--quat-frame",
            "normal", *preset.extra, "--out", _weights(preset.weights)]


if __name__ == "__main__":
    extra = sys.argv[1:]
    preset = "small"
    if "--preset" in extra:
        i = extra.index("--preset")
        preset = extra[i + 1] if i + 1 < len(extra) else ""
        del extra[i:i + 2]
    if preset not in ("small", "noise", *SIM_PRESETS):
        sys.exit(f"error: --preset {preset!r}; accepted: small, noise, {', '.join(SIM_PRESETS)}")
    if preset in SIM_PRESETS:
        args = sim_args(SIM_PRESETS[preset])
    elif preset == "noise":  # the seed's "w. noise": 2 mm, about the Azure Kinect model's depth noise at 1 m
        args = default_args("ahg-small-noise") + ["--noise-m", "0.002"]
    else:
        args = default_args()
    # later options win in argparse, so the caller's --epochs / --out / --data override the defaults
    sys.exit(main(args + extra, command=f"scripts/train_ahg.py --preset {preset}"))
