"""A shape description (kind, params) as its triangles: the generators by kind, a user's mesh file, one
material's part of a glTF asset or a .blend world. The ground truth and both renderers build meshes here."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from clearstereo.scenes.geometry.loft import loft
from clearstereo.scenes.geometry.mesh import TriangleMesh, box, cylinder, drop_degenerate, orient_outward, quad, revolve, sphere, torus
from clearstereo.scenes.geometry.outline import extrude, sweep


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


# A kind read from the user's files (gltf, blend) is built by the module that reads those files, which registers
# its builder here (@shape_builder; the scenes package imports it): geometry imports no world it may describe.
BUILDERS = {
    "revolve": revolve,
    "loft": loft,
    "sphere": sphere,
    "cylinder": cylinder,
    "torus": torus,
    "box": box,
    "quad": quad,
    "extrude": extrude,
    "sweep": sweep,
    "file": load_mesh_file,
}


def shape_builder(kind: str):
    """Registers the decorated `(**params) -> TriangleMesh` as the builder of shape kind `kind`."""

    def register(fn):
        if kind in BUILDERS:
            raise ValueError(f"shape kind {kind!r} is registered twice")
        BUILDERS[kind] = fn
        return fn

    return register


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
