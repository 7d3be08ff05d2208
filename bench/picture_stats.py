"""What a preset's pictures hold and how they look, over many samples: Booster class shares, the share of pixels
whose first surface is a transparent object (vessels, liquids, panes; not windows, doors or screens), how many
transparent objects are in view, clipped and near-black shares, and image statistics (RMS contrast, mean
luminance gradient, Hasler-Suesstrunk colourfulness), brightness as a camera shows it (the mean sRGB luma of
each image, the metered exposure and its EV offset, the sensor's gain) and, with --illuminations K, how much the
lighting set-ups of one scene differ (mean |set-up k - set-up 0| of the 8-bit images, over 255). With --shadows N,
the shadows the objects cast on their support, in N scenes rendered twice (with their objects and without them,
same lights): over the support pixels seen in both, the share darkened by 25 % or more, their median darkening
and the width of the shadows' soft edge (the penumbra, in pixels and millimetres).

Beside real photographs: each left view's noise (luma and chroma sigma, 8-bit units, from the finest diagonal
wavelet band) and its spectrum slope (render.picture), and the same of every photograph given with --photos
(PNG/JPEG files), or by default of the photographs scikit-image ships (four, and Middlebury's Motorcycle pair
at quarter size) where it is installed.

Renders N samples of a preset into a temporary dataset (Mitsuba, as `clearstereo render` does) and reads them
back. Prints one JSON object.
Usage: python bench/picture_stats.py [--preset room] [--num 100] [--size 160x90] [--spp 16] [--illuminations K] [--set F=V ...]
       [--photos FILE ...] [--keep DIR]
"""

from __future__ import annotations

import argparse
import copy
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import record

from clearstereo.colour import LUMA

CLIPPED = 254  # an 8-bit sRGB channel at or above this is saturated
BLACK = 10  # an 8-bit sRGB luminance below this is near black


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--preset", default="room")
    ap.add_argument("--num", type=int, default=100)
    ap.add_argument("--size", default="160x90")
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--illuminations", type=int, default=1)
    ap.add_argument("--set", action="append", default=[], help="a dataset config override, as render --set takes it")
    ap.add_argument("--shadows", type=int, default=0, help="measure the shadows on the support in this many scenes (and no more)")
    ap.add_argument("--photos", nargs="+", type=Path, help="photographs to compare with (default: scikit-image's, if installed)")
    ap.add_argument("--keep", type=Path, help="render the dataset here and keep it (default: a temporary folder)")
    args = ap.parse_args()
    for photo in args.photos or []:  # before minutes of rendering, not after
        if not photo.is_file():
            ap.error(f"--photos {photo}: no such file (a PNG or JPEG photograph)")
    if args.shadows:
        print(record.dumps(shadow_stats(args)))
        return
    from clearstereo import sample_format
    from clearstereo.render.picture import noise, spectrum_slope

    w, h = args.size.split("x")
    with tempfile.TemporaryDirectory() as tmp:
        out = args.keep or Path(tmp) / "ds"
        cmd = [
            sys.executable,
            "-m",
            "clearstereo",
            "render",
            "--preset",
            args.preset,
            "--num-scenes",
            str(args.num),
            "--width",
            w,
            "--height",
            h,
            "--spp",
            str(args.spp),
            "--seed",
            str(args.seed),
            "--out",
            str(out),
            "--workers",
            str(args.workers),
            "--illuminations",
            str(args.illuminations),
            "--quiet",
            *(a for kv in args.set for a in ("--set", kv)),
        ]
        if subprocess.run(cmd).returncode:  # render said why (a refused --keep folder, a --set): its one line stands
            sys.exit(2)
        clipped, black, exposures, per_image, looks, coverage, in_view, objects = 0, 0, [], [], [], [], [], []
        lumas, evs, gains, setups, noises, slopes, profiles, lamps = [], [], [], [], [], [], [], []
        total, classes = 0, np.zeros(5)
        for folder in sample_format.sample_folders(out):
            img = sample_format.read(folder, "left").astype(np.float64)
            lum = img @ LUMA
            c, b = int((img >= CLIPPED).any(axis=2).sum()), int((lum < BLACK).sum())
            clipped, black, total = clipped + c, black + b, total + lum.size
            per_image.append((c / lum.size, b / lum.size))
            meta = json.loads((folder / "meta.json").read_text())
            exposures.append(meta.get("exposure", 1.0))
            lumas.append(float(lum.mean() / 255.0))
            if "exposure_ev" in meta:
                evs.append(meta["exposure_ev"])
            if (meta.get("sensor") or {}).get("gain") is not None:
                gains.append(meta["sensor"]["gain"])
            for k in range(1, args.illuminations):
                other = sample_format.read(sample_format.illumination_dir(folder, k), "left").astype(np.float64)
                setups.append(float(np.abs(other - img).mean() / 255.0))
            looks.append(_looks(img, lum))
            noises.append(noise(img))
            slopes.append(spectrum_slope(img))
            profiles.append((meta.get("sensor") or {}).get("profile", "custom" if meta.get("sensor") else "none"))
            cls = sample_format.read(folder, "class_left")
            classes += np.bincount(np.minimum(cls.ravel(), 4), minlength=5)
            share, n, k = _objects_in_view(folder, sample_format)
            coverage.append(share)
            in_view.append(n)
            objects.append(k)
            lamps.append(_lamps(folder))
    per, looks = np.array(per_image), np.array(looks)
    print(
        record.dumps(
            {
                "preset": args.preset,
                "samples": len(per_image),
                "size": args.size,
                "spp": args.spp,
                "class_share": {name: float(v) for name, v in zip(("0", "1", "2", "3", "none"), classes / classes.sum())},
                "transparent_object_share_median": float(np.median(coverage)),
                "transparent_object_share_p25": float(np.percentile(coverage, 25)),
                "transparent_objects_in_view_median": float(np.median(in_view)),
                "samples_with_3_or_more_transparent_objects": float(np.mean(np.array(in_view) >= 3)),
                "objects_in_view_median": float(np.median(objects)),
                "objects_in_view_p10_p90": [float(np.percentile(objects, 10)), float(np.percentile(objects, 90))],
                "samples_with_8_to_25_objects_in_view": float(np.mean((np.array(objects) >= 8) & (np.array(objects) <= 25))),
                "rms_contrast_median": float(np.median(looks[:, 0])),
                "mean_gradient_median": float(np.median(looks[:, 1])),
                "colourfulness_median": float(np.median(looks[:, 2])),
                "clipped_share": clipped / total,
                "near_black_share": black / total,
                "clipped_share_p95_image": float(np.percentile(per[:, 0], 95)),
                "near_black_share_p95_image": float(np.percentile(per[:, 1], 95)),
                "exposure_min": float(np.min(exposures)),
                "exposure_median": float(np.median(exposures)),
                "exposure_max": float(np.max(exposures)),
                "exposure_p10_p90": [float(np.percentile(exposures, 10)), float(np.percentile(exposures, 90))],
                "luma_mean_median": float(np.median(lumas)),
                "luma_mean_p10_p90": [float(np.percentile(lumas, 10)), float(np.percentile(lumas, 90))],
                "exposure_ev_median": float(np.median(evs)) if evs else None,
                "sensor_gain_median": float(np.median(gains)) if gains else None,
                "sensor_gain_p10_p90": [float(np.percentile(gains, 10)), float(np.percentile(gains, 90))] if gains else None,
                "setup_difference_median": float(np.median(setups)) if setups else None,
                "sensor_profiles": {p: profiles.count(p) for p in sorted(set(profiles))},
                "noise_luma_median": float(np.median([n["luma"] for n in noises])),
                "noise_luma_min_max": [float(min(n["luma"] for n in noises)), float(max(n["luma"] for n in noises))],
                "noise_chroma_median": float(np.median([n["chroma"] for n in noises])),
                "noise_chroma_min_max": [float(min(n["chroma"] for n in noises)), float(max(n["chroma"] for n in noises))],
                "spectrum_slope_median": float(np.median(slopes)),
                "spectrum_slope_min_max": [float(min(slopes)), float(max(slopes))],
                "samples_with_every_lamp_sized": float(np.mean([all_sized for all_sized, _ in lamps])),
                "key_penumbra_mm_median": _median([w for _, w in lamps if w is not None]),
                "key_penumbra_mm_p10_p90": _p10_p90([w for _, w in lamps if w is not None]),
                "samples_with_a_sized_key": sum(w is not None for _, w in lamps),
                "photographs": photographs(args.photos),
                "definitions": f"clipped: any sRGB channel >= {CLIPPED}; near black: sRGB luminance < {BLACK}; "
                "key penumbra: the median over the placed things of the width 2 r h / (H - h) of the penumbra a key "
                "light of radius r, H above a thing's base, throws behind the thing's top edge h above that base, "
                "across the shadow's edge (from the scene's geometry: a photograph has none to read)",
            }
        )
    )


def _median(values: list[float]) -> float | None:
    return float(np.median(values)) if values else None


def _p10_p90(values: list[float]) -> list[float] | None:
    return [float(np.percentile(values, 10)), float(np.percentile(values, 90))] if values else None


def _lamps(folder) -> tuple[bool, float | None]:
    """Whether every lamp and spot of a sample has a size (no point or spot Light is left: each is a fixture),
    and the key light's penumbra at the things placed (mm; None without a sized key light)."""
    from clearstereo.dataset.stats import placed_objects
    from clearstereo.groundtruth.intersect import compound_of
    from clearstereo.scenes.description.scene import load_scene

    scene = load_scene(folder / "scene.json")
    all_sized = not any(light.kind in ("point", "spot") for light in scene.lights)
    key = next((f for f in scene.info.get("fixtures", []) if f["key"]), None)
    if key is None:
        return all_sized, None
    names = [o.name for o in scene.objects]
    meshes = scene.world_meshes()
    centre = meshes[names.index(key["emitter"])].vertices.mean(0)
    things = {o["name"] for o in placed_objects([{"name": o.name, "family": o.family} for o in scene.objects])}
    every, parts = set(names), {}
    for k, name in enumerate(names):
        owner = compound_of(name, every)
        if owner in things:
            parts.setdefault(owner, []).append(k)
    widths = []
    for ks in parts.values():
        z = np.concatenate([meshes[k].vertices[:, 2] for k in ks])
        base, h = float(z.min()), float(z.max() - z.min())
        height = float(centre[2]) - base
        if height > h > 0:
            widths.append(2 * key["radius"] * h / (height - h) * 1000.0)
    return all_sized, (float(np.median(widths)) if widths else None)


def photographs(paths: list[Path] | None) -> dict:
    """Noise and spectrum slope of each photograph (its file name the key), and the range of each over them."""
    from PIL import Image

    from clearstereo.render.picture import noise, spectrum_slope

    if paths:
        images = {p.name: np.asarray(Image.open(p).convert("RGB")) for p in paths}
    else:
        try:
            from skimage import data
        except ImportError:
            return {}
        images = {name: getattr(data, name)() for name in ("astronaut", "chelsea", "coffee", "rocket")}
        left, right, _ = data.stereo_motorcycle()  # Middlebury 2014's Motorcycle at quarter size
        images.update(motorcycle_left=left, motorcycle_right=right)
    each = {name: {**noise(img), "spectrum_slope": spectrum_slope(img)} for name, img in images.items()}
    ranges = {
        f"{key}_min_max": [min(v[key] for v in each.values()), max(v[key] for v in each.values())]
        for key in ("luma", "chroma", "spectrum_slope")
    }
    return {"images": each, **ranges}


def shadow_stats(args) -> dict:
    """Objects' shadows on their support: each scene rendered (Mitsuba, denoised, linear) with and without the
    things placed, the same lights; darkening = 1 - with / without, over the support pixels both first see."""
    from clearstereo.dataset.config import load_config
    from clearstereo.dataset.stats import placed_objects
    from clearstereo.groundtruth import compute_ground_truth
    from clearstereo.render.backends import make_backend
    from clearstereo.render.picture import penumbra_width
    from clearstereo.scenes.samplers.layouts import sample_seed, scene_rand

    w, h = (int(v) for v in args.size.split("x"))
    cfg = load_config(args.preset, sets=[f"scene.width={w}", f"scene.height={h}", *args.set])
    backend = make_backend("mitsuba", spp=args.spp, denoise=True, rr_depth=2)
    shares, darkening, keys, penumbra_px, penumbra_mm = [], [], 0, [], []
    for i in range(args.shadows):
        scene = scene_rand(sample_seed(args.seed, i), cfg.scene)
        keys += bool((scene.info.get("key_light") or {}).get("placed"))
        things = {o["name"] for o in placed_objects([{"name": o.name, "family": o.family} for o in scene.objects])}
        bare = copy.deepcopy(scene)
        bare.objects = [o for o in scene.objects if not any(o.name == t or o.name.startswith(t + "_") for t in things)]
        lum = {}
        for name, sc in (("with", scene), ("without", bare)):
            meshes = sc.world_meshes()
            lum[name] = backend.render(sc, meshes, seed=i)["left"][..., :3] @ LUMA
            gt = compute_ground_truth(sc, meshes)
            lum[name + "_support"] = np.array(
                [o.name.endswith("_top") or o.name in ("counter_top", "shelf") for o in sc.objects] + [False]
            )[gt.instance_left.astype(np.int64) - 1]
        both = lum["with_support"] & lum["without_support"] & (lum["without"] > 1e-4)
        if both.sum() < 20:
            continue
        dark = np.where(both, 1.0 - lum["with"] / np.maximum(lum["without"], 1e-12), 0.0)
        d = dark[both]
        shares.append(float((d >= 0.25).mean()))
        darkening.append(float(np.median(d[d >= 0.25])) if (d >= 0.25).any() else 0.0)
        width = penumbra_width(dark, both)
        if width is not None:
            penumbra_px.append(width)
            penumbra_mm.append(width * float(np.median(gt.depth_left[both])) / scene.rig.fx * 1000.0)
    return {
        "preset": args.preset,
        "set": args.set,
        "scenes": len(shares),
        "size": args.size,
        "spp": args.spp,
        "scenes_with_a_key_light": keys,
        "support_share_in_shadow_median": float(np.median(shares)),
        "support_share_in_shadow_p25_p75": [float(np.percentile(shares, 25)), float(np.percentile(shares, 75))],
        "shadow_darkening_median": float(np.median(darkening)),
        "penumbra_px_median": _median(penumbra_px),
        "penumbra_px_p25_p75": [float(np.percentile(penumbra_px, 25)), float(np.percentile(penumbra_px, 75))] if penumbra_px else None,
        "penumbra_mm_median": _median(penumbra_mm),
        "definitions": "in shadow: a support pixel at least 25 % darker (linear luminance) with the objects than without; "
        "penumbra: render.picture.penumbra_width of the darkening (the soft edge's width across it, pixels), and in "
        "millimetres at the support's median depth (Z / fx a pixel, the support's slant aside)",
    }


def _looks(img: np.ndarray, lum: np.ndarray) -> tuple[float, float, float]:
    """RMS contrast of luminance / 255, mean |gradient| of luminance per pixel (8-bit units), and colourfulness
    (Hasler and Suesstrunk 2003, on 8-bit sRGB)."""
    gy, gx = np.gradient(lum)
    rg, yb = img[..., 0] - img[..., 1], 0.5 * (img[..., 0] + img[..., 1]) - img[..., 2]
    colourful = np.hypot(rg.std(), yb.std()) + 0.3 * np.hypot(rg.mean(), yb.mean())
    return float(lum.std() / 255.0), float(np.hypot(gx, gy).mean()), float(colourful)


# The room's structure, not things on it
STRUCTURE = ("floor", "wall", "furniture", "window", "glass_door", "frame", "light", "mirror", "background")


def _objects_in_view(folder, sample_format) -> tuple[float, int, int]:
    """The share of pixels whose first surface is a transparent object (not a window, door or screen), how many
    such objects (a container and its liquid count once) are in view, and how many objects of any kind (the
    room's structure aside) are."""
    from clearstereo.groundtruth.intersect import compound_of
    from clearstereo.scenes.description.scene import load_scene

    scene = load_scene(folder / "scene.json")
    transparent = [scene.materials[o.material].transparent and o.family not in ("window", "glass_door") for o in scene.objects]
    inst = sample_format.read(folder, "instance_left").astype(np.int64) - 1
    mask = np.array([*transparent, False])[inst]
    names = {o.name for o in scene.objects}
    seen = {compound_of(scene.objects[i].name, names) for i in np.unique(inst[mask])}
    things = {compound_of(scene.objects[i].name, names) for i in np.unique(inst[inst >= 0]) if scene.objects[i].family not in STRUCTURE}
    return float(mask.mean()), len(seen), len(things)


if __name__ == "__main__":
    main()
