"""A user's glTF 2.0 / GLB assets as objects: one part per glTF material, each with the material the file
gives it (materials.pbr), placed like any other object.

glTF is Y-up in metres; our world is Z-up: (x, y, z) -> (x, -z, y), and v -> 1 - v (glTF's UV origin is the
image's top-left corner, ours the bottom-left), after the material's KHR_texture_transform. An asset whose size is not that of a thing on a table (a
bounding-box diagonal outside 2 cm - 1.5 m: another unit, or a whole scene) is scaled to a drawn size; the
scale used is in the shape's parameters and `scene.info.assets`.
"""

from __future__ import annotations

import functools
import logging
from pathlib import Path

import numpy as np

from clearstereo.fileio import file_sha256, user_folder_files
from clearstereo.gltf import GLTF_SUFFIXES, NO_MATERIAL, GltfError, read_gltf, triangle_primitives
from clearstereo.materials.pbr import gltf_material, uv_transform
from clearstereo.scenes.description.families import Part, family
from clearstereo.scenes.description.scene import Shape
from clearstereo.scenes.geometry.mesh import TriangleMesh, concat_meshes
from clearstereo.scenes.geometry.shapes import shape_builder

log = logging.getLogger("clearstereo.scenes")

Y_UP_TO_Z_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
METRIC_SIZE = (0.02, 1.5)  # metres: bounding-box diagonals taken as the file's own size
DRAWN_SIZE = (0.08, 0.3)  # metres: the diagonal given to an asset outside METRIC_SIZE


def asset_files(asset_dir: str) -> list[Path]:
    return user_folder_files(asset_dir, GLTF_SUFFIXES, "objects.asset_dir")


@functools.lru_cache(maxsize=8)
def _groups(resolved: str, mtime_ns: int) -> dict[int, TriangleMesh]:
    g = read_gltf(resolved)
    to_z_up = np.eye(4)
    to_z_up[:3, :3] = Y_UP_TO_Z_UP
    parts: dict[int, list[TriangleMesh]] = {}
    for material, v, f, n, uv, m in triangle_primitives(g):
        mesh = TriangleMesh(v, f, uv, n).transformed(to_z_up @ m)
        if mesh.uvs is not None:
            t = uv_transform(g, material)
            if t is not None:  # KHR_texture_transform, in glTF's frame, before v is turned
                mesh.uvs = mesh.uvs @ t[:2, :2].T + t[:2, 2]
            mesh.uvs = np.stack([mesh.uvs[:, 0], 1.0 - mesh.uvs[:, 1]], 1)
        parts.setdefault(material, []).append(mesh)
    if not parts:
        raise GltfError(f"{g.path}: holds no triangles in its scene")
    return {k: concat_meshes(v) for k, v in sorted(parts.items())}


def material_groups(path: str | Path) -> dict[int, TriangleMesh]:
    """The file's triangles in our frame (Z-up, the file's metres), one mesh per glTF material index
    (gltf.NO_MATERIAL for primitives without one). Read once per process; callers must not modify them."""
    p = Path(path)
    try:
        return _groups(str(p.resolve()), p.stat().st_mtime_ns)
    except OSError:
        raise GltfError(f"{path}: no such glTF file") from None
    except (KeyError, IndexError, TypeError) as e:
        raise GltfError(f"{path}: malformed glTF ({type(e).__name__}: {e})") from None


@shape_builder("gltf")  # one material's part of a glTF asset
def load_gltf_part(path: str, material: int, scale: float = 1.0) -> TriangleMesh:
    """The shape builder of an asset part: the triangles of glTF material `material`, scaled by `scale`."""
    groups = material_groups(path)
    if material not in groups:
        raise ValueError(f"material: {path} has no triangles with material {material} (it has {sorted(groups)})")
    mesh = groups[material]
    return TriangleMesh(mesh.vertices * scale, mesh.faces.copy(), mesh.uvs, mesh.normals)


def asset_record(parts: list) -> dict:
    """What scene.info.assets says of a placed asset: its file (and content hash), the scale used and what each
    glTF material became (kind, Booster class, what is not rendered as the file says)."""
    from clearstereo.materials.pbr import describe

    params = parts[0].shape.params
    g = read_gltf(params["path"])
    return {
        "file": Path(params["path"]).name,
        "sha256": file_sha256(g.path),
        "scale": params["scale"],
        "up": "+y (glTF's), turned to +z",
        "materials": [describe(g, p.shape.params["material"]) for p in parts],
    }


def check_assets(asset_dir: str) -> None:
    """Every file in `asset_dir` reads, has triangles and materials we can use (ValueError naming the file)."""
    for f in asset_files(asset_dir):
        g = read_gltf(f)
        groups = material_groups(f)
        for k in groups:
            gltf_material(g, k)
        if NO_MATERIAL in groups:  # legal glTF, but rarely what the author meant: say so before rendering
            log.warning(
                "scene.objects.asset_dir: %s: %d triangles have no material; glTF's default (white, metallic 1, roughness 1) "
                "draws them as a rough metal, Booster class 2: give them a material in the file to change that",
                f.name,
                len(groups[NO_MATERIAL].faces),
            )


@family(
    "asset",
    folder="asset_dir",
    check=check_assets,
    record=("assets", asset_record),
    early=True,  # the room shows it beside the glass, not behind the clutter
)
def asset_rand(rng: np.random.Generator, asset_dir: str) -> tuple[str, list]:
    """(name, parts) of one asset drawn from `asset_dir`: its parts stand on z = 0, centred on the z axis."""
    files = asset_files(asset_dir)
    path = files[int(rng.integers(len(files)))].resolve()
    groups = material_groups(path)
    v = np.concatenate([m.vertices for m in groups.values()])
    lo, hi = v.min(0), v.max(0)
    diagonal = float(np.linalg.norm(hi - lo))
    scale = 1.0
    if not METRIC_SIZE[0] <= diagonal <= METRIC_SIZE[1]:
        scale = round(float(rng.uniform(*DRAWN_SIZE)) / max(diagonal, 1e-12), 9)
    offset = tuple(round(float(c), 9) for c in (-(lo[0] + hi[0]) / 2 * scale, -(lo[1] + hi[1]) / 2 * scale, -lo[2] * scale))
    g = read_gltf(path)
    parts = []
    for k in groups:
        material, _notes = gltf_material(g, k)
        shape = Shape("gltf", {"path": str(path), "material": int(k), "scale": scale})
        parts.append(Part(f"_m{k}" if k >= 0 else "_default", "asset", shape, "asset", offset=offset, material=material))
    return path.stem, parts
