"""Triangle meshes: the one geometry every backend and the ground truth consume.

All generators are deterministic functions of their parameters (no randomness here), faces are wound
counter-clockwise seen from outside (outward normals, which dielectric BSDFs rely on to tell inside from
outside), and smooth shapes carry analytic vertex normals so both renderers shade them the same.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np


@dataclass
class TriangleMesh:
    vertices: np.ndarray  # (N, 3) float64
    faces: np.ndarray  # (M, 3) int64, CCW from outside
    uvs: np.ndarray | None = None  # (N, 2) float64, texture coordinates (v up)
    normals: np.ndarray | None = None  # (N, 3) float64 shading normals; None = flat shading

    def transformed(self, matrix: np.ndarray) -> TriangleMesh:
        m = np.asarray(matrix, dtype=np.float64)
        v = self.vertices @ m[:3, :3].T + m[:3, 3]
        n = None
        if self.normals is not None:
            n = self.normals @ np.linalg.inv(m[:3, :3])  # inverse-transpose, applied row-wise
            n /= np.linalg.norm(n, axis=1, keepdims=True)
        faces = self.faces if np.linalg.det(m[:3, :3]) > 0 else self.faces[:, ::-1]
        return TriangleMesh(v, faces.copy(), self.uvs, n)

    @property
    def triangles(self) -> np.ndarray:
        return self.vertices[self.faces]

    def signed_volume(self) -> float:
        t = self.triangles
        return float(np.einsum("ij,ij->i", t[:, 0], np.cross(t[:, 1], t[:, 2])).sum() / 6.0)


def concat_meshes(meshes: list[TriangleMesh]) -> TriangleMesh:
    """One mesh of several; normals and UVs kept only where every piece has them."""
    offsets = np.cumsum([0] + [len(m.vertices) for m in meshes])[:-1]
    uv = np.concatenate([m.uvs for m in meshes]) if all(m.uvs is not None for m in meshes) else None
    n = np.concatenate([m.normals for m in meshes]) if all(m.normals is not None for m in meshes) else None
    faces = np.concatenate([m.faces + o for m, o in zip(meshes, offsets)])
    return TriangleMesh(np.concatenate([m.vertices for m in meshes]), faces, uv, n)


def _grid_faces(rows: int, cols: int) -> np.ndarray:
    """Two triangles per cell of a (rows+1) x (cols+1) vertex grid laid out row-major."""
    r, c = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    a = (r * (cols + 1) + c).ravel()
    b, d = a + 1, a + cols + 1
    e = d + 1
    return np.concatenate([np.stack([a, b, e], 1), np.stack([a, e, d], 1)])


def _drop_degenerate(mesh: TriangleMesh) -> TriangleMesh:
    t = mesh.triangles
    area2 = np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1)
    scale = max(float(np.abs(mesh.vertices).max()), 1e-12)
    mesh.faces = mesh.faces[area2 > 1e-12 * scale * scale]
    return mesh


def _orient_outward(mesh: TriangleMesh) -> TriangleMesh:
    """Closed meshes: flip the winding if the signed volume is negative."""
    if mesh.signed_volume() < 0:
        mesh.faces = mesh.faces[:, ::-1].copy()
    return mesh


def revolve(profile: list[tuple[float, float]], segments: int = 64, outward: str = "volume") -> TriangleMesh:
    """Surface of revolution about +z of a polyline of (radius, z) points.

    A profile that starts and ends on the axis (r = 0) gives a closed solid. Repeating a point makes a hard
    edge (a rim, a cap): the two copies get the normals of their own side only. `outward` says which side the
    normals face: "volume" makes the signed volume positive (closed solids), "right" puts them on the right of
    the profile's direction in the (r, z) plane (open surfaces whose outside is known, e.g. a liquid's faces).
    """
    if outward not in ("volume", "right"):
        raise ValueError(f"outward: expected 'volume' or 'right', got {outward!r}")
    p = np.asarray(profile, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 2:
        raise ValueError("profile: expected a list of at least two [radius, z] points")
    if (p[:, 0] < 0).any():
        raise ValueError("profile: radii must be >= 0")
    if segments < 3:
        raise ValueError("segments: expected >= 3")
    k = len(p)
    theta = np.linspace(0.0, 2.0 * np.pi, segments + 1)
    theta[-1] = 0.0  # the seam column repeats the first one exactly (same floats, watertight)
    cos, sin = np.cos(theta), np.sin(theta)
    verts = np.stack([p[:, None, 0] * cos, p[:, None, 0] * sin, np.broadcast_to(p[:, None, 1], (k, segments + 1))], -1)
    # 2D normals in the (r, z) plane from the adjacent non-degenerate edges; zero-length edges split them.
    edges = np.diff(p, axis=0)
    lengths = np.linalg.norm(edges, axis=1)
    en = np.stack([edges[:, 1], -edges[:, 0]], 1) / np.maximum(lengths, 1e-300)[:, None]
    n2 = np.zeros((k, 2))
    for i in range(k):
        acc = np.zeros(2)
        if i > 0 and lengths[i - 1] > 0:
            acc += en[i - 1]
        if i < k - 1 and lengths[i] > 0:
            acc += en[i]
        n2[i] = acc / max(np.linalg.norm(acc), 1e-300)
    normals = np.stack([n2[:, None, 0] * cos, n2[:, None, 0] * sin, np.broadcast_to(n2[:, None, 1], (k, segments + 1))], -1)
    arc = np.concatenate([[0.0], np.cumsum(lengths)])
    u, v = np.meshgrid(np.linspace(0, 1, segments + 1), arc / max(arc[-1], 1e-300), indexing="xy")
    mesh = TriangleMesh(verts.reshape(-1, 3), _grid_faces(k - 1, segments), np.stack([u, v], -1).reshape(-1, 2), normals.reshape(-1, 3))
    mesh = _drop_degenerate(mesh)
    # Orientation by signed volume, for open profiles too (their volume is taken as if capped): the winding is
    # flipped where it is negative, so a tube profiled top to bottom is flipped like a closed profile would be.
    t = mesh.triangles
    fn = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    vn = mesh.normals[mesh.faces].mean(axis=1)  # the analytic normals lie on the right of the profile
    if outward == "right":  # the winding follows the analytic normals
        if np.einsum("ij,ij->i", fn, vn).sum() < 0:
            mesh.faces = mesh.faces[:, ::-1].copy()
        return mesh
    if mesh.signed_volume() < 0:
        mesh.faces = mesh.faces[:, ::-1].copy()
        fn = -fn
    # The analytic normals must agree with the winding; flip them if they point inside.
    if np.einsum("ij,ij->i", fn, vn).sum() < 0:
        mesh.normals = -mesh.normals
    return mesh


def sphere(radius: float = 1.0, rings: int = 32, segments: int = 64) -> TriangleMesh:
    """UV sphere centred at the origin."""
    phi = np.linspace(0.0, np.pi, rings + 1)
    profile = np.stack([np.sin(phi), -np.cos(phi)], 1)
    profile[0] = (0.0, -1.0)
    profile[-1] = (0.0, 1.0)
    mesh = revolve((profile * radius).tolist(), segments)
    mesh.normals = mesh.vertices / radius
    return mesh


def cylinder(radius: float = 0.5, height: float = 1.0, segments: int = 64) -> TriangleMesh:
    """Capped cylinder along z, centred at the origin; hard edges at the caps."""
    h = height / 2
    return revolve([(0, -h), (radius, -h), (radius, -h), (radius, h), (radius, h), (0, h)], segments)


def torus(major: float = 0.5, minor: float = 0.15, rings: int = 32, segments: int = 64) -> TriangleMesh:
    """Torus in the xy plane, centred at the origin."""
    a = np.linspace(0.0, 2 * np.pi, rings + 1)
    a[-1] = 0.0
    profile = np.stack([major + minor * np.cos(a), minor * np.sin(a)], 1)
    return revolve(profile.tolist(), segments)


def box(size: tuple[float, float, float] = (1.0, 1.0, 1.0), tile: float | None = None) -> TriangleMesh:
    """Axis-aligned box centred at the origin, flat shaded. UVs: 0..1 on every face, or with `tile` (metres)
    the face's own extent over tile on both axes (square texels, one texture density over all faces)."""
    if tile is not None and tile <= 0:
        raise ValueError("tile: expected > 0 (metres)")
    s = np.asarray(size, dtype=np.float64) / 2
    verts, uvs, faces = [], [], []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            u_ax, v_ax = (axis + 1) % 3, (axis + 2) % 3  # cross(e_u, e_v) = +e_axis
            if sign < 0:
                u_ax, v_ax = v_ax, u_ax  # keeps every face CCW from outside
            base = len(verts)
            for du, dv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                p = np.zeros(3)
                p[axis], p[u_ax], p[v_ax] = sign * s[axis], du * s[u_ax], dv * s[v_ax]
                verts.append(p)
                uvs.append(((du + 1) / 2, (dv + 1) / 2) if tile is None else ((du + 1) * s[u_ax] / tile, (dv + 1) * s[v_ax] / tile))
            faces += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
    mesh = TriangleMesh(np.array(verts), np.array(faces, dtype=np.int64), np.array(uvs, dtype=np.float64))
    return _orient_outward(mesh)


def quad(size: tuple[float, float] = (1.0, 1.0), uv_scale: float = 1.0, tile: float | None = None) -> TriangleMesh:
    """Rectangle in the xy plane centred at the origin, facing +z (single-sided, flat). UVs 0..uv_scale on
    both axes, or with `tile` (metres) its extent over tile (square texels)."""
    sx, sy = size[0] / 2, size[1] / 2
    v = np.array([[-sx, -sy, 0], [sx, -sy, 0], [sx, sy, 0], [-sx, sy, 0]], dtype=np.float64)
    uv = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=np.float64)
    if tile is None:
        uv *= uv_scale
    elif tile > 0:
        uv *= np.array([size[0], size[1]]) / tile
    else:
        raise ValueError("tile: expected > 0 (metres)")
    return TriangleMesh(v, np.array([[0, 1, 2], [0, 2, 3]], dtype=np.int64), uv)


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
    return _orient_outward(_drop_degenerate(mesh))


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
    faces = [_grid_faces(k - 1, sides)]
    base = k * (sides + 1)
    for end, sign in ((0, -1.0), (k - 1, 1.0)):  # flat caps: a centre and the end ring, own vertices
        verts.append(np.vstack([c[end], ring[end, :-1]]))
        norms.append(np.repeat(sign * t[end][None], sides + 1, 0))
        uvs.append(np.vstack([[0.5, 0.5], 0.5 + 0.5 * np.column_stack([cos[:-1], sin[:-1]])]))
        fan = np.array([[base, base + 1 + i, base + 1 + (i + 1) % sides] for i in range(sides)])
        faces.append(fan if sign > 0 else fan[:, ::-1])
        base += sides + 1
    mesh = TriangleMesh(np.concatenate(verts), np.concatenate(faces).astype(np.int64), np.concatenate(uvs), np.concatenate(norms))
    mesh = _drop_degenerate(mesh)
    tri = mesh.triangles
    fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    if mesh.signed_volume() < 0:
        mesh.faces = mesh.faces[:, ::-1].copy()
        fn = -fn
    if np.einsum("ij,ij->i", fn, mesh.normals[mesh.faces].mean(axis=1)).sum() < 0:
        mesh.normals = -mesh.normals
    return mesh


def load_mesh_file(path: str, size: float = 1.0) -> TriangleMesh:
    """A user mesh (OBJ/PLY/GLB/STL via trimesh), centred and scaled so its bounding-box diagonal is `size`."""
    import trimesh

    p = Path(path)
    if not p.is_file():
        raise ValueError(f"path: mesh file {path!r} does not exist")
    try:
        tm = trimesh.load(str(p), force="mesh", process=False)
    except Exception as e:
        raise ValueError(f"path: cannot read mesh {path!r}: {e}") from None
    if not isinstance(tm, trimesh.Trimesh) or len(tm.faces) == 0:
        raise ValueError(f"path: {path!r} holds no triangles")
    v = np.asarray(tm.vertices, dtype=np.float64)
    lo, hi = v.min(0), v.max(0)
    v = (v - (lo + hi) / 2) * (size / max(np.linalg.norm(hi - lo), 1e-12))
    uv = getattr(tm.visual, "uv", None)
    uv = np.asarray(uv, dtype=np.float64) if uv is not None and len(uv) == len(v) else None
    mesh = TriangleMesh(v, np.asarray(tm.faces, dtype=np.int64), uv)
    if tm.is_watertight:
        _orient_outward(mesh)
    return _drop_degenerate(mesh)


def _gltf_part(path: str, material: int, scale: float = 1.0) -> TriangleMesh:
    """One part of a glTF asset (scenes.assets): the file's triangles of one material."""
    from clearstereo.scenes.assets import load_gltf_part

    return load_gltf_part(path, material, scale)


def _blend_part(path: str, material: str) -> TriangleMesh:
    """The triangles of one material of a .blend world (scenes.blendfile), in world space."""
    from clearstereo.scenes.blendfile import load_blend_part

    return load_blend_part(path, material)


BUILDERS = {
    "revolve": revolve,
    "sphere": sphere,
    "cylinder": cylinder,
    "torus": torus,
    "box": box,
    "quad": quad,
    "extrude": extrude,
    "sweep": sweep,
    "file": load_mesh_file,
    "gltf": _gltf_part,
    "blend": _blend_part,
}


def build_mesh(kind: str, params: dict, where: str = "shape") -> TriangleMesh:
    """Build a mesh from a shape description; bad parameters raise ValueError naming the field."""
    import inspect

    if kind not in BUILDERS:
        raise ValueError(f"{where}.kind: unknown shape {kind!r} (expected one of: {', '.join(BUILDERS)})")
    fn = BUILDERS[kind]
    allowed = inspect.signature(fn).parameters
    for name in params:
        if name not in allowed:
            raise ValueError(f"{where}.params.{name}: unknown parameter for {kind!r} (expected: {', '.join(allowed)})")
    try:
        return fn(**params)
    except ValueError as e:
        raise ValueError(f"{where}.params.{e}") from None
