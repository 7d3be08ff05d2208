"""Replicate padding to a multiple of 32 (split floor/ceil), and unpadding, as the official evaluation does."""

from __future__ import annotations

import torch
import torch.nn.functional as F


class InputPadder:
    def __init__(self, shape, divis_by: int = 32):
        h, w = shape[-2:]
        ph = (divis_by - h % divis_by) % divis_by
        pw = (divis_by - w % divis_by) % divis_by
        self.pad = [pw // 2, pw - pw // 2, ph // 2, ph - ph // 2]  # left, right, top, bottom

    def pad_images(self, *images: torch.Tensor) -> list[torch.Tensor]:
        return [F.pad(x, self.pad, mode="replicate") for x in images]

    def unpad(self, x: torch.Tensor) -> torch.Tensor:
        h, w = x.shape[-2:]
        left, right, top, bottom = self.pad
        return x[..., top : h - bottom, left : w - right]
