"""Image quality against time: PSNR and SSIM of the left view against a high-spp reference, on glass,
metal and matte pixels separately, at several spp with and without denoising, for each backend; plus the
left-right photometric warp error (denoising must keep the views consistent). Prints one JSON object.

Usage: python bench/quality_bench.py [--preset tabletop] [--scenes 2] [--size 240x135] [--spp 16 32 64 256]
       [--reference-spp 1024] [--backends mitsuba blender]
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

from clearstereo.groundtruth import compute_ground_truth
from clearstereo.materials.textures import linear_to_srgb
from clearstereo.render.check import _interior, sample_right_at
from clearstereo.scenes.config import SceneConfig
from clearstereo.scenes.layouts import sample_seed, scene_rand
from clearstereo.scenes.presets import preset
from clearstereo.schema import from_dict

REGIONS = {"glass": (3,), "metal": (2,), "matte": (0,)}


def psnr(a: np.ndarray, b: np.ndarray, mask: np.ndarray) -> float:
    mse = float(((a - b) ** 2)[mask].mean())
    return float("inf") if mse == 0 else 10 * np.log10(1.0 / mse)


def _box(x: np.ndarray, r: int = 3) -> np.ndarray:
    """Mean over a (2r+1)^2 window (edges replicated), by summed-area tables."""
    p = np.pad(x, r, mode="edge")
    c = np.pad(p.cumsum(0).cumsum(1), ((1, 0), (1, 0)))
    k = 2 * r + 1
    return (c[k:, k:] - c[:-k, k:] - c[k:, :-k] + c[:-k, :-k]) / (k * k)


def ssim(a: np.ndarray, b: np.ndarray, mask: np.ndarray) -> float:
    """Mean SSIM (7x7 box windows, on luminance in [0, 1]) over the mask."""
    la, lb = a @ [0.2126, 0.7152, 0.0722], b @ [0.2126, 0.7152, 0.0722]
    c1, c2 = 0.01**2, 0.03**2
    ma, mb = _box(la), _box(lb)
    va, vb, cov = _box(la * la) - ma**2, _box(lb * lb) - mb**2, _box(la * lb) - ma * mb
    s = ((2 * ma * mb + c1) * (2 * cov + c2)) / ((ma**2 + mb**2 + c1) * (va + vb + c2))
    return float(s[mask].mean())


def warp_error(left: np.ndarray, right: np.ndarray, gt) -> float:
    """Median |left - right warped by the true disparity| on visible, interior matte pixels (sRGB in [0, 1])."""
    vis = (gt.occ_left == 255) & (gt.class_left == 0)
    warped, ok = sample_right_at(right, gt.disp_left)
    m = _interior(vis, gt.disp_left) & ok
    return float(np.median(np.abs(warped - left).mean(axis=2)[m])) if m.any() else float("nan")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--preset", default="tabletop")
    ap.add_argument("--scenes", type=int, default=2)
    ap.add_argument("--size", default="240x135")
    ap.add_argument("--spp", nargs="+", type=int, default=[16, 32, 64, 256])
    ap.add_argument("--reference-spp", type=int, default=1024)
    ap.add_argument("--backends", nargs="+", default=["mitsuba", "blender"])
    args = ap.parse_args()
    from clearstereo.render.backends import make_backend

    w, h = map(int, args.size.split("x"))
    cfg = from_dict(SceneConfig, {**preset(args.preset), "width": w, "height": h})
    scenes = [scene_rand(sample_seed(0, i), cfg) for i in range(args.scenes)]
    meshes = [s.world_meshes() for s in scenes]
    gts = [compute_ground_truth(s, m) for s, m in zip(scenes, meshes)]
    srgb = lambda x: linear_to_srgb(x).astype(np.float64)  # noqa: E731
    report = {
        "preset": args.preset,
        "size": args.size,
        "scenes": args.scenes,
        "reference_spp": args.reference_spp,
        "cpu_count": os.cpu_count(),
        "results": {},
    }
    for backend in args.backends:
        ref_be = make_backend(backend, spp=args.reference_spp)
        refs = [ref_be.render(s, m, seed=99) for s, m in zip(scenes, meshes)]
        rows = {}
        for spp in args.spp:
            for denoise in (False, True):
                be = make_backend(backend, spp=spp, denoise=denoise)
                be.render(scenes[0], meshes[0], seed=0)  # kernels compiled, Cycles loaded
                t0 = time.perf_counter()
                imgs = [be.render(s, m, seed=k) for k, (s, m) in enumerate(zip(scenes, meshes))]
                seconds = (time.perf_counter() - t0) / len(scenes)
                row = {"seconds_per_pair": round(seconds, 3)}
                for region, classes in REGIONS.items():
                    vals = [
                        (
                            psnr(srgb(i["left"]), srgb(r["left"]), np.isin(g.class_left, classes)),
                            ssim(srgb(i["left"]), srgb(r["left"]), np.isin(g.class_left, classes)),
                        )
                        for i, r, g in zip(imgs, refs, gts)
                        if np.isin(g.class_left, classes).sum() >= 20
                    ]
                    row[region] = (
                        {
                            "psnr": round(float(np.mean([v[0] for v in vals])), 3),
                            "ssim": round(float(np.mean([v[1] for v in vals])), 4),
                            "images": len(vals),
                        }
                        if vals
                        else {"images": 0}
                    )
                row["lr_warp_error"] = round(
                    float(np.nanmean([warp_error(srgb(i["left"]), srgb(i["right"]), g) for i, g in zip(imgs, gts)])), 5
                )
                rows[f"{spp}spp{'+denoise' if denoise else ''}"] = row
                print(json.dumps({backend: {f"{spp}spp{'+denoise' if denoise else ''}": row}}), flush=True)
        ref_warp = float(np.nanmean([warp_error(srgb(r["left"]), srgb(r["right"]), g) for r, g in zip(refs, gts)]))
        report["results"][backend] = {"reference_lr_warp_error": round(ref_warp, 5), **rows}
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
