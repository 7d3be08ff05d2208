"""Fusion of the monocular prior: binary local-ordering (LBP) maps, Beta guidance (ILF) and global fusion (GF)."""

from __future__ import annotations

import torch
import torch.nn as nn

from clearstereo.model.layers import ResidualBlock

DEFAULT_LBP_OFFSETS = ((-5, -5), (5, 5), (5, -5), (-5, 5), (-3, 0), (3, 0), (0, -3), (0, 3))  # (dy, dx)


def lbp_kernel(offsets) -> torch.Tensor:
    """[K, 1, S, S] kernels: +1 at centre + offset_k, -1 at the centre; S = 2 * max|offset| + 1."""
    reach = max(max(abs(dy), abs(dx)) for dy, dx in offsets)
    k = torch.zeros(len(offsets), 1, 2 * reach + 1, 2 * reach + 1)
    for i, (dy, dx) in enumerate(offsets):
        k[i, 0, reach + dy, reach + dx] += 1.0
        k[i, 0, reach, reach] -= 1.0
    return k


class LBPEncoder(nn.Module):
    """sigmoid(x(p + o_k) - x(p)) for each offset: one fixed convolution with replicate padding."""

    def __init__(self, offsets=DEFAULT_LBP_OFFSETS):
        super().__init__()
        kernel = lbp_kernel(offsets)
        self.reach = kernel.shape[-1] // 2
        self.lbp_conv = nn.Conv2d(1, len(offsets), kernel.shape[-1], padding=self.reach, padding_mode="replicate", bias=False)
        self.lbp_conv.weight = nn.Parameter(kernel, requires_grad=False)

    def reset_kernel(self, offsets) -> None:
        """Rebuild the constant from the offsets (checkpoints' stored copies are ignored, as officially)."""
        with torch.no_grad():
            self.lbp_conv.weight.copy_(lbp_kernel(offsets).to(self.lbp_conv.weight))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.sigmoid(self.lbp_conv(x))


class BetaModulator(nn.Module):
    """Predicts Beta(alpha, beta) guidance, alpha, beta >= 1, from the LBP maps of disparity and mono depth."""

    def __init__(self, lbp_channels: int = 8, norm_fn: str = "batch"):
        super().__init__()
        c = 2 * lbp_channels
        self.conv1 = nn.Sequential(nn.Conv2d(c, c, 3, padding=1), nn.ReLU(inplace=True), nn.Conv2d(c, c, 3, padding=1))
        self.down = nn.Sequential(ResidualBlock(c, 64, norm_fn, stride=2), ResidualBlock(64, 128, norm_fn, stride=1))
        self.up = nn.ConvTranspose2d(128, c, 2, stride=2)
        self.conv2 = nn.Sequential(
            nn.Conv2d(2 * c, 8, 3, padding=1, bias=False), nn.Softplus(), nn.Conv2d(8, 2, 1, bias=False), nn.Softplus()
        )

    def forward(self, lbp_disp: torch.Tensor, lbp_depth: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        x = self.conv1(torch.cat([lbp_disp, lbp_depth], dim=1))
        y = self.up(self.down(x))
        ab = self.conv2(torch.cat([x, y], dim=1)) + 1.0
        return ab[:, :1], ab[:, 1:]


class GlobalFusion(nn.Module):
    """Per-pixel registration of the mono depth to the stereo disparity (scale a, shift b), a confidence c, the
    fused D_f = c d + (1 - c)(a D_m + b), and its own convex-upsampling mask."""

    def __init__(self, hidden_dim: int = 128, corr_planes: int = 36, factor: int = 4):
        super().__init__()
        self.conf_estimate = nn.Sequential(
            nn.Conv2d(corr_planes + hidden_dim + 2, 128, 3, padding=1),
            nn.ReLU(inplace=True),
            nn.Conv2d(128, 128, 3, padding=1),
            nn.ReLU(inplace=True),
            nn.Conv2d(128, 1, 1),
        )
        self.mono_params_estimate = nn.Sequential(
            nn.Conv2d(2, 32, 3, padding=1),
            nn.ReLU(inplace=True),
            nn.Conv2d(32, 32, 3, padding=1),
            nn.ReLU(inplace=True),
            nn.Conv2d(32, 2, 1),
        )
        self.mask = nn.Sequential(
            nn.Conv2d(hidden_dim + 1, 256, 3, padding=1), nn.ReLU(inplace=True), nn.Conv2d(256, factor * factor * 9, 1)
        )

    def register(self, disp: torch.Tensor, mono: torch.Tensor) -> dict:
        ab = self.mono_params_estimate(torch.cat([disp, mono], dim=1))
        a, b = ab[:, :1], ab[:, 1:]
        return {"scale": a, "shift": b, "registered": a * mono + b}

    def fuse(self, disp, registered, corr, hidden, beta_mean, beta_var) -> dict:
        logit = self.conf_estimate(torch.cat([corr, hidden, beta_mean, beta_var], dim=1))
        conf = torch.sigmoid(logit)
        fused = conf * disp + (1 - conf) * registered
        mask = self.mask(torch.cat([hidden, fused], dim=1))
        return {"conf_logit": logit, "conf": conf, "fused": fused, "mask": mask}
