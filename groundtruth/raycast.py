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

from clearstereo.scenes.mesh import TriangleMesh


class RayCaster:
    def __init__(self, meshes: list[TriangleMesh]):
        tris = [m.triangles for m in meshes]
        counts = [len(t) for t in tris]
        self.tri = np.concatenate(tris) if tris else np.zeros((0, 3, 3))
        self.owner = np.repeat(np.arange(len(meshes), dtype=np.int64), counts)
        self.v0 = self.tri[:, 0]
        self.normal = np.cross(self.tri[:, 1] - self.v0, self.tri[:, 2] - self.v0)
        self._scene = None
        self._grid: _TriangleGrid | None = None
        if len(self.tri):
            from embreex import rtcore_scene
            from embreex.mesh_construction import TriangleMesh as EmbreeMesh

            self._scene = rtcore_scene.EmbreeScene()
            EmbreeMesh(self._scene, np.ascontiguousarray(self.tri, dtype=np.float32))

    def exact_t(self, prim: np.ndarray, origins: np.ndarray, dirs: np.ndarray) -> np.ndarray:
        """Float64 distance along `dirs` from `origins` to the plane of triangle `prim` (prim >= 0)."""
        n = self.normal[prim]
        return np.einsum("ij,ij->i", n, self.v0[prim] - origins) / np.einsum("ij,ij->i", n, dirs)

    def intersect(self, origins: np.ndarray, dirs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """First hit of each ray: (t float64, primitive index int64, -1 where nothing is hit)."""
        n = len(origins)
        t = np.full(n, np.inf)
        if self._scene is None or n == 0:
            return t, np.full(n, -1, dtype=np.int64)
        prim = np.asarray(
            self._scene.run(np.ascontiguousarray(origins, np.float32), np.ascontiguousarray(dirs, np.float32)),
            dtype=np.int64,
        )
        hit = prim >= 0
        t[hit] = self.exact_t(prim[hit], origins[hit], dirs[hit])
        return t, prim

    def occluded(self, origins: np.ndarray, dirs: np.ndarray, tfar: float) -> np.ndarray:
        """True where something is hit with 0 < t < tfar."""
        if self._scene is None or len(origins) == 0:
            return np.zeros(len(origins), dtype=bool)
        res = self._scene.run(
            np.ascontiguousarray(origins, np.float32),
            np.ascontiguousarray(dirs, np.float32),
            dists=np.full(len(origins), tfar, np.float32),
            query="OCCLUDED",
        )
        return np.asarray(res) != -1

    def near_hits(self, origins: np.ndarray, dirs: np.ndarray, t_lo: np.ndarray, t_hi: np.ndarray):
        """Every (ray, triangle) crossing with t_lo <= t <= t_hi, by float64 Moller-Trumbore (edges included).
        Windows are short (a restart distance): candidates are the triangles whose boxes hold the window's
        midpoint, widened by the window's half length. Returns (ray index, primitive, t)."""
        n = len(origins)
        if n == 0 or not len(self.tri):
            return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0)
        half = 0.5 * (t_hi - t_lo) * np.linalg.norm(dirs, axis=1)
        reach = float(half.max()) * 1.01 + 1e-12
        if self._grid is None or self._grid.margin < reach:
            # a margin well above this one: windows grow with distance as a walk goes on, and a build costs more
            # than most queries
            self._grid = _TriangleGrid(self.tri, margin=max(8 * reach, 2 * (self._grid.margin if self._grid else 0.0)))
        mid = origins + (0.5 * (t_lo + t_hi))[:, None] * dirs
        ray, prim = self._grid.candidates(mid)
        # the plane's distance from the window's midpoint first: cheap, and most candidates fail it
        off = np.einsum("ij,ij->i", self._grid.unit_normal[prim], mid[ray]) - self._grid.plane[prim]
        near = np.abs(off) <= half[ray] * 1.01 + 1e-12
        ray, prim = ray[near], prim[near]
        t = _moller_trumbore(self.tri[prim], origins[ray], dirs[ray])
        ok = (t >= t_lo[ray]) & (t <= t_hi[ray])
        return ray[ok], prim[ok], t[ok]


def _moller_trumbore(tri: np.ndarray, o: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Float64 ray-triangle distance per row (inf where the ray misses; edges and vertices count as hits)."""
    e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    p = np.cross(d, e2)
    det = np.einsum("ij,ij->i", p, e1)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / det
        s = o - tri[:, 0]
        u = np.einsum("ij,ij->i", s, p) * inv
        q = np.cross(s, e1)
        v = np.einsum("ij,ij->i", d, q) * inv
        t = np.einsum("ij,ij->i", e2, q) * inv
    ok = (det != 0) & (u >= 0) & (v >= 0) & (u + v <= 1)
    return np.where(ok, t, np.inf)


def _near_triangle(p: np.ndarray, tri: np.ndarray, n: np.ndarray, r: float) -> np.ndarray:
    """Conservative: False only where point p is farther than r from triangle tri (unit normal n): off its
    plane by more than r, or more than r outside one of its edges within the plane."""
    ok = np.abs(np.einsum("ij,ij->i", n, p - tri[:, 0])) <= r
    for a, b in ((0, 1), (1, 2), (2, 0)):
        edge = tri[:, b] - tri[:, a]
        out = np.cross(edge, n)  # in the plane, pointing away from the third vertex for either winding below
        out *= np.sign(np.einsum("ij,ij->i", out, tri[:, a] - tri[:, 3 - a - b]))[:, None]
        out /= np.maximum(np.linalg.norm(out, axis=1, keepdims=True), 1e-300)
        ok &= np.einsum("ij,ij->i", out, p - tri[:, a]) <= r
    return ok


class _TriangleGrid:
    """Multi-level grid: each triangle is listed in the cells its box (widened by `margin`) overlaps and its
    plane passes near, at the finest level where the box spans at most 16 cells per axis (walls and floors
    go to coarse levels, small facets to fine ones), so a point query returns few candidates whatever the
    triangle sizes and shapes (long slivers of a cylinder too)."""

    PER_AXIS = 16
    OFFSET = 1 << 20  # cell indices are shifted to be non-negative and packed into one int64 key

    def __init__(self, tri: np.ndarray, margin: float):
        self.margin = margin
        lo, hi = tri.min(1) - margin, tri.max(1) + margin
        normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-300)
        self.unit_normal, self.plane = normal, np.einsum("ij,ij->i", normal, tri[:, 0])
        size = (hi - lo).max(1)
        extent = float(np.abs(np.concatenate([lo, hi])).max())
        self.base = max(float(np.median(size)), extent / (self.OFFSET >> 1), 1e-9)  # keys stay within 21 bits
        level = np.maximum(np.ceil(np.log(size / (self.base * (self.PER_AXIS - 1))) / np.log(4.0)), 0).astype(np.int64)
        self.levels = []
        for lev in np.unique(level):
            ids = np.nonzero(level == lev)[0]
            cell = self.base * 4.0**lev
            a, b = np.floor(lo[ids] / cell).astype(np.int64), np.floor(hi[ids] / cell).astype(np.int64)
            count = b - a + 1
            total = count.prod(1)
            owner = np.repeat(np.arange(len(ids)), total)
            k = np.arange(len(owner)) - np.repeat(np.cumsum(total) - total, total)  # index within each box
            cx, rest = k % count[owner, 0], k // count[owner, 0]
            cy, cz = rest % count[owner, 1], rest // count[owner, 1]
            ijk = a[owner] + np.stack([cx, cy, cz], 1)
            near = _near_triangle((ijk + 0.5) * cell, tri[ids[owner]], normal[ids[owner]], cell * 0.8661 + margin)
            owner, keys = owner[near], self._key(ijk[near])
            order = np.argsort(keys, kind="stable")
            self.levels.append((cell, keys[order], ids[owner[order]]))

    def _key(self, ijk: np.ndarray) -> np.ndarray:
        ijk = ijk + self.OFFSET
        return (ijk[:, 0] << 42) | (ijk[:, 1] << 21) | ijk[:, 2]

    def candidates(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rays, prims = [], []
        for cell, keys, tri_ids in self.levels:
            q = self._key(np.floor(points / cell).astype(np.int64))
            start, stop = np.searchsorted(keys, q, "left"), np.searchsorted(keys, q, "right")
            count = stop - start
            ray = np.repeat(np.arange(len(points)), count)
            k = np.arange(len(ray)) - np.repeat(np.cumsum(count) - count, count)
            rays.append(ray)
            prims.append(tri_ids[start[ray] + k])
        return np.concatenate(rays), np.concatenate(prims)
