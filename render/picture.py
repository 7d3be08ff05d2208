"""Measures of an 8-bit picture that tell a camera's image from a renderer's: its noise (luma and chroma) and the
slope of its power spectrum, the same for a rendered view and a photograph (bench/picture_stats.py compares them).
"""

from __future__ import annotations

import numpy as np

from clearstereo.colour import LUMA

MAD_TO_SIGMA = 0.6745  # the median absolute value of a unit Gaussian
SLOPE_BAND = (0.05, 0.35)  # cycles a pixel: above the scene's layout, below the half-pixel the resampling blurs
FINE_BAND = (0.2, 0.5)  # cycles a pixel: the detail a denoiser smooths first


def noise_sigma(channel: np.ndarray) -> float:
    """The noise's standard deviation in `channel` (h, w), in its own units: the median absolute coefficient of
    the finest diagonal Haar wavelet band over 0.6745 (Donoho and Johnstone's estimator). Edges and texture
    weigh little in a median, so it reads the noise of a textured picture, not its contrast."""
    h, w = channel.shape[0] // 2 * 2, channel.shape[1] // 2 * 2
    c = np.asarray(channel[:h, :w], np.float64)
    hh = (c[0::2, 0::2] - c[0::2, 1::2] - c[1::2, 0::2] + c[1::2, 1::2]) / 2.0
    return float(np.median(np.abs(hh)) / MAD_TO_SIGMA)


def noise(img8: np.ndarray) -> dict[str, float]:
    """Luma and chroma noise of an RGB picture in 8-bit units: luma Rec. 709 of the encoded values; chroma the
    mean of the R - G and B - G differences' noise."""
    rgb = np.asarray(img8[..., :3], np.float64)
    chroma = (noise_sigma(rgb[..., 0] - rgb[..., 1]) + noise_sigma(rgb[..., 2] - rgb[..., 1])) / 2
    return {"luma": noise_sigma(rgb @ LUMA), "chroma": chroma}


def _luma_power(img: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The windowed power spectrum of the picture's luma and each coefficient's radial frequency (cycles a pixel)."""
    y = np.asarray(img[..., :3], np.float64) @ LUMA if img.ndim == 3 else np.asarray(img, np.float64)
    h, w = y.shape
    win = np.outer(np.hanning(h), np.hanning(w))
    p = np.abs(np.fft.fft2((y - y.mean()) * win)) ** 2
    fy, fx = np.meshgrid(np.fft.fftfreq(h), np.fft.fftfreq(w), indexing="ij")
    return p, np.hypot(fy, fx)


def fine_power(img: np.ndarray, reference: np.ndarray, band: tuple[float, float] = FINE_BAND) -> float:
    """The picture's luma power over `band` (cycles a pixel) over the reference's, same window: 1 when it holds the
    reference's fine detail, below 1 where it was smoothed away, above where noise was added."""
    (p, f), (q, _) = _luma_power(img), _luma_power(reference)
    sel = (f >= band[0]) & (f <= band[1])
    return float(p[sel].sum() / max(q[sel].sum(), 1e-30))


def spectrum_slope(img8: np.ndarray, band: tuple[float, float] = SLOPE_BAND) -> float:
    """The slope of log power against log frequency of the picture's luma (radially averaged, over `band` in
    cycles a pixel, a Hann window against the edges' leakage). Photographs of scenes fall near -2; a picture
    whose fine detail was smoothed away falls faster (more negative), one with white noise flattens."""
    p, f = _luma_power(img8)
    edges = np.geomspace(*band, 13)
    idx = np.digitize(f.ravel(), edges)
    mids, power = [], []
    for k in range(1, len(edges)):
        sel = idx == k
        if sel.any():
            mids.append(np.sqrt(edges[k - 1] * edges[k]))
            power.append(p.ravel()[sel].mean())
    return float(np.polyfit(np.log(mids), np.log(np.maximum(power, 1e-30)), 1)[0])


def penumbra_width(darkening: np.ndarray, mask: np.ndarray) -> float | None:
    """The mean width in pixels of the soft edges of the shadows in `darkening` (1 - lit with the occluders /
    lit without them) over `mask`: the pixels darkened 20-80 % of the umbra's darkening (the 90th percentile of
    those darkened 25 % or more) per pixel of the shadows' outline (where they cross half of it), over 0.6, the
    share of a linear ramp between 20 and 80 %. None where fewer than 20 pixels are in shadow or 10 on its outline."""
    shadowed = mask & (darkening >= 0.25)
    if shadowed.sum() < 20:
        return None
    umbra = float(np.percentile(darkening[shadowed], 90))
    ramp = mask & (darkening > 0.2 * umbra) & (darkening < 0.8 * umbra)
    half = mask & (darkening >= 0.5 * umbra)
    lit = mask & ~half
    outline = half & (np.roll(lit, 1, 0) | np.roll(lit, -1, 0) | np.roll(lit, 1, 1) | np.roll(lit, -1, 1))
    return float(ramp.sum() / outline.sum() / 0.6) if outline.sum() >= 10 else None
