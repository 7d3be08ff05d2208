"""The monocular context encoder: frozen DepthAnything V2 on the left image, and the heads that turn its DPT
feature into the GRU's hidden/context features at 1/4, 1/8, 1/16 (state-dict prefix `cnet.`)."""

from __future__ import annotations

import math

import torch
import torch.nn as nn
import torch.nn.functional as F

from clearstereo.model.dpt import DepthAnythingV2
from clearstereo.model.layers import context_heads, residual_layer

IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)


def depth_anything_size(h: int, w: int, target: int = 518, multiple: int = 14) -> tuple[int, int]:
    """Longer side -> target, shorter -> int(short * target / long); each rounded up to a multiple of 14."""
    if h >= w:
        nh, nw = target, int(w * target / h)
    else:
        nh, nw = int(h * target / w), target
    return math.ceil(nh / multiple) * multiple, math.ceil(nw / multiple) * multiple


class MonoContextEncoder(nn.Module):
    def __init__(self, encoder: str, hidden_dims, norm_fn: str = "batch"):
        super().__init__()
        dims = [list(hidden_dims), list(hidden_dims)]  # hidden and context widths, per level
        # Registration order gives the official state-dict order.
        self.outputs08 = context_heads([d[2] for d in dims], norm_fn)
        self.outputs16 = context_heads([d[1] for d in dims], norm_fn)
        self.outputs32 = nn.ModuleList(nn.Conv2d(128, d[0], 3, padding=1) for d in dims)
        depth_anything = DepthAnythingV2(encoder)
        self.layer1 = nn.Sequential(
            nn.Conv2d(depth_anything.feature_channels, 256, 3, padding=1),
            nn.ReLU(inplace=True),
            nn.Conv2d(256, 128, 3, padding=1),
            nn.ReLU(inplace=True),
        )
        self.layer2 = residual_layer(128, 128, norm_fn, 2)
        self.layer3 = residual_layer(128, 128, norm_fn, 2)
        self.depth_anything = depth_anything
        # Plain attributes in the official code (not in its state dict): non-persistent buffers here.
        self.register_buffer("mean", torch.tensor(IMAGENET_MEAN).view(1, 3, 1, 1), persistent=False)
        self.register_buffer("std", torch.tensor(IMAGENET_STD).view(1, 3, 1, 1), persistent=False)
        for p in self.depth_anything.parameters():
            p.requires_grad_(False)

    @torch.no_grad()
    def mono(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """x in [-1, 1] -> (raw relative inverse depth at DA resolution, DPT feature), both float32."""
        size = depth_anything_size(*x.shape[-2:])
        x = F.interpolate(x.float(), size=size, mode="bicubic", align_corners=False)
        x = ((x + 1) / 2 - self.mean) / self.std
        depth, feature = self.depth_anything(x)
        return depth.float(), feature.float()  # under autocast the prior may run in bf16; the fusion reads fp32

    def forward(self, x: torch.Tensor, trace: dict | None = None):
        h, w = x.shape[-2] // 4, x.shape[-1] // 4
        depth_raw, feature = self.mono(x)
        depth = F.interpolate(depth_raw, (h, w), mode="bilinear", align_corners=False)
        feature = F.interpolate(feature, (h, w), mode="bilinear", align_corners=False)
        if trace is not None:
            trace.update(mono_depth_raw=depth_raw, depthany_feature_quarter=feature, mono_depth_quarter=depth)
        layout = torch.channels_last if x.is_contiguous(memory_format=torch.channels_last) else torch.contiguous_format
        x4 = self.layer1(feature.to(x.dtype).contiguous(memory_format=layout))  # the heads run in the input's layout
        x8 = self.layer2(x4)
        x16 = self.layer3(x8)
        return [[f(x4) for f in self.outputs08], [f(x8) for f in self.outputs16], [f(x16) for f in self.outputs32]], depth
