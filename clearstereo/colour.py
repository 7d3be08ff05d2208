"""Colour shared across the package: sRGB transfer, luminance, and the colour maps of preview sheets,
`predict --png` and evaluation maps."""

from __future__ import annotations

import numpy as np

LUMA = np.array([0.2126, 0.7152, 0.0722])  # Rec. 709 luminance of linear RGB (and of 8-bit sRGB, as stats and benches take it)


def srgb_to_linear(x: np.ndarray) -> np.ndarray:
    return np.where(x <= 0.04045, x / 12.92, ((x + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)


# Anchor colours of a perceptually ordered map (violet -> blue -> cyan -> yellow -> red); invalid pixels black,
# so the low end is a clear violet, never near black (which would read as "no surface").
_ANCHORS = np.array(
    [
        [96, 48, 168],
        [70, 107, 227],
        [40, 188, 235],
        [50, 241, 152],
        [164, 252, 60],
        [238, 207, 58],
        [251, 128, 34],
        [208, 47, 5],
        [122, 4, 3],
    ],
    float,
)
CLASS_COLOURS = np.array([[140, 140, 140], [70, 130, 230], [240, 200, 40], [40, 220, 220]], np.uint8)  # 0..3


def colourise(disp: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """Colours from lo to hi; black where the value is <= 0 or not finite (no value)."""
    none = ~(np.isfinite(disp) & (disp > 0))
    t = np.clip((np.where(none, lo, disp) - lo) / max(hi - lo, 1e-6), 0, 1) * (len(_ANCHORS) - 1)
    i = np.minimum(t.astype(int), len(_ANCHORS) - 2)
    f = (t - i)[..., None]
    rgb = _ANCHORS[i] * (1 - f) + _ANCHORS[i + 1] * f
    rgb[none] = 0
    return rgb.astype(np.uint8)


def disparity_png(disp: np.ndarray) -> np.ndarray:
    """A colour image of a predicted disparity, spread over its 1st to 99th percentile."""
    valid = disp[np.isfinite(disp)]
    lo, hi = (float(np.percentile(valid, 1)), float(np.percentile(valid, 99))) if valid.size else (0.0, 1.0)
    return colourise(np.where(np.isfinite(disp), disp, 0), lo, max(hi, lo + 1e-3))
