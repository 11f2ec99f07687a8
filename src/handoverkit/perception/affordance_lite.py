"""The affordance segmenter on a pretrained encoder: ImageNet EfficientNet-Lite0 and a light decoder.

The seed's AffNet-DR starts from an ImageNet-pretrained backbone and is trained on domain-
randomised renders only; a network trained from scratch on the project's renders alone
transfers poorly to real photographs (docs/real_data.md). This one keeps the encoder exactly as
ImageNet left it (`perception.encoders`; frozen in training, so renders cannot pull its features
away from real images) and learns only a feature-pyramid decoder: the encoder's levels at strides
4-32 projected to `decoder_channels`, summed top-down, refined at stride 4 and classified there,
then upsampled bilinearly to the input. The hand/object segmenter uses the same network with its
own classes and, optionally, a depth channel that joins at stride 4 (`build_lite_net`); the
encoder reads colour only, as ImageNet trained it. torch is imported only when a network is built.
"""
from __future__ import annotations

from functools import cache

from handoverkit.core.affordance import UMD_AFFORDANCES


@cache
def _net_class() -> type:
    import torch
    from torch import nn
    from torch.nn import functional as F

    from handoverkit.perception.encoders import FEATURE_CHANNELS, build_efficientnet_lite0

    def cbr(c: int) -> list:
        return [nn.Conv2d(c, c, 3, padding=1, bias=False), nn.BatchNorm2d(c), nn.ReLU(inplace=True)]

    class AffordanceLiteNet(nn.Module):
        def __init__(self, decoder_channels: int, pretrained: bool, context: bool, num_classes: int = len(UMD_AFFORDANCES),
                     depth_input: bool = False, frozen_encoder: bool = False) -> None:
            super().__init__()
            d = decoder_channels
            self.encoder = build_efficientnet_lite0(pretrained=pretrained)
            self.frozen_encoder = frozen_encoder
            if frozen_encoder:
                self.encoder.requires_grad_(False)
            # depth joins where the decoder is finest: 1 x 1 over its features and the depth there
            self.depth_in = nn.Conv2d(d + 1, d, 1) if depth_input else None
            self.lateral = nn.ModuleList(nn.Conv2d(c, d, 1) for c in FEATURE_CHANNELS[1:])
            # What the whole crop shows (a turner, a trowel) names its parts: the stride-32 features
            # pooled over the image, added to every position before the fine levels join.
            self.context = nn.Sequential(nn.Linear(FEATURE_CHANNELS[-1], d), nn.ReLU(inplace=True)) if context else None
            self.coarse = nn.Sequential(*cbr(d))  # at stride 16: context before the fine levels join
            self.refine = nn.Sequential(*cbr(d), *cbr(d))
            self.head = nn.Conv2d(d, num_classes, 1)

        def train(self, mode: bool = True):
            super().train(mode)
            if self.frozen_encoder:  # its batch-norm statistics stay ImageNet's
                self.encoder.eval()
            return self

        def features(self, x):
            """The encoder's [stride 4, 8, 16, 32] features; x in the project's [-0.5, 0.5]."""
            if self.frozen_encoder:
                with torch.no_grad():
                    return self.encoder(x + 0.5)[1:]
            return self.encoder(x + 0.5)[1:]

        def decode(self, levels, size, depth=None):
            """B x classes x size logits from the encoder's four levels (and the depth channel)."""
            p = self.lateral[-1](levels[-1])
            if self.context is not None:
                p = p + self.context(levels[-1].mean(dim=(2, 3)))[:, :, None, None]
            for k in (2, 1, 0):
                f = levels[k]
                p = self.lateral[k](f) + F.interpolate(p, size=f.shape[-2:], mode="bilinear", align_corners=False)
                if k == 2:
                    p = self.coarse(p)
            if self.depth_in is not None:
                p = self.depth_in(torch.cat([p, F.adaptive_avg_pool2d(depth, p.shape[-2:])], 1))
            return F.interpolate(self.head(self.refine(p)), size=size, mode="bilinear", align_corners=False)

        def forward(self, x):  # B x 3 (4 with depth) x H x W in [-0.5, 0.5] -> B x classes x H x W logits
            if self.depth_in is None:
                return self.decode(self.features(x), x.shape[-2:])
            return self.decode(self.features(x[:, :3]), x.shape[-2:], x[:, 3:4])

    return AffordanceLiteNet


def build_affordance_lite_net(decoder_channels: int = 48, *, pretrained: bool = True, context: bool = False):
    """A torch.nn.Module: B x 3 x H x W (H, W multiples of 32) -> B x 8 x H x W affordance logits;
    `context` adds the image-level branch."""
    return _net_class()(decoder_channels, pretrained, context)


def build_lite_net(num_classes: int, decoder_channels: int = 48, *, depth_input: bool = False, pretrained: bool = True):
    """The same network for another set of classes: B x 3 (4 with `depth_input`: colour, then a
    depth channel in [-0.5, 0.5]) x H x W -> B x `num_classes` x H x W logits. Its encoder is
    frozen (no gradients; batch norm kept in evaluation mode), so training fits the decoder."""
    return _net_class()(decoder_channels, pretrained, False, num_classes, depth_input, True)


__all__ = ["build_affordance_lite_net", "build_lite_net"]
