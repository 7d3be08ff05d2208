"""A shape description (kind, params) as its triangles: the generators by kind, a user's mesh file, one
material's part of a glTF asset or a .blend world. The ground truth and both renderers build meshes here."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from clearstereo.scenes.mesh import TriangleMesh, box, cylinder, drop_degenerate, orient_outward, quad, revolve, sphere, torus
from clearstereo.scenes.outline import extrude, sweep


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
        orient_outward(mesh)
    return drop_degenerate(mesh)


def _gltf_part(path: str, material: int, scale: float = 1.0) -> TriangleMesh:
    """One part of a glTF asset (scenes.assets): the file's triangles of one material."""
    from clearstereo.scenes.assets import load_gltf_part

    return load_gltf_part(path, material, scale)


def _blend_part(path: str, material: str, uv_transform: list | None = None) -> TriangleMesh:
    """The triangles of one material of a .blend world (scenes.blendfile), in world space."""
    from clearstereo.scenes.blendfile import load_blend_part

    return load_blend_part(path, material, uv_transform)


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
