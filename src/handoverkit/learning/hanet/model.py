"""HANet (seed 001, Sec. III-B, Fig. 2): an RGB and a depth ResNet stream, concatenated, three
convolutions, bilinear upsampling to the input size, and per grasp orientation theta in
(0, 45, 90, -45) deg a two-class (not graspable, graspable) per-pixel output.

The ResNet blocks are written here: torchvision is not installed in this environment and no
pretrained weights can be fetched, so every backbone trains from scratch; the colour stream can
instead be the frozen ImageNet EfficientNet-Lite0 encoder that ships in a PyPI wheel
(`HANetConfig(rgb_encoder="efficientnet-lite0")`, perception.encoders). Normalisation is
GroupNorm, not the seed's BatchNorm: batches are 5 images, client data differ by site (FedAvg
averages BatchNorm's running statistics across sites badly) and DP noise on running variances can
make them negative. torch is imported here at module level: import this module only to build a net.
"""
from __future__ import annotations

import pickle
from dataclasses import asdict, dataclass, field
from pathlib import Path

import torch
from torch import nn
from torch.nn import functional as F

from handoverkit.core.errors import ConfigError, UnknownNameError
from handoverkit.core.jsonfile import read_format_json
from handoverkit.learning.weights_file import save_weights

__all__ = ["BACKBONES", "DEPTH_CLIP_M", "RGB_ENCODERS", "THETAS_DEG", "BackboneSpec", "HANet", "HANetConfig",
           "build_hanet", "graspable_logits", "load_hanet", "preprocess", "save_hanet"]

THETAS_DEG = (0.0, 45.0, 90.0, -45.0)  # gripper closing orientations of the four affordance maps (deg, image plane)
DEPTH_CLIP_M = 0.75  # depths beyond this are set to this one value (the seed's flat background)
_RGB_MEAN = (0.485, 0.456, 0.406)
_RGB_STD = (0.229, 0.224, 0.225)
# The colour stream: the backbone's own ResNet trunk (trained from scratch), or EfficientNet-Lite0's
# ImageNet-pretrained blocks (perception.encoders), frozen, with batch norm kept in eval mode, and a
# trained 3x3 projection to the trunk's width: blocks 0-4 (stride 8, 40 channels) or 0-10 (stride 16,
# 112 channels, upsampled to the depth stream's grid).
_LITE0_CUTS = {"efficientnet-lite0": (5, 2), "efficientnet-lite0-s16": (11, 3)}  # blocks, FEATURE_CHANNELS index
RGB_ENCODERS = ("resnet", *_LITE0_CUTS)
_FROZEN_PREFIX = "rgb_trunk.encoder."  # state_dict keys of the frozen pretrained encoder


@dataclass(frozen=True, kw_only=True)
class BackboneSpec:
    """A ResNet trunk: stem width, per-stage block count, width and stride, block type."""

    bottleneck: bool  # Bottleneck blocks (ResNet-50/101) or basic blocks (ResNet-18/34)
    blocks: tuple[int, ...]
    widths: tuple[int, ...]
    strides: tuple[int, ...]  # per stage; the stem adds a factor 4
    stem_width: int
    head_width: int  # channels of the first of the three merging convolutions
    summary: str
    input_size_px: tuple[int, int] | None = None  # (W, H) the net runs at; frames are resized to it (None: as given)

    @property
    def out_channels(self) -> int:
        return self.widths[-1] * (4 if self.bottleneck else 1)


BACKBONES: dict[str, BackboneSpec] = {
    "resnet101": BackboneSpec(bottleneck=True, blocks=(3, 4, 23, 3), widths=(64, 128, 256, 512), strides=(1, 2, 2, 2),
                              stem_width=64, head_width=512, summary="the seed's ResNet-101 per stream (output stride 32)"),
    "light": BackboneSpec(bottleneck=False, blocks=(2, 2, 2, 2), widths=(16, 32, 64, 128), strides=(1, 2, 1, 1),
                          stem_width=16, head_width=64,
                          summary="ResNet-18 layout at 1/4 width, output stride 8, at the frame's own size"),
    # The CPU default: the seed's 31 ms a 640x480 frame on a GPU is met on two CPU cores only by running
    # the net at 160x120 (the generated data's size) and upsampling the maps; three basic blocks per stream.
    "cpu": BackboneSpec(bottleneck=False, blocks=(1, 1, 1), widths=(16, 32, 64), strides=(1, 2, 1), stem_width=16,
                        head_width=64, input_size_px=(160, 120),
                        summary="three basic blocks (16-32-64 channels), output stride 8, run at 160x120 (CPU default)"),
    "micro": BackboneSpec(bottleneck=False, blocks=(1, 1), widths=(8, 16), strides=(1, 1), stem_width=8, head_width=16,
                          summary="two basic blocks of 8 and 16 channels, output stride 4 (tests)"),
}


@dataclass(frozen=True, kw_only=True)
class HANetConfig:
    backbone: str = "cpu"
    depth_only: bool = False  # the seed's depth-only baseline: the depth stream alone
    thetas_deg: tuple[float, ...] = field(default=THETAS_DEG)
    rgb_encoder: str = "resnet"  # colour stream: "resnet" (the backbone's trunk), "efficientnet-lite0"[-s16] (frozen)

    def __post_init__(self) -> None:
        if self.backbone not in BACKBONES:
            raise UnknownNameError("HANet backbone", self.backbone, BACKBONES)
        if self.rgb_encoder not in RGB_ENCODERS:
            raise UnknownNameError("HANet rgb_encoder", self.rgb_encoder, RGB_ENCODERS)
        if self.depth_only and self.rgb_encoder != "resnet":
            raise ConfigError(f"rgb_encoder={self.rgb_encoder!r} needs a colour stream; depth_only has none")
        if tuple(self.thetas_deg) != THETAS_DEG:
            raise ConfigError(f"thetas_deg must be {THETAS_DEG} (the seed's four maps), got {self.thetas_deg}")

    @property
    def spec(self) -> BackboneSpec:
        return BACKBONES[self.backbone]


def _norm(channels: int) -> nn.GroupNorm:
    return nn.GroupNorm(min(8, channels // 4) or 1, channels)


class _Block(nn.Module):
    def __init__(self, c_in: int, width: int, stride: int, bottleneck: bool) -> None:
        super().__init__()
        c_out = width * (4 if bottleneck else 1)
        if bottleneck:
            self.body = nn.Sequential(
                nn.Conv2d(c_in, width, 1, bias=False), _norm(width), nn.ReLU(inplace=True),
                nn.Conv2d(width, width, 3, stride, 1, bias=False), _norm(width), nn.ReLU(inplace=True),
                nn.Conv2d(width, c_out, 1, bias=False), _norm(c_out))
        else:
            self.body = nn.Sequential(
                nn.Conv2d(c_in, width, 3, stride, 1, bias=False), _norm(width), nn.ReLU(inplace=True),
                nn.Conv2d(width, c_out, 3, 1, 1, bias=False), _norm(c_out))
        self.skip: nn.Module = nn.Identity()
        if stride != 1 or c_in != c_out:
            self.skip = nn.Sequential(nn.Conv2d(c_in, c_out, 1, stride, bias=False), _norm(c_out))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return F.relu(self.body(x) + self.skip(x))


def _trunk(spec: BackboneSpec, c_in: int) -> nn.Sequential:
    layers: list[nn.Module] = [nn.Conv2d(c_in, spec.stem_width, 7, 2, 3, bias=False), _norm(spec.stem_width),
                               nn.ReLU(inplace=True), nn.MaxPool2d(3, 2, 1)]
    c = spec.stem_width
    for n, width, stride in zip(spec.blocks, spec.widths, spec.strides):
        for k in range(n):
            layers.append(_Block(c, width, stride if k == 0 else 1, spec.bottleneck))
            c = width * (4 if spec.bottleneck else 1)
    return nn.Sequential(*layers)


class _PretrainedColour(nn.Module):
    """EfficientNet-Lite0's first ImageNet blocks (frozen, batch norm always in eval mode, no gradient) and
    a trained 3x3 projection to `width` channels. Takes preprocess()'s ImageNet-normalised RGB and
    undoes that normalisation: the encoder wants [0, 1] and applies its own (x - 0.5) / 0.5."""

    _mean: torch.Tensor
    _std: torch.Tensor

    def __init__(self, width: int, cut: str) -> None:
        super().__init__()
        from handoverkit.perception.encoders import FEATURE_CHANNELS, build_efficientnet_lite0

        self.blocks, level = _LITE0_CUTS[cut]
        encoder = build_efficientnet_lite0(pretrained=True)  # ConfigError when the wheel is missing
        encoder._blocks = encoder._blocks[:self.blocks]
        for p in encoder.parameters():
            p.requires_grad_(False)
        self.encoder = encoder.eval()
        self.project = nn.Sequential(nn.Conv2d(FEATURE_CHANNELS[level], width, 3, 1, 1, bias=False), _norm(width),
                                     nn.ReLU(inplace=True))
        self.register_buffer("_mean", torch.tensor(_RGB_MEAN).view(1, 3, 1, 1), persistent=False)
        self.register_buffer("_std", torch.tensor(_RGB_STD).view(1, 3, 1, 1), persistent=False)

    def train(self, mode: bool = True) -> _PretrainedColour:
        super().train(mode)
        self.encoder.eval()  # renders must not move the ImageNet statistics
        return self

    def forward(self, rgb: torch.Tensor) -> torch.Tensor:
        with torch.no_grad():
            feats = self.encoder.run((rgb * self._std + self._mean).clamp(0.0, 1.0), 0, self.blocks)[-1]
        return self.project(feats)


class HANet(nn.Module):
    """rgb N x 3 x H x W (float, normalised), depth N x 1 x H x W (preprocessed) -> logits N x T x 2 x H x W."""

    def __init__(self, config: HANetConfig) -> None:
        super().__init__()
        self.config = config
        spec = config.spec
        self.rgb_trunk: nn.Module | None = None
        if not config.depth_only:
            self.rgb_trunk = (_trunk(spec, 3) if config.rgb_encoder == "resnet"
                              else _PretrainedColour(spec.out_channels, config.rgb_encoder))
        self.depth_trunk = _trunk(spec, 1)
        c = spec.out_channels * (1 if config.depth_only else 2)
        h = spec.head_width
        t = len(config.thetas_deg)
        self.head = nn.Sequential(
            nn.Conv2d(c, h, 3, 1, 1, bias=False), _norm(h), nn.ReLU(inplace=True),
            nn.Conv2d(h, h // 2, 3, 1, 1, bias=False), _norm(h // 2), nn.ReLU(inplace=True),
            nn.Conv2d(h // 2, 2 * t, 1))

    def _head(self, rgb: torch.Tensor, depth: torch.Tensor) -> torch.Tensor:
        feats = self.depth_trunk(depth)
        if self.rgb_trunk is not None:
            colour = self.rgb_trunk(rgb)
            if colour.shape[-2:] != feats.shape[-2:]:  # the pretrained encoder rounds odd sizes its own way
                colour = F.interpolate(colour, size=feats.shape[-2:], mode="bilinear", align_corners=False)
            feats = torch.cat([colour, feats], dim=1)
        return self.head(feats)

    def frozen_state_keys(self) -> frozenset[str]:
        """state_dict keys that training never changes (the pretrained encoder's): not exchanged in FL."""
        return frozenset(k for k in self.state_dict() if k.startswith(_FROZEN_PREFIX))

    def forward(self, rgb: torch.Tensor, depth: torch.Tensor) -> torch.Tensor:
        out = F.interpolate(self._head(rgb, depth), size=depth.shape[-2:], mode="bilinear", align_corners=False)
        n, _, height, width = out.shape
        return out.view(n, len(self.config.thetas_deg), 2, height, width)

    def graspable_probs(self, rgb: torch.Tensor, depth: torch.Tensor, out_size: tuple[int, int]) -> torch.Tensor:
        """N x T x H x W graspable probability at `out_size` (H, W). The two-class softmax is taken at
        the head's resolution and the probabilities upsampled once: at a 640x480 frame this halves
        the upsampling and skips a full-size sigmoid (the seed's upsample-then-softmax differs only
        between grid points, by the sigmoid's curvature)."""
        z = self._head(rgb, depth)
        n, _, h, w = z.shape
        z = z.view(n, len(self.config.thetas_deg), 2, h, w)
        probs = torch.sigmoid(z[:, :, 1] - z[:, :, 0])
        return F.interpolate(probs, size=out_size, mode="bilinear", align_corners=False)


def graspable_logits(logits: torch.Tensor) -> torch.Tensor:
    """N x T x H x W: the logit whose sigmoid is the two-class softmax's graspable probability."""
    return logits[:, :, 1] - logits[:, :, 0]


def preprocess(rgb_u8: torch.Tensor, depth_m: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """rgb N x H x W x 3 uint8, depth N x H x W metres (0 missing) -> network inputs. Depths beyond
    0.75 m become 0.75 m (the seed's flat surface); missing depth stays 0; depth is scaled to [0, 1]."""
    rgb = rgb_u8.permute(0, 3, 1, 2).float() / 255.0
    mean = torch.tensor(_RGB_MEAN, dtype=rgb.dtype).view(1, 3, 1, 1)
    std = torch.tensor(_RGB_STD, dtype=rgb.dtype).view(1, 3, 1, 1)
    depth = depth_m.float().clamp(min=0.0, max=DEPTH_CLIP_M) / DEPTH_CLIP_M
    return (rgb - mean) / std, depth.unsqueeze(1)


def build_hanet(config: HANetConfig | None = None) -> HANet:
    return HANet(config or HANetConfig())


def save_hanet(path: str | Path, model: HANet, **extra: object) -> Path:
    """Weights in PATH (.pt) and a JSON sidecar PATH.json with the config and `extra` (metrics, provenance)."""
    return save_weights(path, model.state_dict(), "handoverkit-hanet-weights/1", asdict(model.config), **extra)


def load_hanet(path: str | Path) -> HANet:
    path = Path(path)
    sidecar = path.with_suffix(path.suffix + ".json")
    if not path.is_file() or not sidecar.is_file():
        raise ConfigError(f"HANet weights need {path} and its sidecar {sidecar}; missing: "
                          + ", ".join(str(p) for p in (path, sidecar) if not p.is_file()))
    meta = read_format_json(sidecar, "handoverkit-hanet-weights/1", ConfigError, what="weights sidecar")
    cfg = meta.get("config")
    if not isinstance(cfg, dict) or not {"backbone", "depth_only", "thetas_deg"} <= set(cfg):
        raise ConfigError(f"{sidecar}: 'config' needs backbone, depth_only and thetas_deg")
    model = HANet(HANetConfig(backbone=str(cfg["backbone"]), depth_only=bool(cfg["depth_only"]),
                              thetas_deg=tuple(cfg["thetas_deg"]), rgb_encoder=str(cfg.get("rgb_encoder", "resnet"))))
    try:
        model.load_state_dict(torch.load(path, map_location="cpu", weights_only=True))
    except (RuntimeError, pickle.UnpicklingError, EOFError, ValueError, KeyError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ConfigError(f"{path} does not hold weights of a {cfg['backbone']} HANet (depth_only={cfg['depth_only']}, "
                          f"rgb_encoder={model.config.rgb_encoder}): {first[:200]}") from None
    return model
