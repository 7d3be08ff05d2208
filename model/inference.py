"""Disparity of one stereo pair as the official evaluation computes it: pad to x32, test mode, unpad."""

from __future__ import annotations

import numpy as np
import torch

from clearstereo.model.padding import InputPadder


def predict_disparity(model, left: np.ndarray, right: np.ndarray, iters: int, device) -> np.ndarray:
    """left/right (H, W, 3) RGB in 0..255 -> positive disparity (H, W) float32 (x_left - x_right)."""
    to_t = lambda a: torch.from_numpy(np.ascontiguousarray(a.transpose(2, 0, 1))).float()[None].to(device)  # noqa: E731
    image1, image2 = to_t(left), to_t(right)
    padder = InputPadder(image1.shape, 32)
    image1, image2 = padder.pad_images(image1, image2)
    with torch.inference_mode():
        _, flow = model(image1, image2, iters=iters, test_mode=True)
    return (-padder.unpad(flow)[0, 0]).float().cpu().numpy()


def _fold(conv: torch.nn.Conv2d, bn: torch.nn.BatchNorm2d) -> None:
    """conv <- bn(conv(.)) with bn's running statistics (eval mode)."""
    scale = bn.weight / torch.sqrt(bn.running_var + bn.eps)
    bias = conv.bias if conv.bias is not None else torch.zeros_like(bn.running_mean)
    conv.weight.data = conv.weight.data * scale.view(-1, 1, 1, 1)
    conv.bias = torch.nn.Parameter((bias - bn.running_mean) * scale + bn.bias)


@torch.no_grad()
def fold_batchnorm(model: torch.nn.Module) -> torch.nn.Module:
    """Fold every eval-mode batch norm that follows a convolution into it, in place: the same outputs without a
    normalisation pass per layer (batch norm is slow on CPU). The model is then for inference only: its state
    dict no longer has the norm keys, so do this after loading and never before saving."""
    from clearstereo.model.layers import ResidualBlock, Stem

    for m in model.modules():
        if isinstance(m, ResidualBlock):
            for conv, name in ((m.conv1, "norm1"), (m.conv2, "norm2")):
                bn = getattr(m, name)
                if isinstance(bn, torch.nn.BatchNorm2d):
                    _fold(conv, bn)
                    setattr(m, name, torch.nn.Identity())
            if m.downsample is not None and isinstance(m.downsample[1], torch.nn.BatchNorm2d):
                _fold(m.downsample[0], m.downsample[1])
                m.downsample[1] = torch.nn.Identity()
                m.norm3 = m.downsample[1]
        elif isinstance(m, Stem) and isinstance(m.norm1, torch.nn.BatchNorm2d):
            _fold(m.conv1, m.norm1)
            m.norm1 = torch.nn.Identity()
    return model
