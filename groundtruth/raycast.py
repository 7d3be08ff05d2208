"""Exact ray casting on the scene's triangles.

Embree (float32) finds which triangle a ray hits first; the hit distance is then recomputed in float64 from
that triangle's plane. The triangles are the float32 vertices every renderer receives, so the answer is the
exact first hit of the rendered geometry up to float64 rounding, and does not depend on Embree's float32 error.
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
