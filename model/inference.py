"""Disparity of one stereo pair as the official evaluation computes it: pad to x32, test mode, unpad."""
from __future__ import annotations

import numpy as np
import torch

from model.padding import InputPadder


def predict_disparity(model, left: np.ndarray, right: np.ndarray, iters: int, device) -> np.ndarray:
    """left/right (H, W, 3) RGB in 0..255 -> positive disparity (H, W) float32 (x_left - x_right)."""
    to_t = lambda a: torch.from_numpy(np.ascontiguousarray(a.transpose(2, 0, 1))).float()[None].to(device)  # noqa: E731
    l, r = to_t(left), to_t(right)
    padder = InputPadder(l.shape, 32)
    l, r = padder.pad_images(l, r)
    with torch.inference_mode():
        _, flow = model(l, r, iters=iters, test_mode=True)
    return (-padder.unpad(flow)[0, 0]).float().cpu().numpy()
