"""Meshes from outlines and paths: a planar outline extruded to a slab (cutlery, book covers, labels) and a tube
swept along a 3-D path (handles, stems, wire), deterministic like every mesh generator (`scenes.geometry.mesh`)."""

from __future__ import annotations

import numpy as np

from clearstereo.scenes.geometry.mesh import TriangleMesh, drop_degenerate, grid_faces, orient_outward


def _self_intersects(p: np.ndarray) -> bool:
    """Whether two non-adjacent edges of a closed polygon cross (or touch)."""
    a, b = p, np.roll(p, -1, axis=0)

    def orient(p0, p1, q):
        return np.sign((p1[..., 0] - p0[..., 0]) * (q[..., 1] - p0[..., 1]) - (p1[..., 1] - p0[..., 1]) * (q[..., 0] - p0[..., 0]))

    n = len(p)
    for i in range(n):
        j = np.arange(i + 2, n if i > 0 else n - 1)  # skip the edge itself and its two neighbours
        if not len(j):
            continue
        d1, d2 = orient(a[i], b[i], a[j]), orient(a[i], b[i], b[j])
        d3, d4 = orient(a[j], b[j], a[i]), orient(a[j], b[j], b[i])
        crossing = (d1 * d2 <= 0) & (d3 * d4 <= 0)
        # edges on one line meet only where their extents overlap
        collinear = (d1 == 0) & (d2 == 0)
        lo_i, hi_i = np.minimum(a[i], b[i]), np.maximum(a[i], b[i])
        overlap = ((np.minimum(a[j], b[j]) <= hi_i) & (np.maximum(a[j], b[j]) >= lo_i)).all(axis=1)
        if (crossing & (~collinear | overlap)).any():
            return True
    return False


def _triangulate(poly: np.ndarray) -> np.ndarray:
    """Ear clipping of a simple counter-clockwise polygon (no holes): (n-2, 3) vertex indices, CCW."""
    idx = list(range(len(poly)))
    out = []

    def cross(a, b, c):
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])

    guard = 0
    while len(idx) > 3 and guard < 10 * len(poly) ** 2:
        guard += 1
        n = len(idx)
        for k in range(n):
            i0, i1, i2 = idx[k - 1], idx[k], idx[(k + 1) % n]
            a, b, c = poly[i0], poly[i1], poly[i2]
            if cross(a, b, c) <= 1e-15:
                continue  # reflex or flat corner: not an ear
            inside = False
            for j in idx:
                if j in (i0, i1, i2):
                    continue
                p = poly[j]
                if cross(a, b, p) >= 0 and cross(b, c, p) >= 0 and cross(c, a, p) >= 0:
                    inside = True
                    break
            if not inside:
                out.append((i0, i1, i2))
                del idx[k]
                break
        else:
            raise ValueError("outline: not a simple polygon (self-intersecting or degenerate)")
    out.append(tuple(idx))
    return np.array(out, dtype=np.int64)


def extrude(outline: list[tuple[float, float]], thickness: float = 0.003, bend: float = 0.0) -> TriangleMesh:
    """A flat solid: a simple polygon in the xy plane (any winding, no holes) extruded along z by `thickness`,
    centred on z = 0, flat shaded with hard edges. `bend` lifts both ends of the solid along x by
    bend * ((x - xmid) / half_length)^2 (a spoon's or a leaf's curve); the middle stays at z = 0."""
    p = np.asarray(outline, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 3:
        raise ValueError("outline: expected a list of at least three [x, y] points")
    if thickness <= 0:
        raise ValueError("thickness: expected > 0")
    if _self_intersects(p):
        raise ValueError("outline: not a simple polygon (two of its edges cross)")
    area = 0.5 * float(np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1]))
    if area < 0:
        p = p[::-1].copy()
    n = len(p)
    tris = _triangulate(p)
    lo, hi = p.min(0), p.max(0)
    span = max(float((hi - lo).max()), 1e-12)
    mid, half = (lo[0] + hi[0]) / 2, max((hi[0] - lo[0]) / 2, 1e-12)

    def lift(xy):
        return bend * ((xy[:, 0] - mid) / half) ** 2

    h = thickness / 2
    top = np.column_stack([p, h + lift(p)])
    bottom = np.column_stack([p, -h + lift(p)])
    cap_uv = (p - lo) / span
    verts = [bottom, top]
    uvs = [cap_uv, cap_uv]
    faces = [tris[:, ::-1], tris + n]  # bottom faces down, top up
    # side walls: one quad per edge, own vertices (hard edges)
    perim = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.roll(p, -1, 0) - p, axis=1))])
    base = 2 * n
    for k in range(n):
        j = (k + 1) % n
        quad_v = np.array([bottom[k], bottom[j], top[j], top[k]])
        u0, u1 = perim[k] / perim[-1], perim[k + 1] / perim[-1]
        verts.append(quad_v)
        uvs.append(np.array([[u0, 0.0], [u1, 0.0], [u1, 1.0], [u0, 1.0]]))
        faces.append(np.array([[base, base + 1, base + 2], [base, base + 2, base + 3]]))
        base += 4
    mesh = TriangleMesh(np.concatenate(verts), np.concatenate(faces).astype(np.int64), np.concatenate(uvs))
    return orient_outward(drop_degenerate(mesh))


def _frames(path: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Tangents and a rotation-minimising normal/binormal pair along a polyline (double reflection)."""
    d = np.gradient(path, axis=0)
    t = d / np.linalg.norm(d, axis=1, keepdims=True)
    helper = np.array([0.0, 0.0, 1.0]) if abs(t[0, 2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    n = [np.cross(t[0], helper) / np.linalg.norm(np.cross(t[0], helper))]
    for i in range(1, len(path)):
        v1 = path[i] - path[i - 1]
        c1 = v1 @ v1
        if c1 < 1e-30:
            n.append(n[-1])
            continue
        r_l = n[-1] - (2 / c1) * (v1 @ n[-1]) * v1
        t_l = t[i - 1] - (2 / c1) * (v1 @ t[i - 1]) * v1
        v2 = t[i] - t_l
        c2 = v2 @ v2
        r = r_l - (2 / c2) * (v2 @ r_l) * v2 if c2 > 1e-30 else r_l
        n.append(r / np.linalg.norm(r))
    n = np.asarray(n)
    return t, n, np.cross(t, n)


def sweep(path: list[tuple[float, float, float]], radius=0.005, sides: int = 16, aspect: float = 1.0) -> TriangleMesh:
    """A tube along a 3D polyline, closed by flat caps: a mug's or a pot's handle, a stem, a banana.
    `radius` is one number or one per path point (tapering); `aspect` squashes the cross-section along its
    binormal (an oval handle). Smooth normals along the tube, hard edges at the caps."""
    c = np.asarray(path, dtype=np.float64)
    if c.ndim != 2 or c.shape[1] != 3 or len(c) < 2:
        raise ValueError("path: expected a list of at least two [x, y, z] points")
    r = np.broadcast_to(np.asarray(radius, dtype=np.float64), (len(c),)).copy()
    if (r <= 0).any():
        raise ValueError("radius: expected > 0")
    if sides < 3 or not 0 < aspect <= 1:
        raise ValueError("sides: expected >= 3; aspect: expected 0 < aspect <= 1")
    t, n, bn = _frames(c)
    theta = np.linspace(0.0, 2 * np.pi, sides + 1)
    theta[-1] = 0.0
    cos, sin = np.cos(theta), np.sin(theta)
    offs = cos[None, :, None] * n[:, None, :] + aspect * sin[None, :, None] * bn[:, None, :]
    ring = c[:, None, :] + r[:, None, None] * offs
    nrm = cos[None, :, None] * n[:, None, :] + (sin / aspect)[None, :, None] * bn[:, None, :]
    nrm /= np.linalg.norm(nrm, axis=-1, keepdims=True)
    k = len(c)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(c, axis=0), axis=1))])
    u, v = np.meshgrid(np.linspace(0, 1, sides + 1), arc / max(arc[-1], 1e-300), indexing="xy")
    verts, norms, uvs = [ring.reshape(-1, 3)], [nrm.reshape(-1, 3)], [np.stack([u, v], -1).reshape(-1, 2)]
    faces = [grid_faces(k - 1, sides)]
    base = k * (sides + 1)
    for end, sign in ((0, -1.0), (k - 1, 1.0)):  # flat caps: a centre and the end ring, own vertices
        verts.append(np.vstack([c[end], ring[end, :-1]]))
        norms.append(np.repeat(sign * t[end][None], sides + 1, 0))
        uvs.append(np.vstack([[0.5, 0.5], 0.5 + 0.5 * np.column_stack([cos[:-1], sin[:-1]])]))
        fan = np.array([[base, base + 1 + i, base + 1 + (i + 1) % sides] for i in range(sides)])
        faces.append(fan if sign > 0 else fan[:, ::-1])
        base += sides + 1
    mesh = TriangleMesh(np.concatenate(verts), np.concatenate(faces).astype(np.int64), np.concatenate(uvs), np.concatenate(norms))
    mesh = drop_degenerate(mesh)
    tri = mesh.triangles
    fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    if mesh.signed_volume() < 0:
        mesh.faces = mesh.faces[:, ::-1].copy()
        fn = -fn
    if np.einsum("ij,ij->i", fn, mesh.normals[mesh.faces].mean(axis=1)).sum() < 0:
        mesh.normals = -mesh.normals
    return mesh
