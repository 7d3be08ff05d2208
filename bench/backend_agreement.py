"""How far Mitsuba's and Cycles' images of the same scenes are apart, per Booster class region, next to the
Monte Carlo noise (Mitsuba against itself with another seed). Prints one JSON object: per scene and class the
relative difference of the region's mean colour (|cycles - mitsuba| / mitsuba, worst channel) and the noise's,
each also without the brightest 0.5 % of the region's pixels (fireflies), and each image's brightest pixel (each
scene's row goes to stderr as it is done).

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

TRIM = 0.005  # the brightest share of a region's pixels left out of its trimmed mean


def relative(a: np.ndarray, b: np.ndarray) -> float:
    return float((np.abs(a - b) / np.maximum(np.abs(a), 1e-4)).max())


def trimmed_mean(pixels: np.ndarray) -> np.ndarray:
    """Mean colour without the brightest TRIM of the pixels (by luminance): a path that finds a small bright light
    through glass (a firefly) moves a region's plain mean by more than the renderers differ; neither renderer
    clamps, so each image is trimmed alike."""
    lum = pixels @ np.array([0.2126, 0.7152, 0.0722])
    keep = lum <= np.quantile(lum, 1.0 - TRIM)
    return pixels[keep].mean(0)


def compare(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> dict:
    """Cycles (c) against Mitsuba (a), and Mitsuba against itself with another seed (b), on one region's pixels."""
    out = {"pixels": len(a), "difference": relative(a.mean(0), c.mean(0)), "noise": relative(a.mean(0), b.mean(0))}
    out |= {"difference_trimmed": relative(trimmed_mean(a), trimmed_mean(c)), "noise_trimmed": relative(trimmed_mean(a), trimmed_mean(b))}
    out |= {"brightest": [float(x.max()) for x in (a, b, c)]}
    return {k: [round(x, 4) for x in v] if isinstance(v, list) else round(v, 4) if isinstance(v, float) else v for k, v in out.items()}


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
        a = mitsuba.render(scene, meshes, seed=0)["left"][..., :3]
        b = mitsuba.render(scene, meshes, seed=1)["left"][..., :3]
        c = cycles.render(scene, meshes, seed=0)["left"][..., :3]
        row = {"scene": i, "whole": compare(*(x.reshape(-1, 3) for x in (a, b, c)))}
        for cls in range(4):
            mask = gt.class_left == cls
            if mask.sum() >= 50:
                row[f"class{cls}"] = compare(a[mask], b[mask], c[mask])
        rows.append(row)
        print(json.dumps(row), file=sys.stderr, flush=True)  # as it goes; stdout holds the one JSON object
    summary = {}
    for key in ("whole", "class0", "class1", "class2", "class3"):
        vals = [r[key] for r in rows if key in r]
        if vals:
            summary[key] = {
                f"{stat}_{what}": round(float(f([v[what] for v in vals])), 4)
                for what in ("difference", "noise", "difference_trimmed", "noise_trimmed")
                for stat, f in (("median", np.median), ("max", np.max))
            }
    print(record.dumps({"preset": args.preset, "size": args.size, "spp": args.spp, "scenes": rows, "summary": summary}))


if __name__ == "__main__":
    main()
