"""DepthAnything V2: DINOv2 + DPT head. Returns the relative inverse depth and the 1/2-width DPT feature that
the fused stereo model's context heads read (the authors' modified head)."""

from __future__ import annotations

import torch
import torch.nn as nn
import torch.nn.functional as F

from clearstereo.model.dinov2 import DinoVisionTransformer

# encoder: (DPT features, out_channels)
DPT_CONFIGS = {
    "vits": (64, (48, 96, 192, 384)),
    "vitb": (128, (96, 192, 384, 768)),
    "vitl": (256, (256, 512, 1024, 1024)),
}


class ResidualConvUnit(nn.Module):
    def __init__(self, features: int):
        super().__init__()
        self.conv1 = nn.Conv2d(features, features, 3, padding=1)
        self.conv2 = nn.Conv2d(features, features, 3, padding=1)

    def forward(self, x):
        return self.conv2(F.relu(self.conv1(F.relu(x)))) + x


class FeatureFusionBlock(nn.Module):
    def __init__(self, features: int):
        super().__init__()
        self.out_conv = nn.Conv2d(features, features, 1)
        self.resConfUnit1 = ResidualConvUnit(features)
        self.resConfUnit2 = ResidualConvUnit(features)

    def forward(self, x, skip=None, size=None):
        if skip is not None:
            x = x + self.resConfUnit1(skip)
        x = self.resConfUnit2(x)
        if size is None:
            x = F.interpolate(x, scale_factor=2, mode="bilinear", align_corners=True)
        else:
            x = F.interpolate(x, size=size, mode="bilinear", align_corners=True)
        return self.out_conv(x)


class Scratch(nn.Module):
    def __init__(self, features: int, out_channels):
        super().__init__()
        for i, c in enumerate(out_channels, start=1):
            setattr(self, f"layer{i}_rn", nn.Conv2d(c, features, 3, padding=1, bias=False))
        for i in range(1, 5):
            setattr(self, f"refinenet{i}", FeatureFusionBlock(features))
        self.output_conv1 = nn.Conv2d(features, features // 2, 3, padding=1)
        self.output_conv2 = nn.Sequential(
            nn.Conv2d(features // 2, 32, 3, padding=1), nn.ReLU(True), nn.Conv2d(32, 1, 1), nn.ReLU(True), nn.Identity()
        )


class DPTHead(nn.Module):
    def __init__(self, in_channels: int, features: int, out_channels):
        super().__init__()
        self.projects = nn.ModuleList(nn.Conv2d(in_channels, c, 1) for c in out_channels)
        self.resize_layers = nn.ModuleList(
            [
                nn.ConvTranspose2d(out_channels[0], out_channels[0], 4, stride=4),
                nn.ConvTranspose2d(out_channels[1], out_channels[1], 2, stride=2),
                nn.Identity(),
                nn.Conv2d(out_channels[3], out_channels[3], 3, stride=2, padding=1),
            ]
        )
        self.scratch = Scratch(features, out_channels)

    def forward(self, tokens: list[torch.Tensor], ph: int, pw: int, patch_size: int = 14):
        layers = []
        for i, x in enumerate(tokens):
            x = x.permute(0, 2, 1).reshape(x.shape[0], x.shape[-1], ph, pw)
            layers.append(self.resize_layers[i](self.projects[i](x)))
        s = self.scratch
        l1, l2, l3, l4 = (getattr(s, f"layer{i + 1}_rn")(x) for i, x in enumerate(layers))
        p4 = s.refinenet4(l4, size=l3.shape[2:])
        p3 = s.refinenet3(p4, l3, size=l2.shape[2:])
        p2 = s.refinenet2(p3, l2, size=l1.shape[2:])
        p1 = s.refinenet1(p2, l1)
        feature = s.output_conv1(p1)
        out = F.interpolate(feature, (ph * patch_size, pw * patch_size), mode="bilinear", align_corners=True)
        return s.output_conv2(out), feature


class DepthAnythingV2(nn.Module):
    def __init__(self, encoder: str = "vitl"):
        super().__init__()
        self.encoder = encoder
        features, out_channels = DPT_CONFIGS[encoder]
        self.feature_channels = features // 2
        self.pretrained = DinoVisionTransformer(encoder)
        self.depth_head = DPTHead(self.pretrained.cls_token.shape[-1], features, out_channels)

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """x: ImageNet-normalised (B, 3, 14*ph, 14*pw) -> (relu depth (B, 1, 14ph, 14pw), feature (B, C/2, 8ph, 8pw))."""
        ph, pw = x.shape[-2] // 14, x.shape[-1] // 14
        depth, feature = self.depth_head(self.pretrained.intermediate_layers(x), ph, pw)
        return F.relu(depth), feature
