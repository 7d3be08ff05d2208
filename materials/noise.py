"""Periodic (tileable) noise for the procedural textures and surface maps: value noise, its fractal sum, streaks."""

from __future__ import annotations

import numpy as np


def _axis(res: int, n: int):
    x = np.arange(res) * n / res
    i0 = np.floor(x).astype(int)
    f = x - i0
    return i0 % n, (i0 + 1) % n, f * f * (3 - 2 * f)


def _rows(rng: np.random.Generator, res: int, cells: int, cells_x: int):
    """The grid drawn and interpolated down the rows: (res, cells_x), and the columns' cells and weights."""
    grid = rng.random((cells, cells_x))
    (r0, r1, fr), (c0, c1, fc) = _axis(res, cells), _axis(res, cells_x)
    rows = grid[r0] * (1 - fr)[:, None] + grid[r1] * fr[:, None]
    return rows, c0, c1, 1 - fc, fc


def periodic_value_noise(rng: np.random.Generator, res: int, cells: int, cells_x: int | None = None) -> np.ndarray:
    """Smooth periodic noise: a random `cells` (rows) x `cells_x` grid, bilinearly interpolated with smoothstep
    weights (cells_x defaults to cells)."""
    from clearstereo.materials.kernels import expand_columns

    rows, c0, c1, w0, w1 = _rows(rng, res, cells, cells if cells_x is None else cells_x)
    out = np.empty((res, res))
    expand_columns(rows, c0, c1, w0, w1, out)
    return out


def fbm(rng: np.random.Generator, res: int, cells: int, octaves: int = 5, gain: float = 0.55) -> np.ndarray:
    """Periodic fractal value noise in [0, 1]: octaves of cells doubling, amplitudes times `gain`, none finer than
    the image, summed in place (a room's maps are up to 4096 pixels square)."""
    from clearstereo.materials.kernels import add_expanded

    cells = min(cells, res)  # at least one octave, also on a texture smaller than the noise's first cells
    w, amp, total = np.zeros((res, res)), 1.0, 0.0
    for _ in range(octaves):
        if cells > res:
            break
        add_expanded(*_rows(rng, res, cells, cells), w, amp)
        total += amp
        amp *= gain
        cells *= 2
    w /= total
    return w


def fibres(rng, res: int, along: int, across: int) -> np.ndarray:
    """Streaks along u: noise with `across` cells down the rows and `along` cells across the columns."""
    return periodic_value_noise(rng, res, min(res, across), min(res, along))
