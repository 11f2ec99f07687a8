"""A small generative five-finger grasp planner in the spirit of the seed's DVGG comparison (002,
Table V; DVGG: Wei et al. 2022): a conditional VAE over hand configurations, conditioned on a
PointNet global feature of the partial cloud and the taxonomy. It has no point completion (DVGG's
first stage) and no refinement: it samples grasps, which the pipeline filters as AHG-Net's.

Frame. The data (`handoverkit-dex/1`, camera frame) and a pipeline's clouds (world frame) meet in
a view frame: origin the cloud's centroid, z from the camera to it, y the camera's "down" made
perpendicular (data: the camera's +y; world: -z, the cameras are level), x = y cross z.

Grasp vector (29): the tcp offset from the centroid / 0.1 m (3), the first two columns of the tcp
rotation (6; Gram-Schmidt back), the 20 joints. Score: exp(-|z|^2 / 2 / dim), samples near the
latent mode first. torch is imported only inside functions.

Training: `python -m handoverkit.grasping.dex_cvae runs/dex_sim_ahg/train OUT.pt --minutes 6`.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.errors import ConfigError, ObservationError
from handoverkit.grasping.dex_filter import DexGrasp
from handoverkit.grasping.dex_planner_base import DexGraspPlanner, PlannerContext

DEFAULT_WEIGHTS = Path(__file__).with_name("weights") / "dvgg-small.pt"
TAX_ORDER = ("parallel-extension", "pen-pinch", "palmar-pinch", "precision-sphere", "large-wrap")  # the data's
LATENT, FEATURE, GRASP = 8, 128, 29
OFFSET_SCALE_M = 0.1
SAMPLES_PER_TAXONOMY = 48


def view_frame(points: NDArray[np.float64], viewpoint: NDArray[np.float64], down: NDArray[np.float64]):
    """(centroid, R with the view frame's axes as columns) of a cloud seen from `viewpoint`."""
    c = points.mean(axis=0)
    z = c - viewpoint
    z /= max(float(np.linalg.norm(z)), 1e-9)
    y = down - (down @ z) * z
    y = y / np.linalg.norm(y) if np.linalg.norm(y) > 1e-6 else np.cross(z, np.eye(3)[int(np.argmin(np.abs(z)))])
    return c, np.stack([np.cross(y, z), y, z], axis=1)


def _quat_matrices(q: NDArray[np.float64]) -> NDArray[np.float64]:
    w, x, y, z = (q / np.linalg.norm(q, axis=-1, keepdims=True)).T
    return np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
                     2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                     2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1).reshape(-1, 3, 3)


def build_net() -> Any:
    import torch
    from torch import nn

    class Cvae(nn.Module):
        def __init__(self) -> None:
            super().__init__()
            self.point = nn.Sequential(nn.Linear(3, 64), nn.ReLU(), nn.Linear(64, FEATURE), nn.ReLU(),
                                       nn.Linear(FEATURE, FEATURE))
            self.enc = nn.Sequential(nn.Linear(FEATURE + 5 + GRASP, 256), nn.ReLU(), nn.Linear(256, 256), nn.ReLU(),
                                     nn.Linear(256, 2 * LATENT))
            self.dec = nn.Sequential(nn.Linear(FEATURE + 5 + LATENT, 256), nn.ReLU(), nn.Linear(256, 256), nn.ReLU(),
                                     nn.Linear(256, GRASP))

        def feature(self, pts: torch.Tensor) -> torch.Tensor:  # B x P x 3 -> B x F
            return self.point(pts).max(dim=1).values

        def decode(self, feat: torch.Tensor, tax: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
            return self.dec(torch.cat([feat, tax, z], dim=-1))

    return Cvae()


def load_training_data(folder: Path, max_grasps: int = 300_000, seed: int = 0):
    """View-frame clouds (C x 256 x 3) and per positive grasp: cloud index, taxonomy, 29-vector."""
    rng = np.random.default_rng(seed)
    clouds: list[NDArray[np.float64]] = []
    index: list[NDArray[np.int64]] = []
    tax: list[NDArray[np.int64]] = []
    vec: list[NDArray[np.float64]] = []
    for shard in sorted(folder.glob("shard_*.npz")):
        z = np.load(shard)
        pts, nrm, ok = z["points"].astype(float), z["normals"].astype(float), z["graspable"]
        for s in range(len(pts)):
            c, R = view_frame(pts[s], np.zeros(3), np.array([0.0, 1.0, 0.0]))
            p_i, t_i = np.nonzero(ok[s])
            if len(p_i) == 0:
                continue
            tcp = pts[s][p_i] - z["depth_m"][s][p_i, t_i, None] * nrm[s][p_i]
            rot = np.einsum("ji,njk->nik", R, _quat_matrices(z["quat_wxyz"][s][p_i, t_i].astype(float)))
            v = np.concatenate([(tcp - c) @ R / OFFSET_SCALE_M, rot[:, :, 0], rot[:, :, 1],
                                z["joints_rad"][s][p_i, t_i].astype(float)], axis=1)
            index.append(np.full(len(v), len(clouds)))
            tax.append(t_i)
            vec.append(v)
            clouds.append((pts[s] - c) @ R)
    if not clouds:
        raise ConfigError(f"no graspable samples in {folder} (a handoverkit-dex/1 folder)")
    idx, tx, vv = np.concatenate(index), np.concatenate(tax), np.concatenate(vec)
    keep = rng.permutation(len(idx))[:max_grasps]
    return np.stack(clouds).astype(np.float32), idx[keep], tx[keep], vv[keep].astype(np.float32)


def train(data: Path, out: Path, *, minutes: float = 6.0, beta: float = 0.01, seed: int = 0) -> dict[str, Any]:
    import torch

    torch.set_num_threads(1)
    torch.manual_seed(seed)
    t0 = time.time()
    clouds, idx, tax, vec = load_training_data(data, seed=seed)
    net = build_net()
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    rng = np.random.default_rng(seed)
    cl, vt = torch.from_numpy(clouds), torch.from_numpy(vec)
    eye = torch.eye(5)
    steps, history = 0, []
    while time.time() - t0 < minutes * 60:
        b = rng.integers(0, len(idx), 128)
        feat = net.feature(cl[idx[b]])
        t, x = eye[tax[b]], vt[b]
        mu, logvar = net.enc(torch.cat([feat, t, x], dim=-1)).chunk(2, dim=-1)
        z = mu + torch.randn_like(mu) * (0.5 * logvar).exp()
        recon = ((net.decode(feat, t, z) - x) ** 2).mean()
        kl = (-0.5 * (1 + logvar - mu**2 - logvar.exp()).sum(-1)).mean()
        loss = recon + beta * kl
        opt.zero_grad()
        loss.backward()
        opt.step()
        steps += 1
        if steps % 200 == 0:
            history.append({"step": steps, "recon": round(recon.item(), 5), "kl": round(kl.item(), 4)})
    out.parent.mkdir(parents=True, exist_ok=True)
    torch.save({k: v.half() for k, v in net.state_dict().items()}, out)
    meta = {"data": str(data), "clouds": len(clouds), "grasps": len(idx), "steps": steps, "minutes": minutes,
            "beta": beta, "wall_s": round(time.time() - t0, 1), "last": history[-1:] if history else []}
    Path(f"{out}.json").write_text(json.dumps(meta, indent=2))
    return meta


class CvaeDexPlanner(DexGraspPlanner):
    name = "cvae"

    def __init__(self, context: PlannerContext) -> None:
        self.path = Path(context.planner_weights) if context.planner_weights else DEFAULT_WEIGHTS
        if not self.path.is_file():
            raise ConfigError(f"cvae planner weights {self.path} not found; train them with "
                              "`python -m handoverkit.grasping.dex_cvae DATA OUT.pt`")
        self.taxonomies = {t.name for t in context.taxonomies} or set(TAX_ORDER)
        self.net: Any = None

    def prepare(self) -> None:
        if self.net is None:
            import torch

            torch.set_num_threads(1)
            self.net = build_net()
            self.net.load_state_dict({k: v.float() for k, v in torch.load(self.path, weights_only=True).items()})
            self.net.eval()

    def propose(self, points_m: NDArray[np.float64], *, viewpoint_m: NDArray[np.float64],
                toward_robot: NDArray[np.float64]) -> list[DexGrasp]:
        import torch

        pts = np.asarray(points_m, float)
        if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 16:
            raise ObservationError(f"the cvae planner needs at least 16 object points (N x 3), got shape {pts.shape}")
        self.prepare()
        c, R = view_frame(pts, np.asarray(viewpoint_m, float), np.array([0.0, 0.0, -1.0]))
        local = (pts[np.linspace(0, len(pts) - 1, min(len(pts), 256)).astype(np.int64)] - c) @ R
        taxes = [k for k, name in enumerate(TAX_ORDER) if name in self.taxonomies]
        n = SAMPLES_PER_TAXONOMY
        gen = torch.Generator().manual_seed(0)
        with torch.no_grad():
            feat = self.net.feature(torch.from_numpy(local.astype(np.float32))[None]).expand(n * len(taxes), -1)
            tax = torch.eye(5)[torch.tensor(np.repeat(taxes, n))]
            z = torch.randn(n * len(taxes), LATENT, generator=gen)
            x = self.net.decode(feat, tax, z).numpy().astype(float)
        out = []
        for k in range(len(x)):
            a = x[k, 3:6] / max(float(np.linalg.norm(x[k, 3:6])), 1e-9)
            b = x[k, 6:9] - (x[k, 6:9] @ a) * a
            b /= max(float(np.linalg.norm(b)), 1e-9)
            rot = R @ np.stack([a, b, np.cross(a, b)], axis=1)
            tcp = c + R @ (x[k, :3] * OFFSET_SCALE_M)
            near = pts[int(np.argmin(np.linalg.norm(pts - tcp, axis=1)))]
            out.append(DexGrasp(taxonomy=TAX_ORDER[taxes[k // n]], score=float(np.exp(-0.5 * float(z[k] @ z[k]) / LATENT)),
                                position_m=tcp, rotation=rot, joints_rad=x[k, 9:], point_m=near))
        return sorted(out, key=lambda g: -g.score)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m handoverkit.grasping.dex_cvae")
    p.add_argument("data", help="a handoverkit-dex/1 folder (camera frame), e.g. runs/dex_sim_ahg/train")
    p.add_argument("out", nargs="?", default=str(DEFAULT_WEIGHTS))
    p.add_argument("--minutes", type=float, default=6.0)
    args = p.parse_args(argv)
    print(json.dumps(train(Path(args.data), Path(args.out), minutes=args.minutes), indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

__all__ = ["DEFAULT_WEIGHTS", "CvaeDexPlanner", "build_net", "load_training_data", "main", "train", "view_frame"]
