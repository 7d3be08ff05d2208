"""Exact stereo ground truth from geometry: pixel-centre rays against the rendered triangles.

Nothing here depends on the image renderer, so every backend writes byte-identical ground truth.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from clearstereo.groundtruth.raycast import RayCaster
from clearstereo.groundtruth.walk import RECENT, Cutouts, next_hits, past_holes
from clearstereo.materials.spec import material_class
from clearstereo.scenes.description.scene import Scene, material_template  # noqa: F401 (re-exported)
from clearstereo.scenes.geometry.mesh import TriangleMesh

MAX_TRANSPARENT_LAYERS = 64  # nested glass: a cup behind a cup is 8 interfaces
OCCLUSION_MARGIN = 1e-4  # a right-view ray must reach within 0.01% of the point's distance to see it


@dataclass
class GroundTruth:
    depth_left: np.ndarray  # (H, W) float32 planar Z of the first surface, 0 where nothing is hit
    depth_right: np.ndarray
    disp_left: np.ndarray  # fx * baseline / Z, 0 where nothing is hit
    disp_right: np.ndarray
    depth_left_behind: np.ndarray  # first non-transparent surface along the same ray
    disp_left_behind: np.ndarray
    occ_left: np.ndarray  # uint8: 255 = the left first-surface point is the first surface seen by the right camera
    class_left: np.ndarray  # uint8 Booster class of the first surface, 255 = nothing
    instance_left: np.ndarray  # uint16 object index + 1, 0 = nothing
    material_left: np.ndarray  # uint16 index into material_table(scene) + 1, 0 = nothing
    # Every surface the left pixel ray crosses, nearest first, up to and including the first opaque one:
    # (L, H, W) disparity (0 = no such layer), Booster class (255) and object index + 1 (0). Layer 0 is the
    # first surface; the last valid layer is the behind-the-glass surface wherever that exists.
    layers_disp: np.ndarray
    layers_class: np.ndarray
    layers_instance: np.ndarray


def _disparity(z: np.ndarray, fx: float, baseline: float) -> np.ndarray:
    out = np.zeros_like(z)
    ok = np.isfinite(z) & (z > 0)
    out[ok] = fx * baseline / z[ok]
    return out


def material_table(scene: Scene) -> list[str]:
    """The material keys in id order (material_left holds id + 1)."""
    return list(scene.materials)


def compute_ground_truth(scene: Scene, meshes: list[TriangleMesh] | None = None, caster: RayCaster | None = None) -> GroundTruth:
    rig = scene.rig
    h, w = rig.height, rig.width
    meshes = scene.world_meshes() if meshes is None else meshes
    caster = RayCaster(meshes) if caster is None else caster
    mats = [scene.materials[o.material] for o in scene.objects]
    cut = Cutouts.of(caster, meshes, mats, [o.name for o in scene.objects])
    ids = {k: i for i, k in enumerate(material_table(scene))}
    material_ids = np.array([ids[o.material] + 1 for o in scene.objects] + [0], dtype=np.uint16)  # index -1 = miss
    transparent = np.array([m.transparent for m in mats] + [False], dtype=bool)  # index -1 = miss
    classes = np.array([material_class(m) for m in mats] + [255], dtype=np.uint8)

    depth = {}
    for view in ("left", "right"):
        o, d = rig.pixel_rays(view)
        t, prim = caster.intersect(o, d)
        t, prim, _, _ = past_holes(cut, o, d, t, prim)
        depth[view] = np.where(prim >= 0, t, 0.0)  # direction has camera-z 1: t is planar depth
        if view == "left":
            origins, dirs, prim_left = o, d, prim
    obj = np.where(prim_left >= 0, caster.owner[np.maximum(prim_left, 0)], -1)
    behind, steps = _layers(caster, cut, origins, dirs, prim_left, depth["left"], obj, transparent)
    visible = _visible_in_right(caster, cut, rig, origins, dirs, prim_left, depth["left"])

    f32 = lambda a: a.reshape(h, w).astype(np.float32)  # noqa: E731
    layers_disp, layers_class, layers_instance = _layer_maps(depth["left"], obj, steps, rig, classes)
    return GroundTruth(
        depth_left=f32(depth["left"]),
        depth_right=f32(depth["right"]),
        disp_left=f32(_disparity(depth["left"], rig.fx, rig.baseline)),
        disp_right=f32(_disparity(depth["right"], rig.fx, rig.baseline)),
        depth_left_behind=f32(behind),
        disp_left_behind=f32(_disparity(behind, rig.fx, rig.baseline)),
        occ_left=np.where(visible, 255, 0).astype(np.uint8).reshape(h, w),
        class_left=classes[obj].reshape(h, w),
        instance_left=(obj + 1).astype(np.uint16).reshape(h, w),
        material_left=material_ids[obj].reshape(h, w),
        layers_disp=layers_disp,
        layers_class=layers_class,
        layers_instance=layers_instance,
    )


def _layers(caster: RayCaster, cut: Cutouts | None, origins, dirs, prim_left, depth_left, obj, transparent):
    """Walk through transparent surfaces along the same straight ray; distances stay exact because each new
    hit is re-measured from the camera origin, not accumulated. Every surface crossed is a layer (0 = the first
    surface), up to and including the first opaque one. Returns (behind depth, the layers after the first:
    per step, the rays still walking, their depth there (0: nothing more) and object (-1))."""
    from clearstereo.groundtruth.kernels import remember  # numba: loaded by the first ground truth

    behind = depth_left.copy()
    steps = []
    idx = np.nonzero(transparent[obj])[0]
    t_cur = depth_left[idx]
    seen_prim = np.full((len(idx), RECENT), -1, dtype=np.int64)  # the last faces crossed, newest first
    seen_t = np.zeros((len(idx), RECENT))
    seen_prim[:, 0], seen_t[:, 0] = prim_left[idx], t_cur
    for _ in range(MAX_TRANSPARENT_LAYERS):
        if len(idx) == 0:
            break
        o, d = origins[idx], dirs[idx]
        p2, t_new = next_hits(caster, o, d, t_cur, seen_prim, seen_t)
        t_new, p2, seen_prim, seen_t = past_holes(cut, o, d, t_new, p2, seen_prim, seen_t)
        hit = p2 >= 0
        behind[idx] = np.where(hit, t_new, 0.0)
        owner = np.where(hit, caster.owner[np.maximum(p2, 0)], -1)
        steps.append((idx, np.where(hit, t_new, 0.0), owner))
        keep = hit & transparent[owner]
        kept = remember(seen_prim, seen_t, p2, t_new, keep)
        seen_prim, seen_t = seen_prim[:kept], seen_t[:kept]
        idx, t_cur = idx[keep], t_new[keep]
    behind[idx] = 0.0  # more layers than the limit: no valid label
    return behind, steps


def _layer_maps(depth_left, obj, steps, rig, classes):
    """(L, H, W) disparity (0 = no such layer), Booster class (255) and object index + 1 (0) of every layer."""
    shape = (1 + len(steps), rig.height * rig.width)
    disp, cls, inst = np.zeros(shape, np.float32), np.full(shape, 255, np.uint8), np.zeros(shape, np.uint16)
    disp[0], cls[0], inst[0] = _disparity(depth_left, rig.fx, rig.baseline), classes[obj], obj + 1
    for k, (idx, depth, owner) in enumerate(steps, start=1):
        disp[k, idx], cls[k, idx], inst[k, idx] = _disparity(depth, rig.fx, rig.baseline), classes[owner], owner + 1
    return (a.reshape(-1, rig.height, rig.width) for a in (disp, cls, inst))


def _visible_in_right(caster: RayCaster, cut: Cutouts | None, rig, origins, dirs, prim_left, depth_left) -> np.ndarray:
    """Occlusion: is the left first-surface point the first thing the right camera sees in its direction?"""
    h, w = rig.height, rig.width
    visible = np.zeros(h * w, dtype=bool)
    hit_idx = np.nonzero(prim_left >= 0)[0]
    if len(hit_idx):
        from clearstereo.groundtruth.kernels import points_at

        p = points_at(origins, dirs, depth_left, hit_idx)
        right = rig.camera_to_world("right")
        c = right[:3, 3]
        cam = (p - c) @ right[:3, :3]  # world -> right camera coordinates
        with np.errstate(divide="ignore", invalid="ignore"):
            x = rig.fx * cam[:, 0] / cam[:, 2] + rig.cx
            y = rig.fy * cam[:, 1] / cam[:, 2] + rig.cy
        inside = (cam[:, 2] > 0) & (x >= 0) & (x < w) & (y >= 0) & (y < h)
        if cut is None:
            blocked = caster.occluded(c[None], p - c, 1.0 - OCCLUSION_MARGIN)
        else:  # the first solid face from the right camera towards the point
            o = np.ascontiguousarray(np.broadcast_to(c, p.shape))
            t, prim = caster.intersect(o, p - c)
            t, prim, _, _ = past_holes(cut, o, p - c, t, prim)
            blocked = (prim >= 0) & (t < 1.0 - OCCLUSION_MARGIN)
        visible[hit_idx] = inside & ~blocked
    return visible
