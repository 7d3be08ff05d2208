"""RAFT-Stereo building blocks: residual blocks and the convolutional encoders (state-dict names as upstream)."""

from __future__ import annotations

import torch
import torch.nn as nn
import torch.nn.functional as F


class InstanceNorm(nn.Module):
    """nn.InstanceNorm2d's default (no affine, no running stats, eps 1e-5), computed as a group norm with one
    channel per group: the same statistics, 2x faster on CPU and fast in channels-last too."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return F.group_norm(x, x.shape[1])


def _norm(kind: str, channels: int) -> nn.Module:
    if kind == "batch":
        return nn.BatchNorm2d(channels)
    if kind == "instance":
        return InstanceNorm()
    if kind == "group":
        return nn.GroupNorm(num_groups=channels // 8, num_channels=channels)
    return nn.Identity()


class ResidualBlock(nn.Module):
    """conv-norm-relu x2 with a strided 1x1 shortcut. The shortcut norm is registered twice (`norm3` and
    `downsample.1`), as upstream, so official checkpoints carry both keys."""

    def __init__(self, in_planes: int, planes: int, norm_fn: str = "batch", stride: int = 1):
        super().__init__()
        self.conv1 = nn.Conv2d(in_planes, planes, 3, padding=1, stride=stride)
        self.conv2 = nn.Conv2d(planes, planes, 3, padding=1)
        self.relu = nn.ReLU(inplace=True)
        self.norm1 = _norm(norm_fn, planes)
        self.norm2 = _norm(norm_fn, planes)
        if stride == 1 and in_planes == planes:
            self.downsample = None
        else:
            self.norm3 = _norm(norm_fn, planes)
            self.downsample = nn.Sequential(nn.Conv2d(in_planes, planes, 1, stride=stride), self.norm3)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = self.relu(self.norm1(self.conv1(x)))
        y = self.relu(self.norm2(self.conv2(y)))
        if self.downsample is not None:
            x = self.downsample(x)
        return self.relu(x + y)


def residual_layer(in_planes: int, planes: int, norm_fn: str, stride: int) -> nn.Sequential:
    return nn.Sequential(ResidualBlock(in_planes, planes, norm_fn, stride), ResidualBlock(planes, planes, norm_fn, 1))


class Stem(nn.Module):
    """The shared front of both encoders: 7x7 conv and three residual stages to 1/2**downsample, 128 ch."""

    def __init__(self, norm_fn: str, downsample: int):
        super().__init__()
        self.norm1 = _norm(norm_fn, 64)
        self.conv1 = nn.Conv2d(3, 64, 7, stride=1 + (downsample > 2), padding=3)
        self.relu1 = nn.ReLU(inplace=True)
        self.layer1 = residual_layer(64, 64, norm_fn, 1)
        self.layer2 = residual_layer(64, 96, norm_fn, 1 + (downsample > 1))
        self.layer3 = residual_layer(96, 128, norm_fn, 1 + (downsample > 0))

    def stem(self, x: torch.Tensor) -> torch.Tensor:
        x = self.relu1(self.norm1(self.conv1(x)))
        return self.layer3(self.layer2(self.layer1(x)))


class BasicEncoder(Stem):
    """The feature network: 1/4 resolution (downsample=2), 256 channels, instance norm. Both images run as
    one batch."""

    def __init__(self, output_dim: int = 256, norm_fn: str = "instance", downsample: int = 2):
        super().__init__(norm_fn, downsample)
        self.conv2 = nn.Conv2d(128, output_dim, 1)

    def forward(self, images: list[torch.Tensor]) -> list[torch.Tensor]:
        if not torch.is_grad_enabled():
            # Inference: one image at a time halves the peak of the full-resolution activations, at no cost
            # (instance norm is per image). Training keeps them all for the backward pass anyway.
            return [self.conv2(self.stem(x)) for x in images]
        x = self.conv2(self.stem(torch.cat(images, dim=0)))
        return list(x.split(images[0].shape[0], dim=0))


def context_heads(dims: list[int], norm_fn: str) -> nn.ModuleList:
    return nn.ModuleList(nn.Sequential(ResidualBlock(128, 128, norm_fn, 1), nn.Conv2d(128, d, 3, padding=1)) for d in dims)


class MultiBasicEncoder(Stem):
    """RAFT-Stereo's context network: hidden/context features at 1/4, 1/8, 1/16 from the left image."""

    def __init__(self, output_dim: list[list[int]], norm_fn: str = "batch", downsample: int = 2):
        super().__init__(norm_fn, downsample)
        self.layer4 = residual_layer(128, 128, norm_fn, 2)
        self.layer5 = residual_layer(128, 128, norm_fn, 2)
        self.outputs08 = context_heads([d[2] for d in output_dim], norm_fn)
        self.outputs16 = context_heads([d[1] for d in output_dim], norm_fn)
        self.outputs32 = nn.ModuleList(nn.Conv2d(128, d[0], 3, padding=1) for d in output_dim)

    def forward(self, x: torch.Tensor) -> list[list[torch.Tensor]]:
        x = self.stem(x)
        y = self.layer4(x)
        z = self.layer5(y)
        return [[f(x) for f in self.outputs08], [f(y) for f in self.outputs16], [f(z) for f in self.outputs32]]
