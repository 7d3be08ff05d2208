"""Stereo metrics as the paper reports them: per-image EPE, RMSE and bad-x (percent), averaged over images."""

from __future__ import annotations

import numpy as np

# The metrics every report draws from (evaluation protocols pick theirs, training logs its own few).
THRESHOLDS = (1, 2, 3, 5, 6, 8)  # bad-x: percent of pixels with an error over x px
NAMES = ("epe", "rmse", *(f"bad{t}" for t in THRESHOLDS))
TRAIN_THRESHOLDS = (1, 3, 5)  # what each training step logs beside its EPE


def image_metrics(pred: np.ndarray, gt: np.ndarray, mask: np.ndarray, thresholds=THRESHOLDS) -> dict | None:
    """Metrics of one image over `mask` (None when the mask is empty)."""
    m = mask & np.isfinite(gt) & np.isfinite(pred)
    if not m.any():
        return None
    err = np.abs(pred[m].astype(np.float64) - gt[m].astype(np.float64))
    out = {"epe": float(err.mean()), "rmse": float(np.sqrt((err**2).mean())), "pixels": int(m.sum())}
    for t in thresholds:
        out[f"bad{t}"] = float((err > t).mean() * 100.0)
    return out


def average(per_image: list[dict | None]) -> dict:
    """Mean of each metric over the images where the region is non-empty."""
    rows = [r for r in per_image if r is not None]
    if not rows:
        return {"images": 0}
    keys = [k for k in rows[0] if k != "pixels"]
    out = {k: float(np.mean([r[k] for r in rows])) for k in keys}
    out["images"] = len(rows)
    return out
