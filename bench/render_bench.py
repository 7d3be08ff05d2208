"""Data-engine speed, Mitsuba and Blender side by side on the same scenes of a preset (tabletop, room, ...).

Per resolution: ground-truth time for both views (first hit + behind + masks) on its own, wall and CPU, each
scene's just before that scene's renders (so the two share the hour); per backend configuration the
time per pair (pairs per minute), the share of a sample's time spent outside the renderer (scene build, GT,
file writing) and, for Blender, the gain from building the scene once for both views.
Per configuration also where a pair's time goes, stage by stage (seconds, mean over the scenes): meshes, ground
truth, the scene's translation (textures), Mitsuba's light probe, tracing, the denoiser's guides, denoising,
writing the files. Configurations: the grid of --variants x --spp x --rr-depth (x --denoise), or named option
sets, `--config NAME:key=value,...` (repeatable, as bench/quality_bench.py), e.g. today's room default against
a candidate in one run; `ground_truth=before` in one computes the ground truth before the renderer instead of
beside it (as it used to run; `sequential=true` says the same), `ground_truth=skip` leaves it out: the same
configuration with and without it says what the ground truth adds to a pair.
Prints one JSON object. Usage: python bench/render_bench.py [--preset room] [--scenes 2] [--sizes 480x270 960x540] [--denoise]
       [--config main:sequential=true,spp=16,denoise=true,rr_depth=2,media=volpath,light_sampling=uniform,guide_spp=16 ...]
       [--set lights.lamp_radius=null ...] (the preset's scene config changed, as render --set scene.KEY does)
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import record

from clearstereo.dataset.sample import render_sample
from clearstereo.groundtruth.compute import compute_ground_truth
from clearstereo.materials.textures import clear_image_cache
from clearstereo.scenes.description.config import SceneConfig
from clearstereo.scenes.description.presets import preset
from clearstereo.scenes.samplers.layouts import sample_seed, scene_rand
from clearstereo.schema import SchemaError, apply_overrides, from_dict

STAGES = (
    "meshes_s",
    "ground_truth_s",
    "ground_truth_wait_s",
    "scene_build_s",
    "light_probe_s",
    "trace_s",
    "guides_s",
    "denoise_s",
    "write_s",
)


def configs(args):
    if args.config:
        from quality_bench import parse_config  # one syntax for both benches (its neighbour in bench/)

        for text in args.config:
            name, backend, options = parse_config(text)
            yield name, backend, options, (1 if str(options.get("variant", "")).startswith("scalar") else None)
        return
    for variant in args.variants:
        for spp in args.spp:
            for rr in args.rr_depth:
                for denoise in (False, True) if args.denoise else (False,):
                    name = f"mitsuba-{variant}@{spp}spp" + ("" if rr == 5 else f"-rr{rr}") + ("+denoise" if denoise else "")
                    options = {"spp": spp, "variant": variant, "rr_depth": rr, "denoise": denoise}
                    yield name, "mitsuba", options, (1 if variant.startswith("scalar") else None)
    if "blender" in args.backends:
        for spp in args.spp:
            for denoise in (False, True):
                yield f"blender@{spp}spp{'+denoise' if denoise else ''}", "blender", {"spp": spp, "denoise": denoise}, None


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--preset", default="tabletop", help="scene preset (tabletop, room, flying, tiny)")
    ap.add_argument("--scenes", type=int, default=2)
    ap.add_argument("--sizes", nargs="+", default=["480x270", "960x540"])
    ap.add_argument("--spp", nargs="+", type=int, default=[16, 64])
    ap.add_argument("--variants", nargs="+", default=["llvm_ad_rgb", "scalar_rgb"])
    ap.add_argument("--backends", nargs="+", default=["mitsuba", "blender"])
    ap.add_argument("--rr-depth", nargs="+", type=int, default=[5], help="Mitsuba Russian-roulette depths to compare")
    ap.add_argument("--denoise", action="store_true", help="Mitsuba also with --denoise (OIDN)")
    ap.add_argument("--config", action="append", default=[], help="NAME:key=value,... backend options (repeatable)")
    ap.add_argument("--set", action="append", default=[], help="KEY=VALUE on the preset's scene config (e.g. lights.lamp_radius=null)")
    args = ap.parse_args()
    from clearstereo.render.backends import make_backend

    report = {"preset": args.preset, "set": args.set, "cpu_count": os.cpu_count(), "results": []}
    try:  # every size's scene config before anything renders: a bad --set is one line
        cfgs = {}
        for size in args.sizes:
            w, h = map(int, size.split("x"))
            cfgs[size] = from_dict(SceneConfig, apply_overrides({**preset(args.preset), "width": w, "height": h}, args.set))
    except SchemaError as e:
        print(f"render_bench: {e}", file=sys.stderr)
        sys.exit(2)
    for size, cfg in cfgs.items():
        scenes = [scene_rand(sample_seed(0, i), cfg) for i in range(args.scenes)]
        meshes = [s.world_meshes() for s in scenes]
        compute_ground_truth(scenes[0], meshes[0])  # warm-up (and the kernels' compilation on a fresh install)
        gt, gt_cpu = [], []  # the ground truth on its own, scene by scene just before the scene's renders
        row = {"size": size, "triangles_mean": float(np.mean([sum(len(x.faces) for x in m) for m in meshes])), "render": {}}
        runs = []
        for name, backend, options, limit in configs(args):
            if backend not in args.backends and not args.config:
                continue
            options = dict(options)
            ground_truth = "before" if options.pop("sequential", False) else options.pop("ground_truth", "beside")
            be = make_backend(backend, **options)
            make_backend(backend, **{**options, "spp": 1}).render(scenes[0], meshes[0], seed=0)  # compiles kernels / loads Cycles
            runs.append((name, backend, options, limit, be, ground_truth))
        # Scenes outer, configurations inner: a drift of the machine's speed over the run (shared hosts drift by
        # tens of %) falls on every configuration alike. Each sample starts with no texture cached, as a
        # worker's next scene does.
        timed = {run[0]: ([], [], []) for run in runs}
        with tempfile.TemporaryDirectory() as tmp:
            for k, (s, m) in enumerate(zip(scenes, meshes)):
                t, c = time.perf_counter(), time.process_time()
                compute_ground_truth(s, m)
                gt.append(time.perf_counter() - t)
                gt_cpu.append(time.process_time() - c)  # all its threads (Embree's among them)
                for name, _, _, limit, be, ground_truth in runs:
                    if limit is not None and k >= limit:
                        continue
                    clear_image_cache()
                    t0 = time.perf_counter()
                    tm = render_sample(Path(tmp) / name / f"{k:06d}", s, be, k, {"bench": True}, ground_truth=ground_truth)
                    total = time.perf_counter() - t0
                    totals, outside, stages = timed[name]
                    totals.append(total)
                    outside.append(total - tm["render_views_s"])  # scene build, GT and writing
                    stages.append([tm.get(k) or 0.0 for k in STAGES])
        row["gt_both_views_s"], row["gt_both_views_cpu_s"] = float(np.mean(gt)), float(np.mean(gt_cpu))
        row["gt_both_views_s_each"] = [round(x, 3) for x in gt]
        for name, backend, options, _, be, _ in runs:
            totals, outside, stages = timed[name]
            entry = {
                "pair_s": float(np.mean(totals)),
                "pair_s_each": [round(x, 3) for x in totals],  # per scene: pair two configurations scene by scene
                "pairs_per_min": 60.0 / float(np.mean(totals)),
                "pairs_per_hour": 3600.0 / float(np.mean(totals)),
                "outside_render_share": float(np.sum(outside) / np.sum(totals)),
                "gt_share_of_total": float(np.mean(gt)) / float(np.mean(totals)),
                "gt_cpu_share_of_total": float(np.mean(gt_cpu)) / float(np.mean(totals)),
                # the ground truth's own time, and what it adds to a pair's (it runs beside the renderer)
                "gt_share_in_pair": float(np.mean([x[1] for x in stages])) / float(np.mean(totals)),
                "gt_added_share": float(np.mean([x[2] for x in stages])) / float(np.mean(totals)),
                "stages_s": {k: round(float(v), 3) for k, v in zip(STAGES, np.mean(stages, axis=0))},
            }
            if backend == "blender" and options["spp"] == min(args.spp) and not options["denoise"]:
                s, m = scenes[0], meshes[0]
                t = time.perf_counter()
                be.render(s, m, seed=1)  # one build, two views
                once = time.perf_counter() - t
                t = time.perf_counter()
                for view in ("left", "right"):  # rebuilding for each view
                    cams = be.build(s, m)
                    with tempfile.TemporaryDirectory() as tmp:
                        be._render_view(cams[view], Path(tmp) / "v.exr")
                entry["build_once_gain"] = (time.perf_counter() - t) / once
            row["render"][name] = entry
            print(json.dumps({size: {name: entry}}), file=sys.stderr, flush=True)
        report["results"].append(row)
    print(record.dumps(report))


if __name__ == "__main__":
    main()
