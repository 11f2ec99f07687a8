"""AHG-Net (seed 002 Sec. IV, Fig. 3): a PointNet++ segmentation backbone on a 256-point partial
cloud and three per-point, per-taxonomy submodules: graspable (2 classes), hand pose (approach
depth along the normal and orientation quaternion) and the 20 hand joints.

Sizes: `small` (default) is narrower for 2 CPU cores; `full` has the PointNet++ SSG segmentation
widths (64-64-128, 128-128-256, 256-512-1024; FP 256-256, 256-128, 128-128-128), which the seed
names without giving its layers. `per_taxonomy=False` is the ablation "w/o taxonomy": one head set
for every taxonomy. torch is imported at module level: import this module only to build a net.
"""
from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

import torch
from torch import nn
from torch.nn import functional as F

from handoverkit.core.errors import ConfigError
from handoverkit.learning.ahg.dataset import NUM_JOINTS, TAXONOMIES
from handoverkit.learning.ahg.pointnet2 import FeaturePropagation, SetAbstraction, mlp1d
from handoverkit.learning.weights_file import save_weights

__all__ = ["DEPTH_UNIT_M", "QUAT_FRAMES", "SIZES", "WEIGHTS_FORMAT", "AhgConfig", "AhgNet", "AhgOutput",
           "approach_frame_quat", "build_ahg", "centre_cloud", "load_ahg", "quat_mul", "save_ahg"]

WEIGHTS_FORMAT = "handoverkit-ahg-weights/1"
DEPTH_UNIT_M = 0.01  # the depth head regresses centimetres: metres would leave smooth L1 in its tiny-gradient zone
QUAT_FRAMES = ("cloud", "normal")
XYZ_SCALE_M = 0.1  # centred coordinates are divided by this (objects are ~10 cm) for the input features

# Per size: set abstractions (npoint, radius m, nsample, widths; npoint None = group all),
# feature propagations (widths, from the deepest level up) and the heads' hidden width.
SIZES: dict[str, dict] = {
    "small": {"sa": ((64, 0.03, 16, (32, 32, 64)), (16, 0.06, 16, (64, 64, 128)), (None, 0.0, 0, (128, 256))),
              "fp": ((128,), (128, 64), (64, 64)), "head": 64},
    "full": {"sa": ((128, 0.03, 32, (64, 64, 128)), (32, 0.06, 64, (128, 128, 256)), (None, 0.0, 0, (256, 512, 1024))),
             "fp": ((256, 256), (256, 128), (128, 128, 128)), "head": 128},
}


@dataclass(frozen=True, kw_only=True)
class AhgConfig:
    size: str = "small"  # small | full
    per_taxonomy: bool = True  # False: the "w/o taxonomy" ablation, one head set for all
    taxonomies: tuple[str, ...] = TAXONOMIES
    # "cloud": the head regresses the orientation in the cloud's frame (the seed); "normal": relative
    # to the point's approach frame (tcp z = -normal), so the approach comes from the geometry and the
    # head learns the roll about it and a tilt: the only form that trained in arbitrary frames here.
    quat_frame: str = "cloud"

    def __post_init__(self) -> None:
        if self.size not in SIZES:
            raise ConfigError(f"AHG-Net size {self.size!r}; accepted: {', '.join(SIZES)}")
        if self.quat_frame not in QUAT_FRAMES:
            raise ConfigError(f"AHG-Net quat_frame {self.quat_frame!r}; accepted: {', '.join(QUAT_FRAMES)}")
        if not self.taxonomies:
            raise ConfigError("AHG-Net needs at least one taxonomy")
        object.__setattr__(self, "taxonomies", tuple(self.taxonomies))

    @property
    def num_outputs(self) -> int:
        """Head sets: one per taxonomy, or one for all."""
        return len(self.taxonomies) if self.per_taxonomy else 1

    @property
    def output_names(self) -> tuple[str, ...]:
        return self.taxonomies if self.per_taxonomy else ("any",)


@dataclass(frozen=True)
class AhgOutput:
    logits: torch.Tensor  # B x P x T x 2 (not graspable, graspable)
    depth_m: torch.Tensor  # B x P x T
    quat_wxyz: torch.Tensor  # B x P x T x 4, unit
    joints_rad: torch.Tensor  # B x P x T x 20

    def score(self) -> torch.Tensor:
        """B x P x T graspable probability (the two-class softmax)."""
        return self.logits.softmax(-1)[..., 1]


def centre_cloud(points: torch.Tensor) -> torch.Tensor:
    """B x P x 3 minus each cloud's centroid: the camera or object frame offset does not matter."""
    return points - points.mean(dim=1, keepdim=True)


def quat_mul(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Hamilton product of (..., 4) quaternions (w, x, y, z)."""
    w1, x1, y1, z1 = a.unbind(-1)
    w2, x2, y2, z2 = b.unbind(-1)
    return torch.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2], dim=-1)


def approach_frame_quat(normals: torch.Tensor) -> torch.Tensor:
    """(..., 4) the shortest-arc rotation taking +z to -normal: the approach frame a "normal" head's
    quaternion is relative to. Continuous except at normal = +z, which takes a half turn about x."""
    n = F.normalize(normals, dim=-1)
    nx, ny, nz = n.unbind(-1)
    q = torch.stack([1.0 - nz, ny, -nx, torch.zeros_like(nz)], dim=-1)
    flipped = torch.tensor([0.0, 1.0, 0.0, 0.0], dtype=n.dtype).expand_as(q)
    return torch.where((1.0 - nz)[..., None] < 1e-6, flipped, F.normalize(q, dim=-1, eps=1e-12))


def _head(c: int, hidden: int, out: int) -> nn.Sequential:
    return nn.Sequential(mlp1d(c, (hidden,)), nn.Conv1d(hidden, out, 1))


class AhgNet(nn.Module):
    """points B x P x 3 (metres) and normals B x P x 3 in, per point and head set the 26 grasp values out."""

    def __init__(self, config: AhgConfig) -> None:
        super().__init__()
        self.config = config
        spec = SIZES[config.size]
        c_point = 6  # centred xyz / XYZ_SCALE_M and the normal
        self.sa = nn.ModuleList()
        skips = [c_point]
        c = c_point
        for npoint, radius, nsample, widths in spec["sa"]:
            # group-all pools relative coordinates scaled by an object's size
            self.sa.append(SetAbstraction(npoint, radius or XYZ_SCALE_M, nsample, c, widths))
            c = widths[-1]
            skips.append(c)
        self.fp = nn.ModuleList()
        for level, widths in enumerate(spec["fp"]):
            skip = skips[len(skips) - 2 - level]
            self.fp.append(FeaturePropagation(c + skip, widths))
            c = widths[-1]
        t, h = config.num_outputs, spec["head"]
        self.graspable = _head(c, h, 2 * t)
        self.pose = _head(c, h, 5 * t)  # depth and quaternion: the seed's hand pose estimation submodule
        self.joints = _head(c, h, NUM_JOINTS * t)

    def forward(self, points: torch.Tensor, normals: torch.Tensor) -> AhgOutput:
        b, p, _ = points.shape
        xyz = centre_cloud(points)
        feats = torch.cat([xyz / XYZ_SCALE_M, normals], dim=-1).transpose(1, 2)
        levels = [(xyz, feats)]
        for sa in self.sa:
            levels.append(sa(*levels[-1]))
        x = levels[-1][1]
        for i, fp in enumerate(self.fp):
            dense_xyz, dense_feats = levels[len(levels) - 2 - i]
            x = fp(dense_xyz, levels[len(levels) - 1 - i][0], dense_feats, x)
        t = self.config.num_outputs
        logits = self.graspable(x).view(b, t, 2, p).permute(0, 3, 1, 2)
        pose = self.pose(x).view(b, t, 5, p).permute(0, 3, 1, 2)
        joints = self.joints(x).view(b, t, NUM_JOINTS, p).permute(0, 3, 1, 2)
        quat = F.normalize(pose[..., 1:], dim=-1, eps=1e-6)
        if self.config.quat_frame == "normal":
            quat = quat_mul(approach_frame_quat(normals)[:, :, None, :].expand_as(quat), quat)
        return AhgOutput(logits=logits, depth_m=pose[..., 0] * DEPTH_UNIT_M, quat_wxyz=quat, joints_rad=joints)


def build_ahg(config: AhgConfig | None = None) -> AhgNet:
    return AhgNet(config or AhgConfig())


def save_ahg(path: str | Path, model: AhgNet, **extra: object) -> Path:
    """Weights in PATH (.pt) and a JSON sidecar PATH.json with the config and `extra` (metrics, provenance)."""
    cfg = asdict(model.config)
    cfg["taxonomies"] = list(cfg["taxonomies"])
    return save_weights(path, model.state_dict(), WEIGHTS_FORMAT, cfg, **extra)


def load_ahg(path: str | Path) -> AhgNet:
    """An AHG-Net from PATH (.pt) and its sidecar PATH.json, in eval mode."""
    path = Path(path)
    sidecar = path.with_suffix(path.suffix + ".json")
    if not path.is_file() or not sidecar.is_file():
        raise ConfigError(f"AHG-Net weights need {path} and its sidecar {sidecar}; one is missing")
    try:
        meta = json.loads(sidecar.read_text())
        config = AhgConfig(**meta["config"])
    except (json.JSONDecodeError, UnicodeDecodeError, KeyError, TypeError) as exc:
        raise ConfigError(f"{sidecar} is not a {WEIGHTS_FORMAT} sidecar ({exc})") from None
    model = build_ahg(config)
    try:
        model.load_state_dict(torch.load(path, map_location="cpu", weights_only=True))
    except (RuntimeError, OSError, ValueError) as exc:
        raise ConfigError(f"{path} does not hold AHG-Net weights for config {meta['config']} "
                          f"({str(exc).splitlines()[0]})") from None
    return model.eval()
