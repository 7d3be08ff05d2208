"""Procedural textures as linear-RGB float32 arrays; both backends receive the same pixels."""

from __future__ import annotations

import numpy as np

from clearstereo.materials.spec import Texture


def _periodic_value_noise(rng: np.random.Generator, res: int, cells: int) -> np.ndarray:
    """Smooth periodic noise: a random `cells` x `cells` grid, bilinearly interpolated with smoothstep weights."""
    grid = rng.random((cells, cells))
    x = np.arange(res) * cells / res
    i0 = np.floor(x).astype(int)
    f = x - i0
    f = f * f * (3 - 2 * f)
    i1 = (i0 + 1) % cells
    i0 %= cells
    rows = grid[i0] * (1 - f)[:, None] + grid[i1] * f[:, None]
    return rows[:, i0] * (1 - f)[None, :] + rows[:, i1] * f[None, :]


def texture_image(tex: Texture, base_dir: str | None = None) -> np.ndarray:
    """(res, res, 3) float32 linear RGB. Row 0 is the top of the image (v = 1)."""
    res = tex.resolution
    c0, c1 = np.asarray(tex.colors[0], np.float64), np.asarray(tex.colors[1], np.float64)
    v, u = np.meshgrid((np.arange(res)[::-1] + 0.5) / res, (np.arange(res) + 0.5) / res, indexing="ij")
    if tex.kind == "checker":
        n = max(1, int(round(tex.scale)))  # whole cells so the texture tiles seamlessly
        w = ((np.floor(u * n) + np.floor(v * n)) % 2).astype(np.float64)
    elif tex.kind == "stripes":
        n = max(1, int(round(tex.scale)))
        a = np.deg2rad(tex.angle)
        # Only angles whose direction has integer period counts tile exactly; round to 0/90 degrees otherwise.
        phase = u if abs(np.cos(a)) >= abs(np.sin(a)) else v
        w = 0.5 + 0.5 * np.sin(2 * np.pi * n * phase)
    elif tex.kind == "noise":
        rng = np.random.default_rng(tex.seed)
        w = np.zeros((res, res))
        amp, total = 1.0, 0.0
        cells = max(2, int(round(tex.scale)))
        for _ in range(5):  # fractal octaves: fine detail gives stereo matching something to hold on to
            if cells > res:
                break
            w += amp * _periodic_value_noise(rng, res, cells)
            total += amp
            amp *= 0.55
            cells *= 2
        w /= total
        w = np.clip((w - w.mean()) * 2.5 + 0.5, 0, 1)
    elif tex.kind == "image":
        from pathlib import Path

        from PIL import Image

        p = Path(tex.path)
        if base_dir is not None and not p.is_absolute():
            p = Path(base_dir) / p
        try:
            img = Image.open(p).convert("RGB").resize((res, res), Image.BICUBIC)
        except OSError as e:
            raise ValueError(f"texture.path: cannot read image {str(p)!r}: {e}") from None
        srgb = np.asarray(img, dtype=np.float64) / 255.0
        return srgb_to_linear(srgb).astype(np.float32)
    else:  # pragma: no cover - Literal-checked on load
        raise ValueError(f"texture.kind: unknown {tex.kind!r}")
    return (c0 * (1 - w[..., None]) + c1 * w[..., None]).astype(np.float32)


def srgb_to_linear(x: np.ndarray) -> np.ndarray:
    return np.where(x <= 0.04045, x / 12.92, ((x + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)
