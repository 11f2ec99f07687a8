"""The affordance segmenter on a pretrained encoder: ImageNet EfficientNet-Lite0 and a light decoder.

The seed's AffNet-DR starts from an ImageNet-pretrained backbone and is trained on domain-
randomised renders only; a network trained from scratch on the project's renders alone
transfers poorly to real photographs (docs/real_data.md). This one keeps the encoder exactly as
ImageNet left it (`perception.encoders`; frozen in training, so renders cannot pull its features
away from real images) and learns only a feature-pyramid decoder: the encoder's levels at strides
4-32 projected to `decoder_channels`, summed top-down, refined at stride 4 and classified there,
then upsampled bilinearly to the input. torch is imported only when a network is built.
"""
from __future__ import annotations

from functools import cache

from handoverkit.core.affordance import UMD_AFFORDANCES


@cache
def _net_class() -> type:
    from torch import nn
    from torch.nn import functional as F

    from handoverkit.perception.encoders import FEATURE_CHANNELS, build_efficientnet_lite0

    def cbr(c: int) -> list:
        return [nn.Conv2d(c, c, 3, padding=1, bias=False), nn.BatchNorm2d(c), nn.ReLU(inplace=True)]

    class AffordanceLiteNet(nn.Module):
        def __init__(self, decoder_channels: int, pretrained: bool, context: bool) -> None:
            super().__init__()
            d = decoder_channels
            self.encoder = build_efficientnet_lite0(pretrained=pretrained)
            self.lateral = nn.ModuleList(nn.Conv2d(c, d, 1) for c in FEATURE_CHANNELS[1:])
            # What the whole crop shows (a turner, a trowel) names its parts: the stride-32 features
            # pooled over the image, added to every position before the fine levels join.
            self.context = nn.Sequential(nn.Linear(FEATURE_CHANNELS[-1], d), nn.ReLU(inplace=True)) if context else None
            self.coarse = nn.Sequential(*cbr(d))  # at stride 16: context before the fine levels join
            self.refine = nn.Sequential(*cbr(d), *cbr(d))
            self.head = nn.Conv2d(d, len(UMD_AFFORDANCES), 1)

        def features(self, x):
            """The encoder's [stride 4, 8, 16, 32] features; x in the project's [-0.5, 0.5]."""
            return self.encoder(x + 0.5)[1:]

        def decode(self, levels, size):
            """B x 8 x size logits from the encoder's four levels."""
            p = self.lateral[-1](levels[-1])
            if self.context is not None:
                p = p + self.context(levels[-1].mean(dim=(2, 3)))[:, :, None, None]
            for k in (2, 1, 0):
                f = levels[k]
                p = self.lateral[k](f) + F.interpolate(p, size=f.shape[-2:], mode="bilinear", align_corners=False)
                if k == 2:
                    p = self.coarse(p)
            return F.interpolate(self.head(self.refine(p)), size=size, mode="bilinear", align_corners=False)

        def forward(self, x):  # B x 3 x H x W in [-0.5, 0.5] (the project's input) -> B x 8 x H x W logits
            return self.decode(self.features(x), x.shape[-2:])

    return AffordanceLiteNet


def build_affordance_lite_net(decoder_channels: int = 48, *, pretrained: bool = True, context: bool = False):
    """A torch.nn.Module: B x 3 x H x W (H, W multiples of 32) -> B x 8 x H x W affordance logits;
    `context` adds the image-level branch."""
    return _net_class()(decoder_channels, pretrained, context)


__all__ = ["build_affordance_lite_net"]
