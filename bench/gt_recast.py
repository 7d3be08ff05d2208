"""An independent re-cast of room ground truth: every behind and layer label of N room samples (glass doors and
filled, partly layered containers forced on) against a float64 brute-force walk over every triangle
(tests/reference_walk.py: no Embree, no grid). Pixels next to a silhouette (a 4-neighbour whose first object
differs) are counted apart, since there a pixel-centre ray may graze a triangle edge that float32 and float64
decide differently. Prints one JSON object.
Usage: python bench/gt_recast.py [--num 24] [--size 120x68] [--seed 0]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import record


def _reference_walk():
    """tests/reference_walk.py, imported by its file path (benches leave the import path alone)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("reference_walk", Path(__file__).resolve().parents[1] / "tests" / "reference_walk.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--num", type=int, default=24)
    ap.add_argument("--size", default="120x68")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    brute_force_layers = _reference_walk().brute_force_layers
    from clearstereo.dataset.config import load_config
    from clearstereo.groundtruth import compute_ground_truth
    from clearstereo.scenes.samplers.layouts import sample_seed, scene_rand

    w, h = (int(v) for v in args.size.split("x"))
    sets = ["scene.objects.glass_door_prob=1.0", "scene.objects.layered_prob=0.5"]
    cfg = load_config("room", width=w, height=h, sets=sets)
    worst, worst_edge, off, off_edge, layers, pixels, doors, liquids = 0.0, 0.0, 0, 0, 0, 0, 0, 0
    t0 = time.perf_counter()
    for i in range(args.num):
        scene = scene_rand(sample_seed(args.seed, i), cfg.scene)
        doors += bool(scene.info["room"]["glass_door"]["placed"])
        liquids += sum(o.family == "liquid" for o in scene.objects)
        meshes = scene.world_meshes()
        gt = compute_ground_truth(scene, meshes)
        ref = brute_force_layers(scene, meshes)
        inst = gt.instance_left.astype(np.int64)
        pad = np.pad(inst, 1, mode="edge")
        edge = np.zeros_like(inst, dtype=bool)
        for di, dj in ((0, 1), (2, 1), (1, 0), (1, 2)):
            edge |= pad[di : di + h, dj : dj + w] != inst
        edge = edge.ravel()
        disp = gt.layers_disp.reshape(len(gt.layers_disp), -1)
        behind = gt.disp_left_behind.ravel()
        fb = scene.rig.fx * scene.rig.baseline
        for px, walk in enumerate(ref):
            n = int((disp[:, px] > 0).sum())
            want = np.array([fb / t for t, _ in walk])
            if n != len(walk):
                err = np.inf
            elif walk:
                err = max(float(np.abs(disp[:n, px] - want).max()), abs(float(behind[px]) - float(want[-1])) if n > 1 else 0.0)
            else:
                err = 0.0
            pixels += 1
            layers += len(walk)
            if edge[px]:
                worst_edge = max(worst_edge, err)
                off_edge += err > 1e-4
            else:
                worst = max(worst, err)
                off += err > 1e-4
    print(
        record.dumps(
            {
                "samples": args.num,
                "size": args.size,
                "pixels": pixels,
                "layers": layers,
                "samples_with_a_door": doors,
                "liquid_surfaces": liquids,
                "max_error_px_away_from_silhouettes": worst,
                "pixels_beyond_1e-4_px_away_from_silhouettes": off,
                "max_error_px_at_silhouettes": worst_edge if np.isfinite(worst_edge) else "layer count differs",
                "pixels_beyond_1e-4_px_at_silhouettes": off_edge,
                "seconds": round(time.perf_counter() - t0, 1),
            }
        )
    )


if __name__ == "__main__":
    main()
