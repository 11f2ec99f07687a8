"""Median AHG-Net inference time for one 256-point cloud, small (shipped) and full (the seed's
PointNet++ widths); the issue's target is <= 20 ms on 2 CPU threads, seed 002 Tab. III: 0.12 s for
the AHG-Net module on an RTX 2070 (overhead included). Prints the figures and the ratios.

    .venv/bin/python scripts/measure_ahg_speed.py [--threads 2] [--reps 31] [--sizes small,full]

Timed: `predict.predict_grasps` with given normals (tensor conversion, the net under
torch.inference_mode, sorting the candidates) and, separately, the net's forward alone; with
--estimate-normals also the normal estimation. Untrained weights (speed does not depend on them).
On a shared CPU the times are upper bounds.

OpenMP wait policy: this sets OMP_WAIT_POLICY=PASSIVE unless the environment sets it (it must be
set before torch loads). With libgomp's default active spinning, 2 threads on a 2-core VM that
other processes also use took 45-760 ms a cloud instead of 6-10 ms: each parallel region waits
for a descheduled spinning peer. `OMP_WAIT_POLICY=ACTIVE python scripts/measure_ahg_speed.py`
shows it.
"""
from __future__ import annotations

import os

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import argparse  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import torch  # noqa: E402

from handoverkit.learning.ahg.model import AhgConfig, build_ahg  # noqa: E402
from handoverkit.learning.ahg.predict import predict_grasps  # noqa: E402

SEED_NET_S = 0.12
TARGET_S = 0.020


def _median_s(fn, reps: int) -> float:
    fn()  # warm-up: allocations, kernel selection
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threads", type=int, default=2, help="torch threads (default 2: the VM's cores)")
    ap.add_argument("--reps", type=int, default=31)
    ap.add_argument("--sizes", default="small,full")
    ap.add_argument("--estimate-normals", action="store_true")
    ap.add_argument("--quat-frame", default="normal", help="normal (as shipped) or cloud (the seed's head)")
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    rng = np.random.default_rng(0)
    v = rng.normal(size=(256, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    pts, nrm = 0.04 * v, v
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"torch {torch.__version__}, {a.threads} threads (OMP_WAIT_POLICY={os.environ['OMP_WAIT_POLICY']}), "
          f"256 points, median of {a.reps}; "
          f"load average {load:.1f} on {os.cpu_count()} cores", flush=True)
    for size in a.sizes.split(","):
        model = build_ahg(AhgConfig(size=size, quat_frame=a.quat_frame)).eval()
        params = sum(p.numel() for p in model.parameters()) / 1e6
        x, n = torch.from_numpy(pts[None].astype(np.float32)), torch.from_numpy(nrm[None].astype(np.float32))

        def net(model=model, x=x, n=n) -> None:
            with torch.inference_mode():
                model(x, n)

        t_net = _median_s(net, a.reps)
        t_pred = _median_s(lambda model=model: predict_grasps(model, pts, None if a.estimate_normals else nrm), a.reps)
        print(f"{size:6s} {params:5.2f} M params  net {1000 * t_net:6.1f} ms  predict_grasps {1000 * t_pred:6.1f} ms "
              f"({t_pred / SEED_NET_S:5.3f} x seed's 120 ms on an RTX 2070; target 20 ms: "
              f"{'met' if t_pred <= TARGET_S else 'missed'})", flush=True)


if __name__ == "__main__":
    main()
