"""The official sequence loss: gamma-weighted L1 over every prediction, in flow sign (= -disparity)."""

from __future__ import annotations

import torch

from clearstereo.training.metrics import TRAIN_THRESHOLDS

MAX_FLOW = 700.0


def sequence_loss(
    predictions: list[torch.Tensor], disp: torch.Tensor, valid: torch.Tensor, gamma: float = 0.9
) -> tuple[torch.Tensor, dict]:
    """predictions: flow-sign (B, 1, H, W) tensors, last = final; disp positive (B, 1, H, W); valid bool.
    Prediction i of N weighs gamma'^(N-1-i), gamma' = gamma^(15/(N-1)), so the weighting does not depend on N.
    Pixels with |gt| >= 700 are left out, and so are predictions with non-finite values; when every
    prediction is non-finite the loss is NaN, so the trainer stops instead of silently training on nothing."""
    n = len(predictions)
    adjusted = gamma ** (15 / (n - 1)) if n > 1 else 1.0
    flow_gt = -disp
    mask = valid.bool() & (disp.abs() < MAX_FLOW)
    loss = disp.new_zeros(())
    used = 0
    for i, pred in enumerate(predictions):
        if not torch.isfinite(pred).all():
            continue
        used += 1
        if mask.any():
            loss = loss + adjusted ** (n - i - 1) * (pred.float() - flow_gt).abs()[mask].mean()
    if used == 0:
        loss = loss + float("nan")
    with torch.no_grad():
        epe = (predictions[-1].float() - flow_gt).abs()[mask]
        stats = {"epe": float(epe.mean()) if epe.numel() else float("nan")}
        for t in TRAIN_THRESHOLDS:
            stats[f"bad{t}"] = float((epe > t).float().mean() * 100) if epe.numel() else float("nan")
    return loss, stats
