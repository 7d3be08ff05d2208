"""Walking along rays through the rendered triangles: the next face after a known hit (exact in float64 where
Embree's float32 cannot order faces), and past the holes of cut-out materials. The labels
(`groundtruth.compute`) are made of these walks."""

from __future__ import annotations

import numpy as np

from clearstereo.groundtruth.raycast import RayCaster
from clearstereo.materials.spec import Material
from clearstereo.materials.surface_maps import opacity_at
from clearstereo.scenes.geometry.mesh import TriangleMesh

# Walking along a ray, Embree resumes RESTART * max(t, 1) past each hit (its float32 cannot order closer faces);
# every face inside that gap is found in float64 by `RayCaster.near_hits` instead, so none is skipped.
RESTART = 1e-5
SAME_CROSSING = 1e-9  # relative: hits of one object this close are one crossing (a ray through a shared edge)
RECENT = 16  # faces remembered per ray so that none is counted twice
MAX_HOLES = 64  # cut-out holes passed along one ray before it counts as a miss (a stack of leaves)


def next_hits(caster: RayCaster, o, d, t_cur, seen_prim, seen_t) -> tuple[np.ndarray, np.ndarray]:
    """The next face along each ray after the one at `t_cur`: the nearest not yet crossed within the restart
    gap (float64), else Embree's first hit beyond it. A face is crossed once: faces in `seen_prim`, and faces
    of the same object at the same distance as a seen one (the neighbour across a shared edge), are skipped.
    Returns (primitive, exact t), -1 / inf where nothing is hit."""
    from clearstereo.groundtruth.kernels import nearest_fresh, points_at

    scale = np.maximum(t_cur, 1.0)
    eps, same = RESTART * scale, SAME_CROSSING * scale
    ray, p, tt = caster.near_hits(o, d, t_cur - same, t_cur + eps)
    prim = nearest_fresh(len(o), ray, p, tt, caster.owner, seen_prim, seen_t, same)
    rest = np.nonzero(prim < 0)[0]
    prim[rest] = caster.first_prims(points_at(o, d, t_cur + eps, rest), d[rest])
    return prim, caster.exact_t(prim, o, d)


def _has_holes(m: Material) -> bool:
    return m.alpha == 0 or m.alpha_map is not None


class Cutouts:
    """Where the surfaces of cut-out materials are (materials.spec.AlphaMap; alpha 0: nowhere). A hit on a hole
    is not a surface: the ray goes on to the next face, for every label."""

    def __init__(self, caster: RayCaster, meshes: list[TriangleMesh], mats: list[Material], names: list[str]):
        self.caster = caster
        self.maps = {i: m.alpha_map for i, m in enumerate(mats) if _has_holes(m)}  # None: nowhere (alpha 0)
        self.first = np.cumsum([0] + [len(m.faces) for m in meshes])
        self.corner_uv = {}
        for i, am in self.maps.items():
            if am is not None:
                if meshes[i].uvs is None:
                    raise ValueError(f"object {names[i]!r}: its material's alpha map needs UVs, and the mesh has none")
                self.corner_uv[i] = meshes[i].uvs[meshes[i].faces]

    @staticmethod
    def of(caster: RayCaster, meshes, mats, names) -> Cutouts | None:
        return Cutouts(caster, meshes, mats, names) if any(_has_holes(m) for m in mats) else None

    def solid(self, prim: np.ndarray, points: np.ndarray) -> np.ndarray:
        """Is the hit on face `prim` at `points` on the surface (True), or in a hole?"""
        out = prim >= 0
        owner = self.caster.owner[np.maximum(prim, 0)]
        for i, am in self.maps.items():
            sel = np.nonzero(out & (owner == i))[0]
            if am is None or not len(sel):
                out[sel] = False
                continue
            tri = self.caster.tri[prim[sel]]
            e1, e2, q = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0], points[sel] - tri[:, 0]
            d11, d12, d22 = (e1 * e1).sum(1), (e1 * e2).sum(1), (e2 * e2).sum(1)
            q1, q2 = (q * e1).sum(1), (q * e2).sum(1)
            det = d11 * d22 - d12 * d12
            b1, b2 = (d22 * q1 - d12 * q2) / det, (d11 * q2 - d12 * q1) / det
            uv = self.corner_uv[i][prim[sel] - self.first[i]]
            at = uv[:, 0] * (1 - b1 - b2)[:, None] + uv[:, 1] * b1[:, None] + uv[:, 2] * b2[:, None]
            out[sel] = opacity_at(am, at) >= am.threshold
        return out


def past_holes(cut: Cutouts | None, o, d, t, prim, seen_prim=None, seen_t=None):
    """Hits (prim, t) moved past cut-out holes to the next solid face along each ray (a miss after MAX_HOLES).
    `seen_prim` / `seen_t` (RECENT faces per ray, newest first) are updated with the holes crossed."""
    if cut is None:
        return t, prim, seen_prim, seen_t
    t, prim = t.copy(), prim.copy()
    n = len(prim)
    if seen_prim is None:
        seen_prim, seen_t = np.full((n, RECENT), -1, dtype=np.int64), np.zeros((n, RECENT))
    seen_prim, seen_t = seen_prim.copy(), seen_t.copy()
    idx = np.nonzero((prim >= 0) & ~cut.solid(prim, o + np.where(prim >= 0, t, 0.0)[:, None] * d))[0]
    for _ in range(MAX_HOLES):
        if not len(idx):
            break
        seen_prim[idx] = np.concatenate([prim[idx, None], seen_prim[idx, :-1]], 1)
        seen_t[idx] = np.concatenate([t[idx, None], seen_t[idx, :-1]], 1)
        p2, t2 = next_hits(cut.caster, o[idx], d[idx], t[idx], seen_prim[idx], seen_t[idx])
        prim[idx], t[idx] = p2, t2
        hole = (p2 >= 0) & ~cut.solid(p2, o[idx] + np.where(p2 >= 0, t2, 0.0)[:, None] * d[idx])
        idx = idx[hole]
    prim[idx], t[idx] = -1, np.inf
    return t, prim, seen_prim, seen_t
