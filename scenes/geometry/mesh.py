"""Triangle meshes: the one geometry every backend and the ground truth consume.

All generators are deterministic functions of their parameters (no randomness here), faces are wound
counter-clockwise seen from outside (outward normals, which dielectric BSDFs rely on to tell inside from
outside), and smooth shapes carry analytic vertex normals so both renderers shade them the same.
"""

from __future__ import annotations

from dataclasses import dataclass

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


def grid_faces(rows: int, cols: int) -> np.ndarray:
    """Two triangles per cell of a (rows+1) x (cols+1) vertex grid laid out row-major."""
    r, c = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    a = (r * (cols + 1) + c).ravel()
    b, d = a + 1, a + cols + 1
    e = d + 1
    return np.concatenate([np.stack([a, b, e], 1), np.stack([a, e, d], 1)])


def drop_degenerate(mesh: TriangleMesh) -> TriangleMesh:
    t = mesh.triangles
    area2 = np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1)
    scale = max(float(np.abs(mesh.vertices).max()), 1e-12)
    mesh.faces = mesh.faces[area2 > 1e-12 * scale * scale]
    return mesh


def orient_outward(mesh: TriangleMesh) -> TriangleMesh:
    """Closed meshes: flip the winding if the signed volume is negative."""
    if mesh.signed_volume() < 0:
        mesh.faces = mesh.faces[:, ::-1].copy()
    return mesh


def check_profile(profile, segments: int, outward: str) -> np.ndarray:
    """A surface of revolution's (or a loft's) arguments checked: the profile as an (N, 2) float64 array."""
    if outward not in ("volume", "right"):
        raise ValueError(f"outward: expected 'volume' or 'right', got {outward!r}")
    p = np.asarray(profile, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 2:
        raise ValueError("profile: expected a list of at least two [radius, z] points")
    if (p[:, 0] < 0).any():
        raise ValueError("profile: radii must be >= 0")
    if segments < 3:
        raise ValueError("segments: expected >= 3")
    return p


def revolve(profile: list[tuple[float, float]], segments: int = 64, outward: str = "volume") -> TriangleMesh:
    """Surface of revolution about +z of a polyline of (radius, z) points.

    A profile that starts and ends on the axis (r = 0) gives a closed solid. Repeating a point makes a hard
    edge (a rim, a cap): the two copies get the normals of their own side only. `outward` says which side the
    normals face: "volume" makes the signed volume positive (closed solids), "right" puts them on the right of
    the profile's direction in the (r, z) plane (open surfaces whose outside is known, e.g. a liquid's faces).
    """
    p = check_profile(profile, segments, outward)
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
    mesh = TriangleMesh(verts.reshape(-1, 3), grid_faces(k - 1, segments), np.stack([u, v], -1).reshape(-1, 2), normals.reshape(-1, 3))
    mesh = drop_degenerate(mesh)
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
    return orient_outward(mesh)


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
