"""The paper's augmentation (RAFT-Stereo recipe): colour jitter, eraser, scale/stretch, crop, y-jitter.

Dense ground truth (SceneFlow, clearstereo) gets asymmetric colour, stretch and bilinear GT resizing; sparse
ground truth (KITTI, Middlebury, ETH3D, Booster) gets milder symmetric colour, no stretch, and GT re-splatted
to the nearest pixels. Every random choice comes from the `rng` passed in.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from PIL import Image, ImageEnhance


@dataclass
class AugmentConfig:
    crop: tuple[int, int] = (320, 736)  # (H, W)
    min_scale: float = -0.2  # log2 range of the random scale
    max_scale: float = 0.4
    stretch_prob: float = 0.8
    max_stretch: float = 0.2
    spatial_prob: float = 1.0
    saturation: tuple[float, float] = (0.0, 1.4)
    asymmetric_prob: float = 0.2
    eraser_prob: float = 0.5
    yjitter: bool = True

    def __post_init__(self):
        if self.crop[0] % 8 or self.crop[1] % 8:
            raise ValueError("crop: height and width must be multiples of 8")


def _jitter(img: Image.Image, rng: np.random.Generator, brightness: float, contrast: float, saturation, hue: float) -> Image.Image:
    img = ImageEnhance.Brightness(img).enhance(rng.uniform(max(0, 1 - brightness), 1 + brightness))
    img = ImageEnhance.Contrast(img).enhance(rng.uniform(max(0, 1 - contrast), 1 + contrast))
    img = ImageEnhance.Color(img).enhance(rng.uniform(*saturation))
    shift = rng.uniform(-hue, hue)
    if shift:
        hsv = np.asarray(img.convert("HSV")).copy()
        hsv[..., 0] = (hsv[..., 0].astype(np.int16) + int(round(shift * 255))) % 256
        img = Image.fromarray(hsv, "HSV").convert("RGB")
    return img


def color_transform(left: np.ndarray, right: np.ndarray, rng: np.random.Generator, sparse: bool, cfg: AugmentConfig):
    if sparse:
        params = dict(brightness=0.3, contrast=0.3, saturation=(0.7, 1.3), hue=0.3 / 3.14)
        asymmetric = False
    else:
        params = dict(brightness=0.4, contrast=0.4, saturation=cfg.saturation, hue=0.5 / 3.14)
        asymmetric = rng.random() < cfg.asymmetric_prob
    if asymmetric:
        return (np.asarray(_jitter(Image.fromarray(left), rng, **params)), np.asarray(_jitter(Image.fromarray(right), rng, **params)))
    both = np.asarray(_jitter(Image.fromarray(np.concatenate([left, right], axis=0)), rng, **params))
    return both[: left.shape[0]], both[left.shape[0] :]


def eraser(right: np.ndarray, rng: np.random.Generator, prob: float) -> np.ndarray:
    """Occlusion simulation: 1-2 boxes of 50-100 px on the right image, filled with its mean colour."""
    if rng.random() >= prob:
        return right
    right = right.copy()
    h, w = right.shape[:2]
    mean = right.reshape(-1, 3).mean(axis=0)
    for _ in range(int(rng.integers(1, 3))):
        x0, y0 = int(rng.integers(0, w)), int(rng.integers(0, h))
        dx, dy = int(rng.integers(50, 100)), int(rng.integers(50, 100))
        right[y0 : y0 + dy, x0 : x0 + dx] = mean
    return right


def _resize_image(a: np.ndarray, w: int, h: int) -> np.ndarray:
    return np.asarray(Image.fromarray(a).resize((w, h), Image.BILINEAR))


def _resize_dense(disp: np.ndarray, valid: np.ndarray, w: int, h: int, sx: float) -> tuple[np.ndarray, np.ndarray]:
    d = np.asarray(Image.fromarray(disp.astype(np.float32), "F").resize((w, h), Image.BILINEAR)) * sx
    v = np.asarray(Image.fromarray(valid.astype(np.uint8) * 255).resize((w, h), Image.NEAREST)) > 127
    return d.astype(np.float32), v


def _resize_sparse(disp: np.ndarray, valid: np.ndarray, w: int, h: int, sx: float, sy: float) -> tuple[np.ndarray, np.ndarray]:
    """Splat each valid GT pixel to its nearest target pixel (interpolating sparse GT would invent values)."""
    ys, xs = np.nonzero(valid)
    xt = np.round(xs * sx).astype(int)
    yt = np.round(ys * sy).astype(int)
    keep = (xt >= 0) & (xt < w) & (yt >= 0) & (yt < h)
    out = np.zeros((h, w), np.float32)
    v = np.zeros((h, w), bool)
    out[yt[keep], xt[keep]] = disp[ys[keep], xs[keep]] * sx
    v[yt[keep], xt[keep]] = True
    return out, v


def augment(sample: dict, rng: np.random.Generator, cfg: AugmentConfig) -> dict:
    """Returns a new sample cropped to cfg.crop (left, right uint8; disp float32; valid bool)."""
    left, right, disp, valid = sample["left"], sample["right"], sample["disp"], sample["valid"]
    sparse = bool(sample.get("sparse", False))
    left, right = color_transform(left, right, rng, sparse, cfg)
    right = eraser(right, rng, cfg.eraser_prob)
    ch, cw = cfg.crop
    h, w = left.shape[:2]
    min_scale = max((ch + 8) / h, (cw + 8) / w)  # the crop (with y-jitter margin) must fit
    scale = 2 ** rng.uniform(cfg.min_scale, cfg.max_scale)
    sx = sy = scale
    if not sparse and rng.random() < cfg.stretch_prob:
        sx *= 2 ** rng.uniform(-cfg.max_stretch, cfg.max_stretch)
        sy *= 2 ** rng.uniform(-cfg.max_stretch, cfg.max_stretch)
    sx, sy = max(sx, min_scale), max(sy, min_scale)
    if rng.random() < cfg.spatial_prob or min_scale > 1:
        nw, nh = int(round(w * sx)), int(round(h * sy))
        sx, sy = nw / w, nh / h
        left, right = _resize_image(left, nw, nh), _resize_image(right, nw, nh)
        disp, valid = _resize_sparse(disp, valid, nw, nh, sx, sy) if sparse else _resize_dense(disp, valid, nw, nh, sx)
    h, w = left.shape[:2]
    margin = 2 if cfg.yjitter else 0
    y0 = int(rng.integers(margin, h - ch - margin + 1))
    x0 = int(rng.integers(0, w - cw + 1))
    y1 = y0 + (int(rng.integers(-2, 3)) if cfg.yjitter else 0)  # imperfect rectification on the right image
    return {
        "left": np.ascontiguousarray(left[y0 : y0 + ch, x0 : x0 + cw]),
        "right": np.ascontiguousarray(right[y1 : y1 + ch, x0 : x0 + cw]),
        "disp": np.ascontiguousarray(disp[y0 : y0 + ch, x0 : x0 + cw]),
        "valid": np.ascontiguousarray(valid[y0 : y0 + ch, x0 : x0 + cw]),
    }
