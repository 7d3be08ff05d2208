"""Exact ray casting on the scene's triangles.

Embree (float32) finds which triangle a ray hits first; the hit distance is then recomputed in float64 from
that triangle's plane. The triangles are the float32 vertices every renderer receives, so the answer is the
exact first hit of the rendered geometry up to float64 rounding, and does not depend on Embree's float32 error.

Faces closer together than Embree can tell apart (float32: about 1e-7 of the coordinates) are found by
`near_hits`: every triangle a ray crosses inside a short window around a known hit, tested in float64 on
candidates from a multi-level grid of triangle bounding boxes.
"""

from __future__ import annotations

import numpy as np

from clearstereo.scenes.geometry.mesh import TriangleMesh


class RayCaster:
    def __init__(self, meshes: list[TriangleMesh]):
        from clearstereo.scenes.geometry.embree import Triangles  # numba: loaded by the first ground truth

        tris = [m.triangles for m in meshes]
        counts = [len(t) for t in tris]
        self.tri = np.concatenate(tris) if tris else np.zeros((0, 3, 3))
        self.owner = np.repeat(np.arange(len(meshes), dtype=np.int64), counts)
        self.v0 = self.tri[:, 0]
        self.normal = np.cross(self.tri[:, 1] - self.v0, self.tri[:, 2] - self.v0)
        self._grid: _TriangleGrid | None = None
        self._scene = Triangles(self.tri)  # an empty scene misses every ray

    def exact_t(self, prim: np.ndarray, origins: np.ndarray, dirs: np.ndarray) -> np.ndarray:
        """Float64 distance along `dirs` from `origins` to the plane of triangle `prim` (inf where prim < 0)."""
        from clearstereo.groundtruth.kernels import plane_t  # numba: loaded by the first ground truth, not by every import

        return plane_t(prim, self.normal, self.v0, origins, dirs)

    def intersect(self, origins: np.ndarray, dirs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """First hit of each ray: (t float64, primitive index int64, -1 where nothing is hit)."""
        prim = self.first_prims(origins, dirs)
        return self.exact_t(prim, origins, dirs), prim

    def occluded(self, origins: np.ndarray, dirs: np.ndarray, tfar: float) -> np.ndarray:
        """True where something is hit before tfar (origins: one per ray, or one for all)."""
        return self._scene.occluded(origins, dirs, tfar)

    def near_hits(self, origins: np.ndarray, dirs: np.ndarray, t_lo: np.ndarray, t_hi: np.ndarray):
        """Every (ray, triangle) crossing with t_lo <= t <= t_hi, by float64 Moller-Trumbore (edges included).
        Windows are short (a restart distance): candidates are the triangles whose boxes hold the window's
        midpoint, widened by the window's half length. Returns (ray index, primitive, t)."""
        n = len(origins)
        if n == 0 or not len(self.tri):
            return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0)
        from clearstereo.groundtruth.kernels import window_crossings, window_halves

        half = window_halves(dirs, t_lo, t_hi)
        reach = float(half.max()) * 1.01 + 1e-12
        if self._grid is None or self._grid.margin < reach:
            # a margin well above this one: windows grow with distance as a walk goes on, and a build costs more
            # than most queries
            self._grid = _TriangleGrid(self.tri, self.normal, margin=max(8 * reach, 2 * (self._grid.margin if self._grid else 0.0)))
        grid = self._grid
        return window_crossings(grid.packed, grid.unit_normal, grid.plane, self.tri, origins, dirs, half, t_lo, t_hi)

    def first_prims(self, origins: np.ndarray, dirs: np.ndarray) -> np.ndarray:
        """The triangle each ray hits first (Embree's answer, -1 where none), without its distance."""
        return self._scene.first_hits(origins, dirs)[0]


class _TriangleGrid:
    """Multi-level grid: each triangle is listed in the cells its box (widened by `margin`) overlaps and its
    plane passes near, at the finest level where the box spans at most 16 cells per axis (walls and floors
    go to coarse levels, small facets to fine ones), so a point query returns few candidates whatever the
    triangle sizes and shapes (long slivers of a cylinder too)."""

    PER_AXIS = 16
    OFFSET = 1 << 20  # cell indices are shifted to be non-negative and packed into one int64 key

    def __init__(self, tri: np.ndarray, normal: np.ndarray, margin: float):
        """`normal`: each triangle's (v1 - v0) x (v2 - v0), the caster's."""
        from clearstereo.groundtruth.kernels import cells_near

        self.margin = margin
        lo = np.minimum(np.minimum(tri[:, 0], tri[:, 1]), tri[:, 2]) - margin  # tri.min(1), five times faster
        hi = np.maximum(np.maximum(tri[:, 0], tri[:, 1]), tri[:, 2]) + margin
        normal = normal / np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-300)
        self.unit_normal, self.plane = normal, np.einsum("ij,ij->i", normal, tri[:, 0])
        size = (hi - lo).max(1)
        extent = float(np.abs(np.concatenate([lo, hi])).max())
        self.base = max(float(np.median(size)), extent / (self.OFFSET >> 1), 1e-9)  # keys stay within 21 bits
        level = np.maximum(np.ceil(np.log(size / (self.base * (self.PER_AXIS - 1))) / np.log(4.0)), 0).astype(np.int64)
        # Packed for the compiled lookup (kernels.window_crossings), the levels one after another: cell sizes,
        # where each level's rows start, each row's cell key (sorted within a level) and where its triangles
        # start in the triangle ids.
        cells, level_first, keys, first, tri_ids, listed = [], [0], [], [], [], 0
        for lev in np.unique(level):
            ids = np.nonzero(level == lev)[0]
            cell = self.base * 4.0**lev
            a, b = np.floor(lo[ids] / cell).astype(np.int64), np.floor(hi[ids] / cell).astype(np.int64)
            owner, k = cells_near(a, b - a + 1, tri[ids], normal[ids], cell, cell * 0.8661 + margin, self.OFFSET)
            order = np.argsort(k, kind="stable")
            k = k[order]
            row_first = np.flatnonzero(np.r_[True, k[1:] != k[:-1]])  # a row per cell: where its triangles start
            row_keys = k[row_first]
            cells.append(cell)
            level_first.append(level_first[-1] + len(row_keys))
            keys.append(row_keys)
            first.append(listed + row_first)
            tri_ids.append(ids[owner[order]])
            listed += len(order)
        first.append([listed])
        self.packed = (np.array(cells), np.array(level_first), *map(np.concatenate, (keys, first, tri_ids)), self.OFFSET)
