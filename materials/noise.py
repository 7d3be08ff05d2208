"""Periodic (tileable) noise for the procedural textures and surface maps: value noise, its fractal sum, streaks."""

from __future__ import annotations

import numpy as np


def periodic_value_noise(rng: np.random.Generator, res: int, cells: int, cells_x: int | None = None) -> np.ndarray:
    """Smooth periodic noise: a random `cells` (rows) x `cells_x` grid, bilinearly interpolated with smoothstep
    weights (cells_x defaults to cells)."""
    cells_x = cells if cells_x is None else cells_x
    grid = rng.random((cells, cells_x))

    def axis(n):
        x = np.arange(res) * n / res
        i0 = np.floor(x).astype(int)
        f = x - i0
        return i0 % n, (i0 + 1) % n, f * f * (3 - 2 * f)

    (r0, r1, fr), (c0, c1, fc) = axis(cells), axis(cells_x)
    rows = grid[r0] * (1 - fr)[:, None] + grid[r1] * fr[:, None]
    # rows[:, c0] * (1 - fc) + rows[:, c1] * fc, in place: the same sums, half the time of the expression
    out = np.take(rows, c0, axis=1)
    out *= 1 - fc
    right = np.take(rows, c1, axis=1)
    right *= fc
    out += right
    return out


def fbm(rng: np.random.Generator, res: int, cells: int, octaves: int = 5, gain: float = 0.55) -> np.ndarray:
    """Periodic fractal value noise in [0, 1]."""
    cells = min(cells, res)  # at least one octave, also on a texture smaller than the noise's first cells
    w, amp, total = np.zeros((res, res)), 1.0, 0.0
    for _ in range(octaves):
        if cells > res:
            break
        w += amp * periodic_value_noise(rng, res, cells)
        total += amp
        amp *= gain
        cells *= 2
    return w / total


def fibres(rng, res: int, along: int, across: int) -> np.ndarray:
    """Streaks along u: noise with `across` cells down the rows and `along` cells across the columns."""
    return periodic_value_noise(rng, res, min(res, across), min(res, along))
