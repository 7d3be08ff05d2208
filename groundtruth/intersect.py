"""Do two objects of a scene cut through each other? A mesh test, not a bounding-box one: an edge of one mesh
that passes through a triangle of the other, with both ends more than `tol` off that triangle's plane and the
crossing more than `tol` inside it. Faces that touch (a pane flush with its frame, a leg under a table top,
objects resting 0.5 mm above a support) do not count."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from clearstereo.scenes.description.scene import Scene
from clearstereo.scenes.geometry.mesh import TriangleMesh


@dataclass
class Cut:
    a: str  # the object whose edge passes through ...
    b: str  # ... a face of this one
    depth: float  # metres: the smaller distance of the edge's two ends from that face's plane


def _edges(mesh: TriangleMesh) -> np.ndarray:
    """(E, 2, 3) unique edges of a mesh."""
    f = mesh.faces
    pairs = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    pairs = np.unique(pairs, axis=0)
    return mesh.vertices[pairs]


def _box(mesh: TriangleMesh) -> tuple[np.ndarray, np.ndarray]:
    return mesh.vertices.min(0), mesh.vertices.max(0)


def edge_cuts(a: TriangleMesh, b: TriangleMesh, tol: float) -> float:
    """How deep the deepest edge of `a` passes through a face of `b` (0 = none beyond tol)."""
    from clearstereo.scenes.geometry.embree import Triangles

    lo, hi = _box(b)
    e = _edges(a)
    near = ((e.max(1) >= lo - tol) & (e.min(1) <= hi + tol)).all(1)  # edges that reach b's box
    e = e[near]
    if not len(e):
        return 0.0
    tri = b.triangles
    scene = Triangles(tri)
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
    start, end = e[:, 0].copy(), e[:, 1]
    deepest = 0.0
    for _ in range(16):  # each pass finds the next face along every edge still short of its end
        d = end - start
        prim, tfar = scene.first_hits(start, d, tfar=1.0)
        hit = np.nonzero(prim >= 0)[0]
        if not len(hit):
            break
        p = prim[hit]
        da = np.einsum("ij,ij->i", n[p], e[hit, 0] - tri[p, 0])
        db = np.einsum("ij,ij->i", n[p], e[hit, 1] - tri[p, 0])
        through = (da * db < 0) & (np.minimum(np.abs(da), np.abs(db)) > tol)
        x = e[hit, 0] + (da / np.where(through, da - db, 1.0))[:, None] * (e[hit, 1] - e[hit, 0])
        inside = through & _inside_by(x, tri[p], n[p], tol)
        if inside.any():
            deepest = max(deepest, float(np.minimum(np.abs(da), np.abs(db))[inside].max()))
        t = tfar[hit].astype(np.float64)
        start, end, e = start[hit] + (t + 1e-6)[:, None] * d[hit], end[hit], e[hit]
    return deepest


def _inside_by(x: np.ndarray, tri: np.ndarray, n: np.ndarray, tol: float) -> np.ndarray:
    """x (in the triangle's plane) lies more than tol inside every edge of the triangle."""
    ok = np.ones(len(x), dtype=bool)
    for i, j in ((0, 1), (1, 2), (2, 0)):
        out = np.cross(tri[:, j] - tri[:, i], n)
        out *= np.sign(np.einsum("ij,ij->i", out, tri[:, i] - tri[:, 3 - i - j]))[:, None]
        out /= np.maximum(np.linalg.norm(out, axis=1, keepdims=True), 1e-300)
        ok &= np.einsum("ij,ij->i", out, x - tri[:, i]) < -tol
    return ok


def compound_of(name: str, names: set[str]) -> str:
    """The compound object a part belongs to: the shortest other object name that is a prefix of it followed
    by '_' (a container's liquid, cap and label; a pan's handle), else the name itself."""
    return next((name[:k] for k in range(1, len(name)) if name[k] == "_" and name[:k] in names), name)


def cuts(scene: Scene, tol: float = 1e-4, meshes: list[TriangleMesh] | None = None) -> list[Cut]:
    """Every pair of objects (of different compound objects, lights included) that cut through each other."""
    meshes = scene.world_meshes() if meshes is None else meshes
    names = [o.name for o in scene.objects]
    group = [compound_of(nm, set(names)) for nm in names]
    boxes = [_box(m) for m in meshes]
    out = []
    for i in range(len(meshes)):
        for j in range(i + 1, len(meshes)):
            if group[i] == group[j]:
                continue
            (alo, ahi), (blo, bhi) = boxes[i], boxes[j]
            if ((alo > bhi + tol) | (blo > ahi + tol)).any():
                continue
            depth = max(edge_cuts(meshes[i], meshes[j], tol), edge_cuts(meshes[j], meshes[i], tol))
            if depth > 0:
                out.append(Cut(names[i], names[j], depth))
    return out
