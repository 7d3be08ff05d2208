"""RAFT-Stereo's multi-level ConvGRU update operator."""

from __future__ import annotations

import torch
import torch.nn as nn
import torch.nn.functional as F


def pool2x(x: torch.Tensor) -> torch.Tensor:
    return F.avg_pool2d(x, 3, stride=2, padding=1)


def interp(x: torch.Tensor, dest: torch.Tensor) -> torch.Tensor:
    return F.interpolate(x, dest.shape[2:], mode="bilinear", align_corners=True)


class FlowHead(nn.Module):
    def __init__(self, input_dim: int = 128, hidden_dim: int = 256, output_dim: int = 2):
        super().__init__()
        self.conv1 = nn.Conv2d(input_dim, hidden_dim, 3, padding=1)
        self.conv2 = nn.Conv2d(hidden_dim, output_dim, 3, padding=1)
        self.relu = nn.ReLU()

    def forward(self, x):
        return self.conv2(self.relu(self.conv1(x)))


class ConvGRU(nn.Module):
    def __init__(self, hidden_dim: int, input_dim: int, kernel_size: int = 3):
        super().__init__()
        self.convz = nn.Conv2d(hidden_dim + input_dim, hidden_dim, kernel_size, padding=kernel_size // 2)
        self.convr = nn.Conv2d(hidden_dim + input_dim, hidden_dim, kernel_size, padding=kernel_size // 2)
        self.convq = nn.Conv2d(hidden_dim + input_dim, hidden_dim, kernel_size, padding=kernel_size // 2)

    def forward(self, h, cz, cr, cq, *x_list):
        x = torch.cat(x_list, dim=1)
        hx = torch.cat([h, x], dim=1)
        # z and r read the same input: one convolution with both weight sets (same values, ~12% faster on CPU).
        zr = F.conv2d(
            hx, torch.cat([self.convz.weight, self.convr.weight]), torch.cat([self.convz.bias, self.convr.bias]), padding=self.convz.padding
        )
        z = torch.sigmoid(zr[:, : h.shape[1]] + cz)
        r = torch.sigmoid(zr[:, h.shape[1] :] + cr)
        q = torch.tanh(self.convq(torch.cat([r * h, x], dim=1)) + cq)
        return (1 - z) * h + z * q


class MotionEncoder(nn.Module):
    def __init__(self, corr_planes: int, flow_channels: int):
        super().__init__()
        self.convc1 = nn.Conv2d(corr_planes, 64, 1, padding=0)
        self.convc2 = nn.Conv2d(64, 64, 3, padding=1)
        self.convf1 = nn.Conv2d(flow_channels, 64, 7, padding=3)
        self.convf2 = nn.Conv2d(64, 64, 3, padding=1)
        self.conv = nn.Conv2d(128, 128 - flow_channels, 3, padding=1)

    def forward(self, flow, corr):
        cor = F.relu(self.convc2(F.relu(self.convc1(corr))))
        flo = F.relu(self.convf2(F.relu(self.convf1(flow))))
        out = F.relu(self.conv(torch.cat([cor, flo], dim=1)))
        return torch.cat([out, flow], dim=1)


class MultiUpdateBlock(nn.Module):
    """`flow_channels` is 2 for RAFT-Stereo (its head is `flow_head`) and 1 for the fused model (`disp_head`)."""

    def __init__(self, hidden_dims: list[int], corr_planes: int, n_gru_layers: int = 3, flow_channels: int = 2, factor: int = 4):
        super().__init__()
        self.n_gru_layers = n_gru_layers
        self.encoder = MotionEncoder(corr_planes, flow_channels)
        self.gru08 = ConvGRU(hidden_dims[2], 128 + hidden_dims[1] * (n_gru_layers > 1))
        self.gru16 = ConvGRU(hidden_dims[1], hidden_dims[0] * (n_gru_layers == 3) + hidden_dims[2])
        self.gru32 = ConvGRU(hidden_dims[0], hidden_dims[1])
        self.head_name = "flow_head" if flow_channels == 2 else "disp_head"
        setattr(self, self.head_name, FlowHead(hidden_dims[2], 256, flow_channels))
        self.mask = nn.Sequential(nn.Conv2d(hidden_dims[2], 256, 3, padding=1), nn.ReLU(), nn.Conv2d(256, factor * factor * 9, 1))

    def forward(self, net, inp, corr, flow, with_mask: bool = True):
        """with_mask=False skips the up-sampling mask head (None instead) for iterations whose
        prediction nobody reads, e.g. all but the last in test mode."""
        net = list(net)
        if self.n_gru_layers == 3:
            net[2] = self.gru32(net[2], *inp[2], pool2x(net[1]))
        if self.n_gru_layers >= 2:
            if self.n_gru_layers > 2:
                net[1] = self.gru16(net[1], *inp[1], pool2x(net[0]), interp(net[2], net[1]))
            else:
                net[1] = self.gru16(net[1], *inp[1], pool2x(net[0]))
        motion = self.encoder(flow, corr)
        if self.n_gru_layers > 1:
            net[0] = self.gru08(net[0], *inp[0], motion, interp(net[1], net[0]))
        else:
            net[0] = self.gru08(net[0], *inp[0], motion)
        delta = getattr(self, self.head_name)(net[0])
        mask = 0.25 * self.mask(net[0]) if with_mask else None  # scaled to balance gradients, as upstream
        return net, mask, delta


def convex_upsample(flow: torch.Tensor, mask: torch.Tensor, factor: int = 4) -> torch.Tensor:
    """Each fine pixel is a softmax-weighted mix of its 3x3 coarse neighbours (values scaled by `factor`)."""
    n, d, h, w = flow.shape
    mask = torch.softmax(mask.view(n, 1, 9, factor, factor, h, w), dim=2)
    up = F.unfold(factor * flow, [3, 3], padding=1).view(n, d, 9, 1, 1, h, w)
    up = torch.sum(mask * up, dim=2).permute(0, 1, 4, 2, 5, 3)
    return up.reshape(n, d, factor * h, factor * w)
