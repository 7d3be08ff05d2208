"""How long a user's .blend world takes before rendering: loading and triangulating it, finding supports and
placing objects and a rig, and the ground truth of one pair, for the demo kitchen grown to about a million
triangles (a dense curtain of subdivided cloth and a row of high-resolution vases, array-modified).

    python bench/world_bench.py [--triangles 1000000] [--size 960x540] [--samples 3]

Prints one JSON object: the file's triangle count, the first load (open + depsgraph + triangulation), the
per-sample layout (supports, placement, rig) and ground-truth times, and a second load in the same process
(cached: a worker reads its .blend once).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import record


def dense_kitchen(path: Path, triangles: int) -> Path:
    """The demo kitchen plus a subdivided curtain and an arrayed row of dense vases: about `triangles` in all."""
    import math

    from clearstereo.bpymodule import bpy_module, quiet_stdout
    from clearstereo.scenes.worlds.kitchen import build_kitchen

    build_kitchen(path)
    bpy = bpy_module()
    with quiet_stdout(stderr=True):
        bpy.ops.wm.open_mainfile(filepath=str(path))
    cloth = bpy.data.materials["plaster"]
    bpy.ops.mesh.primitive_plane_add(size=1.0, location=(1.0, 1.6, 1.55))
    curtain = bpy.context.active_object
    curtain.scale, curtain.rotation_euler = (1.3, 1.0, 1.0), (math.radians(90), 0.0, 0.0)
    curtain.data.materials.append(cloth)
    # a plane subdivided n times has 2 * 4^n triangles: half the budget here, half in the vases
    levels = max(1, round(math.log(max(triangles / 2, 2) / 2, 4)))
    sub = curtain.modifiers.new("cloth", "SUBSURF")
    sub.subdivision_type, sub.levels, sub.render_levels = "SIMPLE", levels, levels
    wave = curtain.modifiers.new("folds", "WAVE")
    wave.height, wave.width, wave.narrowness = 0.02, 0.3, 1.0
    rings = max(8, int(math.sqrt(triangles / 2 / 32)))  # a UV sphere of r rings and 2r segments: about 4 r^2 triangles
    bpy.ops.mesh.primitive_uv_sphere_add(segments=2 * rings, ring_count=rings, radius=0.06, location=(-1.8, -1.5, 0.06))
    vase = bpy.context.active_object
    vase.data.materials.append(bpy.data.materials["jar_glass"])
    row = vase.modifiers.new("row", "ARRAY")
    row.count, row.relative_offset_displace = 8, (1.2, 0.0, 0.0)
    with quiet_stdout(stderr=True):
        bpy.ops.wm.save_as_mainfile(filepath=str(path), compress=True)
    return path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--triangles", type=int, default=1_000_000)
    ap.add_argument("--size", default="960x540")
    ap.add_argument("--samples", type=int, default=3)
    args = ap.parse_args()
    w, h = (int(v) for v in args.size.split("x"))

    from clearstereo.groundtruth import compute_ground_truth
    from clearstereo.materials.library import load_library
    from clearstereo.scenes.description.config import SceneConfig
    from clearstereo.scenes.description.presets import preset
    from clearstereo.scenes.samplers.layouts import sample_seed, scene_rand
    from clearstereo.scenes.worlds import blendfile
    from clearstereo.schema import from_dict

    with tempfile.TemporaryDirectory(prefix="world-bench-") as tmp:
        path = dense_kitchen(Path(tmp) / "kitchen.blend", args.triangles)
        t0 = time.perf_counter()
        world = blendfile.read_blend(path)
        t_load = time.perf_counter() - t0
        cfg = from_dict(SceneConfig, {**preset("blend"), "width": w, "height": h, "world": {"blend": str(path)}})
        library = load_library(cfg.materials.library)
        layout, meshes_s, gt = [], [], []
        for i in range(args.samples):
            t0 = time.perf_counter()
            scene = scene_rand(sample_seed(0, i), cfg, library)
            t1 = time.perf_counter()
            meshes = scene.world_meshes()
            t2 = time.perf_counter()
            compute_ground_truth(scene, meshes)
            t3 = time.perf_counter()
            layout.append(t1 - t0)
            meshes_s.append(t2 - t1)
            gt.append(t3 - t2)
        t0 = time.perf_counter()
        blendfile.read_blend(path)
        t_again = time.perf_counter() - t0
    print(
        record.dumps(
            {
                "triangles": world.triangles,
                "materials": len(world.groups),
                "size": [w, h],
                "load_s": round(t_load, 3),
                "layout_s": [round(v, 3) for v in layout],
                "meshes_s": [round(v, 3) for v in meshes_s],
                "ground_truth_s": [round(v, 3) for v in gt],
                "second_load_s": round(t_again, 6),
                "objects_placed": scene.info["world"]["objects_placed"],
            }
        )
    )


if __name__ == "__main__":
    main()
