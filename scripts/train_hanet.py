"""Remake the shipped HANet weights (src/handoverkit/learning/hanet/weights/): fed-hanet (FedAvg in
Flower's simulation, the three sites as clients), fed-hanet-depth (the same, depth stream only) and
central-hanet (the union of the sites), all with the cpu backbone; each sidecar names this command,
its schedule, its time and its grasp-point success per test set.

    .venv/bin/python scripts/train_hanet.py                       # shortened: FL 2E x 3R, centralised 6
    .venv/bin/python scripts/train_hanet.py --rounds 4 --local-epochs 5 --central-epochs 20   # as shipped
    .venv/bin/python scripts/train_hanet.py --schedule 5Ex10R --central-epochs 50   # the seed's
    .venv/bin/python scripts/train_hanet.py --schedule 10Ex5R --only fed
    .venv/bin/python scripts/train_hanet.py --finetune-orders --only none          # the six orders
    .venv/bin/python scripts/train_hanet.py --depth-mode central                   # depth-only, centralised
    .venv/bin/python scripts/train_hanet.py --rgb-encoder efficientnet-lite0 --only fed,central \
        --work runs/hanet_train_lite0 --weights-dir runs/hanet_train_lite0/weights   # frozen ImageNet colour encoder

Data: office, medbed, multiview and the four test sets, each the first complete folder under
runs/hanet_data and runs/hanet_data_small (bench.experiments.fed.site_dir), or --sites / --tests.
"""
from __future__ import annotations

import argparse
import itertools
import shlex
import sys
import time
from pathlib import Path

import torch

from handoverkit.bench.experiments.fed import SITES, TESTS, site_dir
from handoverkit.learning.hanet.dataset import load_site
from handoverkit.learning.hanet.federated.simulate import run_simulation
from handoverkit.learning.hanet.model import BACKBONES, RGB_ENCODERS, HANetConfig, load_hanet, save_hanet
from handoverkit.learning.hanet.predict import SHIPPED_WEIGHTS, WEIGHTS_DIR
from handoverkit.learning.hanet.train import TrainConfig, evaluate, train_centralised, train_sequential

SCHEDULES = {"short": (2, 3), "5Ex10R": (5, 10), "10Ex5R": (10, 5)}  # local epochs, rounds


def _ship(name: str, trained: Path, tests: list[Path], command: str, seconds: float, **extra: object) -> None:
    model = load_hanet(trained)
    success = {t.name: round(evaluate(model, load_site(t)).success, 4) for t in tests}
    path = save_hanet(Path(a.weights_dir) / SHIPPED_WEIGHTS[name], model, name=name, command=command,
                      train_seconds=round(seconds, 1),
                      machine="2-core shared CPU VM; torch 1 thread per process (Flower's Ray runs 2 clients at once)",
                      success_per_test_set=success, test_sets=[str(t) for t in tests], **extra)
    print(f"{name}: {path} ({path.stat().st_size / 1e6:.2f} MB, {seconds:.0f} s) success {success}", flush=True)


ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--schedule", choices=sorted(SCHEDULES), default="short",
                help="FL local epochs x rounds: short = 2E x 3R (shipped), 5Ex10R and 10Ex5R the seed's")
ap.add_argument("--rounds", type=int, help="override the schedule's FL rounds")
ap.add_argument("--local-epochs", type=int, help="override the schedule's local epochs per round")
ap.add_argument("--central-epochs", type=int, default=6, help="centralised epochs (seed 50; default 6)")
ap.add_argument("--only", default="fed,fed-depth,central", help="which shipped models to make (or 'none')")
ap.add_argument("--depth-mode", choices=("fed", "central"), default="fed",
                help="fed-hanet-depth by FedAvg (the seed's Fed-HANet-Depth) or centralised")
ap.add_argument("--finetune-orders", action="store_true",
                help="also train the six fine-tuning orders (each site --finetune-epochs, into --work)")
ap.add_argument("--finetune-epochs", type=int, default=2)
ap.add_argument("--sites", default="", help="comma-separated client folders (default office, medbed, multiview)")
ap.add_argument("--tests", default="", help="comma-separated test folders (default the four test sets)")
ap.add_argument("--work", default="runs/hanet_train", help="training runs and their histories")
ap.add_argument("--weights-dir", default=str(WEIGHTS_DIR))
ap.add_argument("--seed", type=int, default=0)
ap.add_argument("--rgb-encoder", choices=RGB_ENCODERS, default="resnet",
                help="colour stream of fed-hanet and central-hanet: resnet (from scratch) or efficientnet-lite0 "
                     "(frozen ImageNet blocks 0-4 and a trained projection; -s16: blocks 0-10, stride 16, upsampled)")
ap.add_argument("--augment", action="store_true",
                help="train on samples mirrored and rolled by 45-degree steps (default: as rendered, as the seed)")
ap.add_argument("--backbone", choices=sorted(BACKBONES), default="cpu",
                help="HANet backbone of every model: cpu (the default), light, or resnet101 (the seed's)")
a = ap.parse_args()
torch.set_num_threads(1)
command = " ".join([".venv/bin/python scripts/train_hanet.py", *(shlex.quote(x) for x in sys.argv[1:])])
sites = [Path(s) for s in a.sites.split(",") if s] or [site_dir(s) for s in SITES]
tests = [Path(t) for t in a.tests.split(",") if t] or [site_dir(t) for t in TESTS]
epochs, rounds = SCHEDULES[a.schedule]
epochs, rounds = a.local_epochs or epochs, a.rounds or rounds
work = Path(a.work)
only = set(a.only.split(","))
print(f"sites {[str(s) for s in sites]}, tests {[t.name for t in tests]}, FL {epochs}E x {rounds}R, "
      f"centralised {a.central_epochs} epochs", flush=True)
rgb = {"rgb-encoder": a.rgb_encoder, "augment": a.augment}
fl = {"backbone": a.backbone, "augment": a.augment, "schedule": f"{epochs}E x {rounds}R",
      "trained_on": [str(s) for s in sites]}
if "fed" in only:
    t0 = time.perf_counter()
    run_simulation(sites=sites, tests=tests, out=work / "fed", rounds=rounds, local_epochs=epochs,
                   extra={"backbone": a.backbone, **rgb}, timeout_s=3600.0)
    _ship("fed-hanet", work / "fed" / "hanet.pt", tests, command, time.perf_counter() - t0, **fl)
if "fed-depth" in only:
    t0 = time.perf_counter()
    if a.depth_mode == "fed":
        run_simulation(sites=sites, tests=tests, out=work / "fed_depth", rounds=rounds, local_epochs=epochs,
                       extra={"backbone": a.backbone, "depth-only": True, "augment": a.augment}, timeout_s=3600.0)
        trained = work / "fed_depth" / "hanet.pt"
    else:
        trained = train_centralised(sites, tests, work / "central_depth",
                                    model_config=HANetConfig(backbone=a.backbone, depth_only=True),
                                    train_config=TrainConfig(epochs=a.central_epochs, seed=a.seed,
                                                             augment=a.augment))
    _ship("fed-hanet-depth", trained, tests, command, time.perf_counter() - t0, depth_mode=a.depth_mode, **fl)
if "central" in only:
    t0 = time.perf_counter()
    trained = train_centralised(sites, tests, work / "central",
                                model_config=HANetConfig(backbone=a.backbone, rgb_encoder=a.rgb_encoder),
                                train_config=TrainConfig(epochs=a.central_epochs, seed=a.seed,
                                                         augment=a.augment))
    _ship("central-hanet", trained, tests, command, time.perf_counter() - t0, backbone=a.backbone,
          augment=a.augment,
          epochs=a.central_epochs, trained_on=[str(s) for s in sites])
if a.finetune_orders:
    for order in itertools.permutations((1, 2, 3)):
        name = "finetune-" + "-".join(map(str, order))
        train_sequential([sites[i - 1] for i in order], tests, work / name, model_config=HANetConfig(backbone=a.backbone),
                         train_config=TrainConfig(epochs=a.finetune_epochs, seed=a.seed,
                                                  augment=a.augment), label=name)
        print(f"{name}: {work / name / 'history.jsonl'}", flush=True)
