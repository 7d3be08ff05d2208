"""1-D correlation along rows (rectified stereo), a 4-level pyramid, radius-r lookup.

`reg` builds the full H x W x W volume pyramid once. `alt` never holds it: every lookup recomputes the
volume for a block of rows from the (pooled) right features, looks up, and drops it, so its memory is
bounded by `block_bytes` instead of growing as H * W^2. Pooling the volume along W2 equals correlating
with right features pooled along W (the volume is linear in them), so both agree up to float rounding.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F


def _lookup(corr: torch.Tensor, x: torch.Tensor, radius: int) -> torch.Tensor:
    """corr (N, W2) rows of a volume, x (N,) positions -> (N, 2r+1) linear samples at x-r..x+r, zero
    outside [0, W2-1] (grid_sample's zero padding with align_corners=True)."""
    dx = torch.arange(-radius, radius + 1, device=x.device, dtype=x.dtype)
    xs = (x.unsqueeze(-1) + dx).view(-1, 1, 2 * radius + 1, 1)
    w2 = corr.shape[-1]
    grid = torch.cat([2 * xs / (w2 - 1) - 1, torch.zeros_like(xs)], dim=-1)
    return F.grid_sample(corr.view(-1, 1, 1, w2), grid, align_corners=True).view(-1, 2 * radius + 1)


def _volume(fmap1: torch.Tensor, fmap2: torch.Tensor) -> torch.Tensor:
    """(B, D, H, W1), (B, D, H, W2) -> (B, H, W1, W2) dot products over D, scaled by 1/sqrt(D)."""
    return torch.einsum("bdhi,bdhj->bhij", fmap1, fmap2) / math.sqrt(fmap1.shape[1])


class CorrBlock1D:
    def __init__(self, fmap1: torch.Tensor, fmap2: torch.Tensor, num_levels: int = 4, radius: int = 4):
        self.num_levels, self.radius = num_levels, radius
        corr = _volume(fmap1, fmap2)
        b, h, w1, w2 = corr.shape
        self.shape = (b, h, w1)
        corr = corr.reshape(b * h * w1, 1, w2)
        self.pyramid = [corr]
        for _ in range(num_levels - 1):
            corr = F.avg_pool1d(corr, 2, stride=2)
            self.pyramid.append(corr)

    def __call__(self, coords_x: torch.Tensor) -> torch.Tensor:
        """coords_x: (B, 1, H, W) x positions in the right image -> (B, levels*(2r+1), H, W)."""
        b, h, w1 = self.shape
        x = coords_x[:, 0].reshape(-1)
        out = [_lookup(corr, x / 2**i, self.radius) for i, corr in enumerate(self.pyramid)]
        return torch.cat(out, dim=-1).view(b, h, w1, -1).permute(0, 3, 1, 2).contiguous().float()


class AltCorrBlock1D:
    """Memory-saving lookup: O(block_bytes) of volume at a time instead of O(H * W^2)."""

    def __init__(self, fmap1: torch.Tensor, fmap2: torch.Tensor, num_levels: int = 4, radius: int = 4, block_bytes: int = 64 * 2**20):
        self.num_levels, self.radius = num_levels, radius
        self.fmap1 = fmap1
        self.pyramid = [fmap2]
        for _ in range(num_levels - 1):
            self.pyramid.append(F.avg_pool2d(self.pyramid[-1], [1, 2], stride=[1, 2]))
        b, _, h, w1 = fmap1.shape
        row_bytes = b * w1 * fmap2.shape[-1] * fmap1.element_size()
        self.block_rows = max(1, min(h, block_bytes // row_bytes))

    def __call__(self, coords_x: torch.Tensor) -> torch.Tensor:
        b, _, h, w1 = self.fmap1.shape
        out = []
        for r0 in range(0, h, self.block_rows):
            rows = slice(r0, r0 + self.block_rows)
            x = coords_x[:, 0, rows].reshape(-1)
            f1 = self.fmap1[:, :, rows]
            levels = [
                _lookup(_volume(f1, f2[:, :, rows]).reshape(x.numel(), -1), x / 2**i, self.radius) for i, f2 in enumerate(self.pyramid)
            ]
            out.append(torch.cat(levels, dim=-1).view(b, -1, w1, len(levels) * (2 * self.radius + 1)))
        return torch.cat(out, dim=1).permute(0, 3, 1, 2).contiguous().float()


def make_corr(kind: str, fmap1: torch.Tensor, fmap2: torch.Tensor, num_levels: int, radius: int):
    if kind == "reg":
        return CorrBlock1D(fmap1, fmap2, num_levels, radius)
    if kind == "alt":
        return AltCorrBlock1D(fmap1, fmap2, num_levels, radius)
    raise ValueError(f"corr_implementation: expected 'reg' or 'alt', got {kind!r}")
