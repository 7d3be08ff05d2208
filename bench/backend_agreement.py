"""How far Mitsuba's and Cycles' images of the same scenes are apart, per Booster class region, next to the
Monte Carlo noise (Mitsuba against itself with another seed). Prints one JSON object: per scene and class the
relative difference of the region's mean colour (|cycles - mitsuba| / mitsuba, worst channel) and the noise's
(each scene's row goes to stderr as it is done).

Usage: python bench/backend_agreement.py [--preset room] [--scenes 4] [--size 160x90] [--spp 128]
       python bench/backend_agreement.py --preset blend --blend kitchen.blend   (a .blend world)
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np
import record

from clearstereo.groundtruth import compute_ground_truth
from clearstereo.render.backends import make_backend
from clearstereo.scenes.description.config import SceneConfig
from clearstereo.scenes.description.presets import preset
from clearstereo.scenes.samplers.layouts import sample_seed, scene_rand
from clearstereo.schema import from_dict


def relative(a: np.ndarray, b: np.ndarray) -> float:
    return float((np.abs(a - b) / np.maximum(np.abs(a), 1e-4)).max())


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--preset", default="room")
    ap.add_argument("--scenes", type=int, default=4)
    ap.add_argument("--size", default="160x90")
    ap.add_argument("--spp", type=int, default=128)
    ap.add_argument("--blend", help="the .blend world of the blend preset")
    args = ap.parse_args()
    w, h = map(int, args.size.split("x"))
    world = {"world": {"blend": args.blend}} if args.blend else {}
    cfg = from_dict(SceneConfig, {**preset(args.preset), "width": w, "height": h, **world})
    mitsuba, cycles = make_backend("mitsuba", spp=args.spp), make_backend("blender", spp=args.spp)
    rows = []
    for i in range(args.scenes):
        scene = scene_rand(sample_seed(0, i), cfg)
        meshes = scene.world_meshes()
        gt = compute_ground_truth(scene, meshes)
        a = mitsuba.render(scene, meshes, seed=0)["left"]
        b = mitsuba.render(scene, meshes, seed=1)["left"]
        c = cycles.render(scene, meshes, seed=0)["left"]
        row = {
            "scene": i,
            "whole": {"difference": relative(a.mean((0, 1)), c.mean((0, 1))), "noise": relative(a.mean((0, 1)), b.mean((0, 1)))},
        }
        for cls in range(4):
            mask = gt.class_left == cls
            if mask.sum() >= 50:
                row[f"class{cls}"] = {
                    "pixels": int(mask.sum()),
                    "difference": round(relative(a[mask].mean(0), c[mask].mean(0)), 4),
                    "noise": round(relative(a[mask].mean(0), b[mask].mean(0)), 4),
                }
        rows.append(row)
        print(json.dumps(row), file=sys.stderr, flush=True)  # as it goes; stdout holds the one JSON object
    summary = {}
    for key in ("whole", "class0", "class1", "class2", "class3"):
        vals = [r[key] for r in rows if key in r]
        if vals:
            summary[key] = {
                "median_difference": round(float(np.median([v["difference"] for v in vals])), 4),
                "max_difference": round(float(np.max([v["difference"] for v in vals])), 4),
                "median_noise": round(float(np.median([v["noise"] for v in vals])), 4),
            }
    print(record.dumps({"preset": args.preset, "size": args.size, "spp": args.spp, "scenes": rows, "summary": summary}))


if __name__ == "__main__":
    main()
