"""Texture resolution from what the camera sees: no texel larger than a pixel.

A surface's texel is (metres per unit of UV) / resolution; a pixel at distance d spans d / f metres (f the
focal length in pixels). Each textured material is given the smallest power-of-two resolution at which its
texels are no larger than a pixel of the scene's camera at a reference width (`texel_width`: "auto", 4/3 of the
render width, so that a texel is at most 3/4 of a rendered pixel; or a fixed width, 1280 px for a 720p camera) at the
nearest depth either camera can see any of its surfaces at, taken no nearer than NEAREST (the closest the
rigs stand). Far walls get small textures, the table top under the lens a large one: detail where it is seen,
and no time spent on pixels that are never looked at.
"""

from __future__ import annotations

import dataclasses

import numpy as np

NEAREST = 0.3  # metres: the closest camera distance the detail is made for
SIZES = (128, 4096)  # the resolutions allowed (powers of two in between)
PRINT_MIN = 512  # printed text stays legible on small labels
OVERSAMPLE = 4 / 3  # "auto": texels at most 3/4 of a rendered pixel (the renderer's bilinear lookup then loses no detail)


def texel_width(setting: int | str, render_width: int) -> int:
    """The image width the textures are fitted to: the setting, or for "auto" 4/3 of the render width."""
    return int(round(render_width * OVERSAMPLE)) if setting == "auto" else int(setting)


def metres_per_uv(vertices: np.ndarray, faces: np.ndarray, uvs: np.ndarray) -> float:
    """The largest stretch of the UV map: over every triangle, the longest world length of one UV unit (the
    largest singular value of d(world)/d(uv))."""
    v, t = vertices[faces], uvs[faces]
    e = np.stack([v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]], -1)  # (T, 3, 2)
    d = np.stack([t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]], -1)  # (T, 2, 2)
    det = d[:, 0, 0] * d[:, 1, 1] - d[:, 0, 1] * d[:, 1, 0]
    ok = np.abs(det) > 1e-12
    if not ok.any():
        return 0.0
    inv = np.stack([np.stack([d[ok, 1, 1], -d[ok, 0, 1]], -1), np.stack([-d[ok, 1, 0], d[ok, 0, 0]], -1)], -2) / det[ok, None, None]
    j = e[ok] @ inv  # (T, 3, 2)
    gram = np.swapaxes(j, 1, 2) @ j
    return float(np.sqrt(np.linalg.eigvalsh(gram)[:, -1].max()))


def nearest_depth(rig, vertices: np.ndarray) -> float:
    """A lower bound on the planar depth at which either camera sees any point of the mesh: the larger of the
    bounding box's nearest depth and its nearest distance times the cosine of the half-diagonal field of
    view (a point in view at distance d lies at depth at least d cos(theta))."""
    lo, hi = vertices.min(0), vertices.max(0)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    tan_diag = np.hypot(max(rig.cx, rig.width - rig.cx) / rig.fx, max(rig.cy, rig.height - rig.cy) / rig.fy)
    best = np.inf
    for view in ("left", "right"):
        m = rig.camera_to_world(view)
        eye, forward = m[:3, 3], m[:3, 2]
        gap = np.maximum(np.maximum(lo - eye, eye - hi), 0.0)
        planar = float(((corners - eye) @ forward).min())
        best = min(best, max(planar, float(np.linalg.norm(gap)) / np.sqrt(1 + tan_diag**2)))
    return max(best, 0.0)


def resolution_for(stretch: float, distance: float, focal_px: float, printed: bool = False) -> int:
    need = stretch * focal_px / max(distance, NEAREST)
    res = int(2 ** np.ceil(np.log2(max(need, 1.0))))
    return int(np.clip(res, max(SIZES[0], PRINT_MIN if printed else 0), SIZES[1]))


def fit_resolutions(scene, width_px: int) -> None:
    """Set each textured material's texture, roughness-map and bump-map resolution for `scene`'s camera
    (focal length scaled to `width_px` across) in place."""
    from clearstereo.materials.spec import PRINT_KINDS

    rig = scene.rig
    focal = rig.fx * width_px / rig.width
    need: dict[str, int] = {}
    for obj, mesh in zip(scene.objects, scene.world_meshes()):
        m = scene.materials[obj.material]
        if (m.texture is None and m.roughness_map is None and m.bump_map is None) or mesh.uvs is None or not len(mesh.faces):
            continue
        printed = m.texture is not None and m.texture.kind in PRINT_KINDS
        res = resolution_for(metres_per_uv(mesh.vertices, mesh.faces, mesh.uvs), nearest_depth(rig, mesh.vertices), focal, printed)
        need[obj.material] = max(need.get(obj.material, 0), res)
    for key, res in need.items():
        m = scene.materials[key]
        changes = {}
        for name in ("texture", "roughness_map", "bump_map"):
            part = getattr(m, name)
            if part is not None and not (name == "texture" and part.kind == "image" and part.resolution >= res):
                changes[name] = dataclasses.replace(part, resolution=max(res, 8))
        scene.materials[key] = dataclasses.replace(m, **changes)
