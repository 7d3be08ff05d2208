"""Data-engine speed: ground truth for both views, and Mitsuba render time per pair, per resolution.

Prints one JSON object. Usage: python bench/render_bench.py [--scenes 3] [--variants scalar_rgb llvm_ad_rgb]
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

import numpy as np  # noqa: E402

from render.groundtruth import compute_ground_truth  # noqa: E402
from scenes.config import SceneConfig, preset  # noqa: E402
from scenes.layouts import sample_seed, scene_rand  # noqa: E402
from confschema import from_dict  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenes", type=int, default=3)
    ap.add_argument("--variants", nargs="+", default=["llvm_ad_rgb", "scalar_rgb"])
    ap.add_argument("--spp", nargs="+", type=int, default=[16, 64])
    ap.add_argument("--sizes", nargs="+", default=["480x270", "960x540"])
    ap.add_argument("--scalar-scenes", type=int, default=1, help="scalar is slow: fewer scenes")
    args = ap.parse_args()
    from render.mitsuba_backend import MitsubaBackend

    report = {"cpu_count": os.cpu_count(), "results": []}
    for size in args.sizes:
        w, h = map(int, size.split("x"))
        cfg = from_dict(SceneConfig, {**preset("tabletop"), "width": w, "height": h})
        scenes = [scene_rand(sample_seed(0, i), cfg) for i in range(args.scenes)]
        meshes = [s.world_meshes() for s in scenes]
        compute_ground_truth(scenes[0], meshes[0])  # warm-up (imports, first allocations)
        gt_times = []
        for s, m in zip(scenes, meshes):
            t = time.perf_counter()
            compute_ground_truth(s, m)
            gt_times.append(time.perf_counter() - t)
        gt = float(np.mean(gt_times))
        row = {"size": size, "triangles_mean": float(np.mean([sum(len(x.faces) for x in m) for m in meshes])),
               "gt_both_views_s": gt, "render": {}}
        for variant in args.variants:
            for spp in args.spp:
                be = MitsubaBackend(spp=spp, variant=variant)
                n = args.scalar_scenes if variant.startswith("scalar") else args.scenes
                be.render(scenes[0], meshes[0], seed=0)  # first render compiles kernels (llvm)
                times = []
                for s, m in list(zip(scenes, meshes))[:n]:
                    t = time.perf_counter()
                    be.render(s, m, seed=1)
                    times.append(time.perf_counter() - t)
                pair = float(np.mean(times))
                row["render"][f"{variant}@{spp}spp"] = {"pair_s": pair, "gt_share_of_total": gt / (gt + pair)}
        report["results"].append(row)
        print(json.dumps(row), file=sys.stderr)
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
