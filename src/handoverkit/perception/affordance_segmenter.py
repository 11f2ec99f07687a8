"""Pixel-wise object affordances from one RGB(-D) image: the robot-to-human seed's AffNet-DR step.

The seed segments each image into the 7 UMD affordances (`core.affordance`: 0 background,
1 grasp, 2 cut, 3 scoop, 4 contain, 5 pound, 6 support, 7 wrap-grasp) with AffNet-DR, a network
trained on synthetic, domain-randomised images only. Here the network is a compact U-Net
(`build_affordance_net`, about 0.4 M parameters, 8 output classes), trained by this project on
its own domain-randomised renders of the 12 categories (`learning.affordance_data`); no
pretrained backbone can be had. `AffordanceSegmenter.segment` runs it at its input size
(192 x 144 for the shipped weights) and resizes the labels back to the image (nearest), so any
image size works; 640 x 480 frames of the table camera are what the robot-to-human pipeline sends.

Weights ship as `perception/weights/affordance.pt` (float16) with `affordance.json` (classes,
network config, command, data, training time, metrics), remade by TRAIN_COMMAND
(docs/affordance_segmentation.md). torch is imported only when a segmenter is built.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from handoverkit.core.affordance import UMD_AFFORDANCES
from handoverkit.core.errors import ConfigError
from handoverkit.perception.affordance_geometry import DEFAULT_PART_GEOMETRY, PartGeometryConfig, refine_by_geometry
from handoverkit.perception.encoders import BLOCKS
from handoverkit.perception.net_weights import load_net_weights

WEIGHTS_DIR = Path(__file__).parent / "weights"
UNET_WEIGHTS = WEIGHTS_DIR / "affordance.pt"  # the small U-Net trained from scratch
DEFAULT_WEIGHTS = UNET_WEIGHTS  # kept for old imports; the default is `default_weights()`
LITE_WEIGHTS = WEIGHTS_DIR / "affordance_lite.pt"  # the ImageNet-pretrained encoder: the default when present
TRAIN_COMMAND = ".venv/bin/python scripts/train_affordance.py"
DEPTH_SCALE_M = 0.3  # depth feature: metres from the image's median depth per unit


class AffordanceWeightsError(ConfigError):
    """The affordance segmenter's weights (or their JSON) are missing, unreadable or do not fit."""


ENCODERS = ("unet", "efficientnet-lite0")
# The encoder's last blocks a training can tune: none, or all after one of its cached feature levels
# (after stride 16: the 5 stride-32 blocks; after stride 8: 11; after stride 4: 13).
TUNABLE_ENCODER_BLOCKS = (0, 5, 11, 13)


@dataclass(frozen=True, kw_only=True)
class AffordanceNetConfig:
    encoder: str = "unet"  # "unet": the small net trained from scratch; "efficientnet-lite0": ImageNet-pretrained
    channels: tuple[int, ...] = (16, 32, 64, 96)  # "unet": widths at 1/2 (the stem), 1/4, 1/8, 1/16 of the input
    decoder_channels: int = 64  # "efficientnet-lite0": the decoder's width
    context: bool = False  # "efficientnet-lite0": an image-level context branch in the decoder
    # "efficientnet-lite0": how many of the encoder's 16 blocks, counted from its last, affordance
    # training tuned (0: the encoder exactly as ImageNet left it); those are saved with the decoder.
    tuned_encoder_blocks: int = 0
    input_width_px: int = 192  # "efficientnet-lite0": the longer side an image is resized to (aspect kept)
    input_height_px: int = 144
    depth_input: bool = False  # "unet" only: a 4th channel, `depth_feature` of the image's depth

    def __post_init__(self) -> None:
        object.__setattr__(self, "channels", tuple(int(c) for c in self.channels))
        if self.encoder not in ENCODERS:
            raise ConfigError(f"encoder must be one of {', '.join(ENCODERS)}, got {self.encoder!r}")
        if self.encoder != "unet":
            if self.depth_input or self.input_width_px % 32 or self.input_height_px % 32 or self.input_width_px < 32:
                raise ConfigError("an efficientnet-lite0 affordance net reads RGB only (depth_input false) at input "
                                  f"sizes that are multiples of 32; got {self.input_width_px} x {self.input_height_px}")
            if self.tuned_encoder_blocks not in TUNABLE_ENCODER_BLOCKS:
                raise ConfigError(f"tuned_encoder_blocks must be one of {TUNABLE_ENCODER_BLOCKS}, "
                                  f"got {self.tuned_encoder_blocks}")
            return
        k = 2 ** len(self.channels)
        if self.input_width_px % k or self.input_height_px % k or min(self.input_width_px, self.input_height_px) < k:
            raise ConfigError(f"input_width_px and input_height_px must be positive multiples of {k}, got "
                              f"{self.input_width_px} x {self.input_height_px}")
        if not 2 <= len(self.channels) <= 5 or min(self.channels) < 1:
            raise ConfigError(f"channels must be 2-5 positive widths, got {self.channels}")


@cache
def _net_class() -> type:
    import torch
    from torch import nn
    from torch.nn import functional as F

    def cbr(i: int, o: int, stride: int = 1) -> list:
        return [nn.Conv2d(i, o, 3, stride=stride, padding=1, bias=False), nn.BatchNorm2d(o), nn.ReLU(inplace=True)]

    class AffordanceUNet(nn.Module):
        """A U-Net whose finest level is half the input resolution: a stride-2 stem, encoder and
        decoder with skips, logits at 1/2 upsampled bilinearly. No full-resolution layer, which on
        this CPU cost more than the rest of the network together, for borders a pixel sharper."""

        def __init__(self, config: AffordanceNetConfig) -> None:
            super().__init__()
            ch = config.channels
            self.stem = nn.Sequential(*cbr(4 if config.depth_input else 3, ch[0], 2), *cbr(ch[0], ch[0]))
            self.encoder = nn.ModuleList(nn.Sequential(*cbr(a, b), *cbr(b, b)) for a, b in zip(ch[:-1], ch[1:]))
            self.decoder = nn.ModuleList(nn.Sequential(*cbr(b + a, a), *cbr(a, a))
                                         for a, b in zip(reversed(ch[:-1]), reversed(ch[1:])))
            self.head = nn.Conv2d(ch[0], len(UMD_AFFORDANCES), 1)

        def forward(self, x):  # B x 3|4 x H x W in [-0.5, 0.5] -> B x 8 x H x W logits
            size = x.shape[-2:]
            x = self.stem(x)
            skips = [x]
            for enc in self.encoder:
                x = enc(F.max_pool2d(x, 2))
                skips.append(x)
            for dec, skip in zip(self.decoder, reversed(skips[:-1])):
                x = F.interpolate(x, size=skip.shape[-2:], mode="bilinear", align_corners=False)
                x = dec(torch.cat([x, skip], 1))
            return F.interpolate(self.head(x), size=size, mode="bilinear", align_corners=False)

    return AffordanceUNet


def default_weights() -> Path:
    """The weights a segmenter loads unless told: the pretrained-encoder net when shipped, else the U-Net."""
    return LITE_WEIGHTS if LITE_WEIGHTS.is_file() else UNET_WEIGHTS


def build_affordance_net(config: AffordanceNetConfig = AffordanceNetConfig(), *, pretrained: bool = True):
    """A fresh affordance network, a torch.nn.Module: B x 3|4 x H x W -> B x 8 x H x W; an
    "efficientnet-lite0" one starts from the ImageNet encoder when `pretrained`."""
    if config.encoder == "efficientnet-lite0":
        from handoverkit.perception.affordance_lite import build_affordance_lite_net

        return build_affordance_lite_net(config.decoder_channels, pretrained=pretrained, context=config.context)
    return _net_class()(config)


def saved_keys(net, config: AffordanceNetConfig) -> list[str]:
    """The state a weights file holds: all of a U-Net's; of a pretrained-encoder net everything but
    the encoder blocks training left as the wheel's ImageNet weights."""
    keys = list(net.state_dict())
    if config.encoder == "unet":
        return keys
    tuned = tuple(f"encoder._blocks.{k}." for k in range(BLOCKS - config.tuned_encoder_blocks, BLOCKS))
    return [k for k in keys if not k.startswith("encoder.") or k.startswith(tuned)]


def depth_feature(depth_m: NDArray) -> NDArray[np.float32]:
    """(depth - the image's median valid depth) / 0.3 m, clipped to [-1, 1]; missing (0, NaN) reads
    1. H x W, or N x H x W with one median per image."""
    d = np.array(depth_m, np.float32)
    flat = d.reshape(-1, *d.shape[-2:]) if d.ndim == 3 else d[None]
    out = np.ones_like(flat)
    for k, img in enumerate(flat):
        valid = np.isfinite(img) & (img > 0)
        if valid.any():
            out[k][valid] = np.clip((img[valid] - np.median(img[valid])) / DEPTH_SCALE_M, -1.0, 1.0)
    return out.reshape(d.shape)


def to_input(rgb: NDArray[np.uint8], depth_feat: NDArray | None = None):
    """N x H x W x 3 uint8 (and N x H x W depth feature) -> N x 3|4 x H x W float tensor in [-0.5, 0.5]."""
    import torch

    x = torch.from_numpy(np.ascontiguousarray(rgb)).permute(0, 3, 1, 2).float().div_(255.0).sub_(0.5)
    if depth_feat is None:
        return x
    return torch.cat([x, torch.from_numpy(0.5 * np.asarray(depth_feat, np.float32)[:, None])], 1)


def load_affordance_net(weights: str | Path) -> tuple[Any, AffordanceNetConfig, dict]:
    """(net in eval mode, config, the JSON sidecar) of saved weights; AffordanceWeightsError if unusable."""
    return load_net_weights(Path(weights), config_cls=AffordanceNetConfig, build=build_affordance_net,
                            saved_keys=saved_keys, classes=UMD_AFFORDANCES, error=AffordanceWeightsError,
                            what="affordance", train_command=TRAIN_COMMAND, doc="docs/affordance_segmentation.md")


def _check_image(rgb: Any, depth_m: Any) -> tuple[NDArray[np.uint8], NDArray[np.float32] | None]:
    a = np.asarray(rgb)
    if a.ndim != 3 or a.shape[2] != 3 or a.dtype != np.uint8 or min(a.shape[:2]) < 2:
        raise ConfigError(f"rgb must be an H x W x 3 uint8 image with H, W >= 2, got shape {a.shape} dtype {a.dtype}")
    if depth_m is None:
        return a, None
    d = np.asarray(depth_m)
    if d.ndim == 3 and d.shape[2] == 1:
        d = d[..., 0]
    if d.shape != a.shape[:2] or not np.issubdtype(d.dtype, np.floating):
        raise ConfigError(f"depth_m must be an H x W float array in metres matching the image {a.shape[:2]}, "
                          f"got shape {d.shape} dtype {d.dtype}")
    return a, d.astype(np.float32)


class AffordanceSegmenter:
    """The project's trained affordance segmenter: `segment(rgb, depth_m) -> H x W uint8` UMD ids.

    With `mirror` (the default) the image and its left-right mirror are both segmented and their
    class probabilities averaged: twice the inference time, and on real UMD images a measured
    gain in every affordance (docs/real_data.md); a part's name then rests on two views of it.

    With `geometry` (the default) and a depth image, each part labelled scoop, pound or support is
    renamed by its shape in depth when that is decisive (`perception.affordance_geometry`);
    `geometry=None` keeps the network's names."""

    def __init__(self, weights: str | Path | None = None, *, threads: int | None = 1, mirror: bool = True,
                 geometry: PartGeometryConfig | None = DEFAULT_PART_GEOMETRY) -> None:
        self.weights = Path(weights) if weights is not None else default_weights()
        self.mirror = mirror
        self.geometry = geometry
        self.net, self.config, self.meta = load_affordance_net(self.weights)
        if threads is not None:  # process-wide; one thread is the measured default (see docs)
            import torch

            torch.set_num_threads(threads)

    @classmethod
    def from_net(cls, net, config: AffordanceNetConfig, *, mirror: bool = True) -> AffordanceSegmenter:
        """A segmenter over a network in memory (in training, to score it as the command would)."""
        seg = cls.__new__(cls)
        seg.weights, seg.net, seg.config, seg.meta, seg.mirror = Path("<in memory>"), net, config, {}, mirror
        seg.geometry = None
        return seg

    def input_size(self, width_px: int, height_px: int) -> tuple[int, int]:
        """(w, h) the network runs an image of this size at: the configured size for "unet"; for the
        pretrained encoder the longer side at `input_width_px`, aspect kept, both multiples of 32."""
        if self.config.encoder == "unet":
            return self.config.input_width_px, self.config.input_height_px
        scale = self.config.input_width_px / max(width_px, height_px)
        return (max(32, 32 * round(width_px * scale / 32)), max(32, 32 * round(height_px * scale / 32)))

    @property
    def classes(self) -> tuple[str, ...]:
        return UMD_AFFORDANCES

    def logits(self, rgb: NDArray[np.uint8], depth_m: NDArray | None = None) -> NDArray[np.float32]:
        """8 x h x w scores at the network's input size (`input_size`): the logits, or with `mirror`
        the log of the probabilities averaged with the mirror image's."""
        import cv2
        import torch

        a, d = _check_image(rgb, depth_m)
        w, h = self.input_size(a.shape[1], a.shape[0])
        small = np.asarray(cv2.resize(np.ascontiguousarray(a), (w, h), interpolation=cv2.INTER_AREA), np.uint8)
        feat = None
        if self.config.depth_input:
            if d is None:
                raise ConfigError(f"the affordance weights {self.weights.name} were trained with depth: pass depth_m")
            d = np.where(np.isfinite(d), d, 0.0).astype(np.float32)
            feat = depth_feature(cv2.resize(d, (w, h), interpolation=cv2.INTER_NEAREST))[None]
        with torch.inference_mode():
            x = to_input(small[None], feat)
            if not self.mirror:
                return np.ascontiguousarray(self.net(x.contiguous(memory_format=torch.channels_last))[0].numpy())
            both = torch.cat([x, torch.flip(x, [3])]).contiguous(memory_format=torch.channels_last)
            p = self.net(both).softmax(1)
            return np.ascontiguousarray(((p[0] + torch.flip(p[1], [2])) / 2).log().numpy())

    def segment(self, rgb: NDArray[np.uint8], depth_m: NDArray | None = None, *,
                focal_px: float | None = None) -> NDArray[np.uint8]:
        """H x W uint8 affordance ids (UMD order) of an H x W x 3 uint8 RGB image of any size.
        `depth_m` (H x W metres; 0 or NaN = missing) is the input of weights trained with depth and
        what `geometry` measures the parts' shapes in, with the camera's `focal_px` when given."""
        import cv2

        a, d = _check_image(rgb, depth_m)
        labels = self.logits(a, depth_m).argmax(axis=0).astype(np.uint8)
        labels = cv2.resize(labels, (a.shape[1], a.shape[0]), interpolation=cv2.INTER_NEAREST)
        if self.geometry is not None and d is not None:
            shapes = self.geometry if focal_px is None else dataclasses.replace(self.geometry, focal_px=float(focal_px))
            labels = refine_by_geometry(labels, d, shapes)
        return labels

    @property
    def reads_depth(self) -> bool:
        """Whether `segment` uses a depth image when given one (depth-input weights or `geometry`)."""
        return bool(self.config.depth_input) or self.geometry is not None


__all__ = ["DEFAULT_WEIGHTS", "LITE_WEIGHTS", "UNET_WEIGHTS", "AffordanceNetConfig", "AffordanceSegmenter", "AffordanceWeightsError", "TRAIN_COMMAND",
           "build_affordance_net", "default_weights", "depth_feature", "load_affordance_net", "saved_keys", "to_input"]
