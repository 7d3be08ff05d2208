"""The procedural maps' inner loops, compiled (numba): value noise widened from its interpolated rows to the
whole image in one pass. As numpy it took two gathers and three passes over the image, each a full image of
float64 (a 4096-pixel smudge map is 128 MB a pass). The arithmetic is numpy's, operation for operation (no fused
multiply-add, no fast-math): the maps keep their bits (tests/materials/test_maps.py holds them to the numpy)."""

from __future__ import annotations

from numba import njit


@njit(cache=True, nogil=True)
def expand_columns(rows, c0, c1, w0, w1, out):
    """out[i, j] = rows[i, c0[j]] * w0[j] + rows[i, c1[j]] * w1[j]."""
    for i in range(out.shape[0]):
        for j in range(out.shape[1]):
            out[i, j] = rows[i, c0[j]] * w0[j] + rows[i, c1[j]] * w1[j]


@njit(cache=True, nogil=True)
def add_expanded(rows, c0, c1, w0, w1, out, amp):
    """out[i, j] += amp * (rows[i, c0[j]] * w0[j] + rows[i, c1[j]] * w1[j]): one octave of a fractal sum."""
    for i in range(out.shape[0]):
        for j in range(out.shape[1]):
            out[i, j] += amp * (rows[i, c0[j]] * w0[j] + rows[i, c1[j]] * w1[j])
