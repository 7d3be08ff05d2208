"""1-D correlation along rows (rectified stereo), a 4-level pyramid, radius-r lookup.

`reg` builds the full H x W x W volume once; `alt` never builds it: it samples the pooled right features at
the lookup positions and takes dot products there. Both are linear in the right features, so they agree up
to float rounding.
"""
from __future__ import annotations

import torch
import torch.nn.functional as F


def _lookup_grid(coords_x: torch.Tensor, radius: int, level: int) -> torch.Tensor:
    dx = torch.arange(-radius, radius + 1, device=coords_x.device, dtype=coords_x.dtype)
    return coords_x.unsqueeze(-1) / 2**level + dx  # (B, H, W, 2r+1)


class CorrBlock1D:
    def __init__(self, fmap1: torch.Tensor, fmap2: torch.Tensor, num_levels: int = 4, radius: int = 4):
        self.num_levels, self.radius = num_levels, radius
        b, d, h, w1 = fmap1.shape
        w2 = fmap2.shape[-1]
        corr = torch.einsum("bdhi,bdhj->bhij", fmap1, fmap2) / torch.sqrt(torch.tensor(float(d)))
        corr = corr.reshape(b * h * w1, 1, 1, w2)
        self.shape = (b, h, w1)
        self.pyramid = [corr]
        for _ in range(num_levels - 1):
            corr = F.avg_pool2d(corr, [1, 2], stride=[1, 2])
            self.pyramid.append(corr)

    def __call__(self, coords_x: torch.Tensor) -> torch.Tensor:
        """coords_x: (B, 1, H, W) x positions in the right image -> (B, levels*(2r+1), H, W)."""
        b, h, w1 = self.shape
        x = coords_x[:, 0]
        out = []
        for i, corr in enumerate(self.pyramid):
            xs = _lookup_grid(x, self.radius, i).reshape(b * h * w1, 1, -1, 1)
            w2 = corr.shape[-1]
            grid = torch.cat([2 * xs / (w2 - 1) - 1, torch.zeros_like(xs)], dim=-1)  # align_corners=True
            out.append(F.grid_sample(corr, grid, align_corners=True).view(b, h, w1, -1))
        return torch.cat(out, dim=-1).permute(0, 3, 1, 2).contiguous().float()


class AltCorrBlock1D:
    """Memory-saving lookup: O(levels * (2r+1) * H * W * D) instead of O(H * W^2)."""

    def __init__(self, fmap1: torch.Tensor, fmap2: torch.Tensor, num_levels: int = 4, radius: int = 4):
        self.num_levels, self.radius = num_levels, radius
        self.fmap1 = fmap1
        self.scale = 1.0 / torch.sqrt(torch.tensor(float(fmap1.shape[1])))
        self.pyramid = [fmap2]
        for _ in range(num_levels - 1):
            # Pooling the volume along W2 equals pooling the right features along W (the volume is linear).
            self.pyramid.append(F.avg_pool2d(self.pyramid[-1], [1, 2], stride=[1, 2]))

    def __call__(self, coords_x: torch.Tensor) -> torch.Tensor:
        b, d, h, w1 = self.fmap1.shape
        x = coords_x[:, 0]
        out = []
        for i, f2 in enumerate(self.pyramid):
            w2 = f2.shape[-1]
            xs = _lookup_grid(x, self.radius, i)  # (B, H, W, K)
            k = xs.shape[-1]
            # Each row of the right features is sampled at its own row: grid_sample on (B*H, D, 1, W2).
            gx = (2 * xs / (w2 - 1) - 1).reshape(b * h, 1, w1 * k)
            grid = torch.stack([gx, torch.zeros_like(gx)], dim=-1)
            f2_rows = f2.permute(0, 2, 1, 3).reshape(b * h, d, 1, w2)
            sampled = F.grid_sample(f2_rows, grid, align_corners=True).view(b, h, d, w1, k)
            out.append(torch.einsum("bdhw,bhdwk->bhwk", self.fmap1, sampled) * self.scale)
        return torch.cat(out, dim=-1).permute(0, 3, 1, 2).contiguous().float()


def make_corr(kind: str, fmap1: torch.Tensor, fmap2: torch.Tensor, num_levels: int, radius: int):
    if kind == "reg":
        return CorrBlock1D(fmap1, fmap2, num_levels, radius)
    if kind == "alt":
        return AltCorrBlock1D(fmap1, fmap2, num_levels, radius)
    raise ValueError(f"corr_implementation: expected 'reg' or 'alt', got {kind!r}")
