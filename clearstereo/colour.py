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


def disparity_png(disp: np.ndarray, value_range: tuple[float, float] | None = None) -> np.ndarray:
    """A colour image of a predicted disparity over `value_range` (default: its 1st to 99th percentile), with a
    colour bar below that states the range, so two maps can be read against each other."""
    if value_range is None:
        valid = disp[np.isfinite(disp)]
        value_range = (float(np.percentile(valid, 1)), float(np.percentile(valid, 99))) if valid.size else (0.0, 1.0)
    lo, hi = value_range
    hi = max(hi, lo + 1e-3)
    return with_colour_bar(colourise(np.where(np.isfinite(disp), disp, 0), lo, hi), lo, hi, "disparity px, black = none")


BAR_ROWS = 24  # the strip a colour bar adds below a map: the gradient, then its end values and what it shows


def with_colour_bar(img: np.ndarray, lo: float, hi: float, what: str) -> np.ndarray:
    """`img` (H, W, 3 uint8) with a strip below it: the colour map's gradient from lo to hi across the width and
    the two end values with what the colours show ("disparity px"); the map's own rows are unchanged."""
    from PIL import Image, ImageDraw

    h, w = img.shape[:2]
    strip = Image.new("RGB", (w, BAR_ROWS), (255, 255, 255))
    bar = colourise(np.linspace(lo, hi, max(w - 8, 1))[None, :].repeat(8, 0).clip(min=1e-6), lo, hi)
    strip.paste(Image.fromarray(bar), (4, 2))
    draw = ImageDraw.Draw(strip)
    left, right = f"{lo:.3g}", f"{hi:.3g}"
    draw.text((4, 11), left, fill=(0, 0, 0))
    draw.text((max(4, w - 4 - int(draw.textlength(right))), 11), right, fill=(0, 0, 0))
    middle_x = 12 + int(draw.textlength(left))
    if middle_x + draw.textlength(what) < w - 12 - draw.textlength(right):
        draw.text((middle_x, 11), what, fill=(90, 90, 90))
    return np.concatenate([img, np.asarray(strip)], axis=0)
