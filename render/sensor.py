"""A colour camera's sensor and image pipeline, from the exposed linear image to the developed one: the lens
(vignetting, blur), a Bayer colour filter array (RGGB) that keeps one channel a photosite, shot and read noise
per photosite at the gain the metering chose, demosaicing (bilinear, or Malvar, He and Cutler's
gradient-corrected interpolation, ICASSP 2004), the white balance after it, and an optional chroma noise
reduction (a blur of the colour difference to luma, luma untouched), as a camera's processor does. The JPEG
step, on the 8-bit image, is `jpeg`.

Why a mosaic: noise drawn per RGB pixel is white in every channel and twice as strong in colour as in luma,
which no camera shows; through a mosaic and its interpolation the colour noise is correlated in space and, after
the camera's chroma smoothing, weaker than the luma noise (as in the photographs of stereo datasets).
"""

from __future__ import annotations

import io

import numpy as np

from clearstereo.colour import LUMA

# RGGB: which channel each photosite of a 2x2 tile records (row, column) -> channel
RGGB = ((0, 1), (1, 2))

# Malvar-He-Cutler's 5x5 filters (x 1/8) on the mosaic: green where red or blue was recorded; red (blue) at a
# green photosite whose row holds red (blue) photosites, and whose column does; red at blue (blue at red).
_G_AT_RB = np.array([[0, 0, -1, 0, 0], [0, 0, 2, 0, 0], [-1, 2, 4, 2, -1], [0, 0, 2, 0, 0], [0, 0, -1, 0, 0]]) / 8.0
_AT_G_ROW = np.array([[0, 0, 0.5, 0, 0], [0, -1, 0, -1, 0], [-1, 4, 5, 4, -1], [0, -1, 0, -1, 0], [0, 0, 0.5, 0, 0]]) / 8.0
_AT_G_COL = _AT_G_ROW.T
_AT_OPPOSITE = np.array([[0, 0, -1.5, 0, 0], [0, 2, 0, 2, 0], [-1.5, 0, 6, 0, -1.5], [0, 2, 0, 2, 0], [0, 0, -1.5, 0, 0]]) / 8.0
# bilinear: the same channel's recorded neighbours averaged (green: four; red and blue: two or four)
_BILINEAR_G = np.array([[0, 1, 0], [1, 4, 1], [0, 1, 0]]) / 4.0
_BILINEAR_RB = np.array([[1, 2, 1], [2, 4, 2], [1, 2, 1]]) / 4.0


def channel_of_photosites(h: int, w: int) -> np.ndarray:
    """(h, w) int: the channel (0 R, 1 G, 2 B) each photosite records under the RGGB filter."""
    tile = np.array(RGGB)
    return np.tile(tile, ((h + 1) // 2, (w + 1) // 2))[:h, :w]


def mosaic(rgb: np.ndarray) -> np.ndarray:
    """(h, w) raw image: each photosite's own channel of `rgb` (h, w, 3)."""
    ch = channel_of_photosites(*rgb.shape[:2])
    return np.take_along_axis(rgb[..., :3], ch[..., None], axis=-1)[..., 0]


def _filter(img: np.ndarray, k: np.ndarray) -> np.ndarray:
    """`img` (h, w) correlated with the odd, symmetric kernel `k`, mirrored at the edges without repeating the edge
    photosite ('reflect'), which keeps the filter array's parity."""
    r = k.shape[0] // 2
    p = np.pad(img, r, mode="reflect")
    h, w = img.shape
    out = np.zeros_like(img)
    for (i, j), c in np.ndenumerate(k):
        if c:
            out += c * p[i : i + h, j : j + w]
    return out


def demosaic(raw: np.ndarray, method: str = "malvar") -> np.ndarray:
    """(h, w, 3) from the RGGB mosaic `raw` (h, w): the recorded channel kept at each photosite, the other two
    interpolated. h and w of at least 3 (bilinear) or 5 (malvar)."""
    h, w = raw.shape
    ch = channel_of_photosites(h, w)
    rows = (np.arange(h) % 2)[:, None]  # 0: a red row (R G R G), 1: a blue row (G B G B)
    out = np.empty((h, w, 3), raw.dtype)
    if method == "bilinear":
        for c, k in ((0, _BILINEAR_RB), (1, _BILINEAR_G), (2, _BILINEAR_RB)):
            out[..., c] = _filter(np.where(ch == c, raw, 0.0), k)
        return out
    if method != "malvar":
        raise ValueError(f"demosaic: expected 'bilinear' or 'malvar', got {method!r}")
    g_at, row, col, opp = (_filter(raw, k) for k in (_G_AT_RB, _AT_G_ROW, _AT_G_COL, _AT_OPPOSITE))
    green = ch == 1
    out[..., 1] = np.where(green, raw, g_at)
    # red: recorded at R; at a green site, from its row in a red row and from its column in a blue row; at B, opposite
    out[..., 0] = np.where(ch == 0, raw, np.where(green, np.where(rows == 0, row, col), opp))
    out[..., 2] = np.where(ch == 2, raw, np.where(green, np.where(rows == 1, row, col), opp))
    return out


def photosite_noise(raw: np.ndarray, shot: float, read: float, rng: np.random.Generator) -> np.ndarray:
    """Shot noise (variance `shot` x signal, the signal in exposed units, 1 = white) and read noise (standard
    deviation `read`), each photosite its own draw."""
    sd = np.sqrt(shot * np.maximum(raw, 0.0) + read**2)
    return raw + sd * rng.standard_normal(raw.shape)


def vignette_and_blur(img: np.ndarray, vignetting: float, blur_px: float) -> np.ndarray:
    """The lens: a radial fall-off to 1 - `vignetting` at the corners, then a Gaussian blur of `blur_px`."""
    h, w = img.shape[:2]
    y, x = np.mgrid[0:h, 0:w]
    r2 = (((x + 0.5) - w / 2) ** 2 + ((y + 0.5) - h / 2) ** 2) / ((w / 2) ** 2 + (h / 2) ** 2)
    return gaussian_blur(img[..., :3] * (1.0 - vignetting * r2)[..., None], blur_px)


def gaussian_blur(img: np.ndarray, sigma: float) -> np.ndarray:
    """(h, w, c) blurred by a separable Gaussian of `sigma` pixels, mirrored at the edges."""
    if sigma <= 0:
        return img
    r = max(1, int(np.ceil(3 * sigma)))
    k = np.exp(-0.5 * (np.arange(-r, r + 1) / sigma) ** 2)
    k /= k.sum()
    out = np.pad(img, ((r, r), (r, r), (0, 0)), mode="reflect")
    out = sum(k[i] * out[i : i + img.shape[0]] for i in range(2 * r + 1))  # rows
    return sum(k[i] * out[:, i : i + img.shape[1]] for i in range(2 * r + 1))  # columns


def chroma_denoise(rgb: np.ndarray, sigma: float) -> np.ndarray:
    """The colour difference to luma (Rec. 709) blurred by `sigma` pixels, the luma kept exactly."""
    if sigma <= 0:
        return rgb
    luma = (rgb @ LUMA)[..., None]
    return luma + gaussian_blur(rgb - luma, sigma)


def capture(exposed: np.ndarray, gains: np.ndarray, sensor: dict, rng: np.random.Generator) -> np.ndarray:
    """The linear, white-balanced RGB image a colour camera makes of `exposed` (linear camera RGB, before white
    balance): lens, mosaic, noise per photosite, demosaicing, the white balance `gains`, chroma smoothing."""
    lens = vignette_and_blur(exposed, sensor["vignetting"], sensor["blur_px"])
    raw = photosite_noise(mosaic(lens), sensor["shot"], sensor["read"], rng)
    rgb = demosaic(raw, sensor["demosaic"]) * gains
    return chroma_denoise(rgb, sensor.get("chroma_denoise_px", 0.0))


def jpeg(img8: np.ndarray, quality: int) -> np.ndarray:
    """The 8-bit image through a JPEG at `quality` (libjpeg's scale, 1-95) with the chroma at half resolution
    (4:2:0, as cameras write it), decoded again."""
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(img8).save(buf, format="JPEG", quality=int(quality), subsampling=2)
    buf.seek(0)
    return np.asarray(Image.open(buf).convert("RGB"))
