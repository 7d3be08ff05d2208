"""Image quality against time: PSNR and SSIM of the left view against a high-spp reference, on glass, metal and
matte pixels separately, and the left-right photometric warp error (denoising must keep the views consistent),
for render configurations side by side. Prints one JSON object.

Each configuration is a backend's options: `--config NAME:key=value,key=value` (repeatable), e.g. today's
room default against a candidate. Without --config: each --spp with and without denoising, per --backend.
Images are compared as the dataset writes them: white-balanced and exposed as the camera meters the first
configuration's view (one scale per scene for every configuration and the reference), then sRGB.

The reference (Mitsuba) is rendered over a window of the frame (`--reference-window`, where the scene's glass
and metal are densest), in passes of 128 spp, so that 1024 spp at 960x540 fit in minutes; the configurations
render the whole frame (the denoiser sees all of it) and are scored inside the window.

The detail kept (render.picture): the window's luma power at 0.2-0.5 cycles a pixel over the reference's
(`fine_power_ratio`: 1 the reference's fine detail, below 1 smoothed away, above 1 noise added) and both
spectrum slopes, per scene and their mean.

Usage: python bench/quality_bench.py --preset room --scenes 4 --size 960x540 --reference-window 320x180 [--reference-denoise]
       --config main:spp=16,denoise=true,rr_depth=2,media=volpath,light_sampling=uniform,guide_spp=16
       --config new:spp=16,denoise=true,rr_depth=2
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import os
import sys
import time
from pathlib import Path

import numpy as np
import record
import yaml

from clearstereo.colour import linear_to_srgb
from clearstereo.dataset.check import _interior, sample_right_at
from clearstereo.groundtruth import compute_ground_truth
from clearstereo.render.camera import exposure_of, settings, white_balance_gains
from clearstereo.render.picture import fine_power, spectrum_slope
from clearstereo.scenes.description.config import SceneConfig
from clearstereo.scenes.description.presets import preset
from clearstereo.scenes.samplers.layouts import sample_seed, scene_rand
from clearstereo.schema import from_dict

REGIONS = {"glass": (3,), "metal": (2,), "matte": (0,)}
PASS_SPP = 128  # reference samples per pass (memory stays that of a 128-spp render)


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


def window(classes: np.ndarray, size: tuple[int, int]) -> tuple[int, int, int, int]:
    """(x, y, w, h): the window of `size` (the frame if it is smaller) with the most glass and metal, a metal
    pixel counting as ten glass ones (rooms hold 10-30x more glass than metal; each region needs pixels)."""
    h, w = classes.shape
    cw, ch = min(size[0], w), min(size[1], h)
    dense = (classes == 3) + 10.0 * (classes == 2)
    c = np.pad(dense.cumsum(0).cumsum(1), ((1, 0), (1, 0)))
    counts = c[ch:, cw:] - c[:-ch, cw:] - c[ch:, :-cw] + c[:-ch, :-cw]
    y, x = np.unravel_index(int(np.argmax(counts)), counts.shape)
    return int(x), int(y), cw, ch


def reference_mitsuba(scene, meshes, spp: int, win, cache: Path | None = None, denoised: bool = False) -> np.ndarray:
    """Left view over the window, `spp` samples in passes, with Mitsuba's own integrators (volpath where a
    medium is), uniform light picks and independent samples: an estimator independent of the ones under test.
    `denoised`: then through OIDN with guides of as many samples (the noise a raw reference keeps through glass
    would count as fine detail; at 1024 spp the denoiser has little left to remove and no reason to smooth).
    `cache`: a folder keeping references between runs (by scene, window, spp and denoising)."""
    from clearstereo.render.backends import make_backend

    camera = scene.info.get("camera")
    if camera and "sensor" in camera:  # the camera's sensor acts after the renderer: not part of a linear reference
        scene = dataclasses.replace(scene, info={**scene.info, "camera": {k: v for k, v in camera.items() if k != "sensor"}})
    key = hashlib.sha256(f"{scene.to_json()}{win}{spp}{'denoised' if denoised else ''}".encode()).hexdigest()[:16]
    if cache is not None and (cache / f"{key}.npy").exists():
        return np.load(cache / f"{key}.npy")
    be = make_backend("mitsuba", spp=PASS_SPP, media="volpath", light_sampling="uniform", sampler="independent")
    d = be.scene_dict(scene, meshes)
    x, y, w, h = win
    d["left"]["film"].update({"crop_offset_x": x, "crop_offset_y": y, "crop_width": w, "crop_height": h})
    d.pop("right")
    mscene = be.mi.load_dict(d)
    passes = max(1, spp // PASS_SPP)
    ref = sum(np.array(be.mi.render(mscene, spp=PASS_SPP, seed=1000 + k), dtype=np.float64)[..., :3] for k in range(passes)) / passes
    if denoised:
        from clearstereo.render.backends.oidn import denoise

        aux = sum(
            np.array(be.mi.render(mscene, spp=PASS_SPP, seed=5000 + k, integrator=be._aux()), dtype=np.float64) for k in range(passes)
        )
        ref = denoise(ref.astype(np.float32), (aux / passes).astype(np.float32)).astype(np.float64)
    if cache is not None:
        cache.mkdir(parents=True, exist_ok=True)
        np.save(cache / f"{key}.npy", ref)
    return ref


def parse_config(text: str) -> tuple[str, str, dict]:
    """NAME:key=value,... -> (name, backend, options); backend=... picks the backend (default mitsuba)."""
    name, _, body = text.partition(":")
    options = {k: yaml.safe_load(v) for k, v in (kv.split("=", 1) for kv in body.split(",") if kv)}
    return name, options.pop("backend", "mitsuba"), options


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--preset", default="tabletop")
    ap.add_argument("--scenes", type=int, default=2)
    ap.add_argument("--size", default="240x135")
    ap.add_argument("--config", action="append", default=[], help="NAME:key=value,... backend options (repeatable)")
    ap.add_argument("--spp", nargs="+", type=int, default=[16, 32, 64, 256], help="without --config: these spp")
    ap.add_argument("--reference-spp", type=int, default=1024)
    ap.add_argument("--reference-window", default=None, help="WxH window the reference covers (default: the frame)")
    ap.add_argument("--reference-cache", type=Path, default=None, help="folder keeping references between runs")
    ap.add_argument("--reference-denoise", action="store_true", help="denoise the reference too (OIDN, guides of as many samples)")
    ap.add_argument("--backends", nargs="+", default=["mitsuba", "blender"], help="without --config: these backends")
    args = ap.parse_args()
    from clearstereo.render.backends import make_backend

    w, h = map(int, args.size.split("x"))
    cfg = from_dict(SceneConfig, {**preset(args.preset), "width": w, "height": h})
    scenes = [scene_rand(sample_seed(0, i), cfg) for i in range(args.scenes)]
    meshes = [s.world_meshes() for s in scenes]
    gts = [compute_ground_truth(s, m) for s, m in zip(scenes, meshes)]
    size = tuple(map(int, args.reference_window.split("x"))) if args.reference_window else (w, h)
    wins = [window(g.class_left, size) for g in gts]
    configs = [parse_config(c) for c in args.config] or [
        (f"{b}@{spp}spp{'+denoise' if dn else ''}", b, {"spp": spp, "denoise": dn})
        for b in args.backends
        for spp in args.spp
        for dn in (False, True)
    ]
    report = {
        "preset": args.preset,
        "size": args.size,
        "scenes": args.scenes,
        "reference_spp": args.reference_spp,
        "reference_denoised": args.reference_denoise,
        "reference_windows": wins,
        "cpu_count": os.cpu_count(),
        "results": {},
    }
    t0 = time.perf_counter()
    refs = [
        reference_mitsuba(s, m, args.reference_spp, win, args.reference_cache, args.reference_denoise)
        for s, m, win in zip(scenes, meshes, wins)
    ]
    report["reference_s"] = round(time.perf_counter() - t0, 1)
    scale = None  # per scene: white balance x exposure, metered on the first configuration's left view

    def srgb(lin, k):
        return linear_to_srgb(lin * scale[k]).astype(np.float64)

    def crop(img, k):
        x, y, cw, ch = wins[k]
        return img[y : y + ch, x : x + cw]

    for name, backend, options in configs:
        for key in ("sequential", "ground_truth"):  # render_bench's: where the ground truth runs, not how images look
            options.pop(key, None)
        be = make_backend(backend, **options)
        be.render(scenes[0], meshes[0], seed=0)  # kernels compiled, Cycles loaded
        t = time.perf_counter()
        imgs = [be.render(s, m, seed=k) for k, (s, m) in enumerate(zip(scenes, meshes))]
        seconds = (time.perf_counter() - t) / len(scenes)
        if scale is None:
            scale = []
            for s, i in zip(scenes, imgs):
                gains = white_balance_gains(s, i["left"], settings(s)["white_balance"])
                scale.append(gains * exposure_of(s, i["left"][..., :3] * gains, settings(s)["tone"]))
        row = {"options": options, "backend": backend, "seconds_per_pair": round(seconds, 3)}
        for region, classes in REGIONS.items():
            vals = []
            for k, (i, r, g) in enumerate(zip(imgs, refs, gts)):
                mask = crop(np.isin(g.class_left, classes), k)
                if mask.sum() >= 20:
                    a, b = srgb(crop(i["left"][..., :3], k), k), srgb(r, k)
                    vals.append((psnr(a, b, mask), ssim(a, b, mask)))
            row[region] = (
                {
                    "psnr": round(float(np.mean([v[0] for v in vals])), 3),
                    "ssim": round(float(np.mean([v[1] for v in vals])), 4),
                    "images": len(vals),
                }
                if vals
                else {"images": 0}
            )
            row[region]["psnr_per_scene"] = [round(v[0], 3) for v in vals]
        # the detail kept: the window's fine luma power against the reference's, and both spectrum slopes
        detail = []
        for k, (i, r) in enumerate(zip(imgs, refs)):
            view, ref = srgb(crop(i["left"][..., :3], k), k), srgb(r, k)
            detail.append((fine_power(view, ref), spectrum_slope(view), spectrum_slope(ref)))
        row["fine_power_ratio"] = round(float(np.mean([d[0] for d in detail])), 4)
        row["fine_power_ratio_per_scene"] = [round(d[0], 4) for d in detail]
        row["spectrum_slope"] = round(float(np.mean([d[1] for d in detail])), 3)
        row["reference_spectrum_slope"] = round(float(np.mean([d[2] for d in detail])), 3)
        warps = [warp_error(srgb(i["left"][..., :3], k), srgb(i["right"][..., :3], k), g) for k, (i, g) in enumerate(zip(imgs, gts))]
        row["lr_warp_error"] = round(float(np.nanmean(warps)), 5)
        row["lr_warp_error_per_scene"] = [round(float(x), 5) for x in warps]
        report["results"][name] = row
        print(json.dumps({name: row}), file=sys.stderr, flush=True)  # as it goes; stdout holds the one JSON object
    print(record.dumps(report))


if __name__ == "__main__":
    main()
