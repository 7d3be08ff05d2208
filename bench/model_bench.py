"""Stereo model inference speed, peak memory and GFLOP: fused vs RAFT-Stereo baseline, reg vs alt correlation.

Each configuration runs in its own process so its peak RSS is its own. Prints one JSON object.
Usage: python bench/model_bench.py [--sizes 384x1248 544x960] [--iters 32] [--threads 2] [--device cpu]
       [--compiles 0 1] [--stages 1]   (torch.compile A/B; seconds per stage: encoders, ViT, correlation, updates, fusion)
Random weights: speed and memory do not depend on the values.
"""

from __future__ import annotations

import argparse
import json

import record
from isolated import add_model_args, model_config, sweep


def run_one(args) -> dict:
    import resource
    import time

    import torch

    from clearstereo.model.stereo import StereoModel

    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    dev = torch.device(args.device)
    h, w = map(int, args.size.split("x"))
    cfg, run, fmt = model_config(args, corr_implementation=args.corr, compile=bool(args.compile))
    model = StereoModel(cfg, run).to(dev).eval()
    if args.fold_bn:
        from clearstereo.model.inference import fold_batchnorm

        fold_batchnorm(model)
    model = model.to(memory_format=fmt)
    left = (torch.rand(1, 3, h, w, device=dev) * 255).contiguous(memory_format=fmt)
    right = torch.roll(left, -8, dims=3)
    if dev.type == "cuda":
        torch.cuda.reset_peak_memory_stats()
    times = []
    with torch.inference_mode():
        for k in range(args.repeats + args.warmup):
            if dev.type == "cuda":
                torch.cuda.synchronize()
            t = time.perf_counter()
            model(left, right, iters=args.iters, test_mode=True)
            if dev.type == "cuda":
                torch.cuda.synchronize()
            if k >= args.warmup:
                times.append(time.perf_counter() - t)
    out = {
        "model": args.model,
        "corr": args.corr,
        "fold_bn": bool(args.fold_bn),
        "compile": bool(args.compile),
        "size": args.size,
        "iters": args.iters,
        "amp": args.amp,
        "layout": args.layout,
        "seconds": min(times),
        "seconds_all": times,
        "peak_rss_gb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20,
    }
    if dev.type == "cuda":
        out["peak_gpu_gb"] = torch.cuda.max_memory_allocated() / 2**30
    if args.stages:
        out["stages_s"] = stage_times(model, left, right, args.iters)
    if args.flops:
        out["gflops"] = _gflops(model, left, right, args.iters)
        out["gflops_per_s"] = out["gflops"] / out["seconds"]
    return out


# The stages of one forward pass, by the modules (or correlation calls) that run them.
STAGE_MODULES = {
    "depth_anything": "cnet.depth_anything",  # the DepthAnything V2 ViT and its DPT head (fused model)
    "context_encoder": "cnet",  # the context network, without DepthAnything
    "feature_encoder": "fnet",  # both images
    "update_iterations": "update_block",  # the GRU updates, every iteration
    "ilf_guidance": ("lbp_encoder", "modulater"),  # local ordering maps and the Beta guidance, every iteration
}
GF_METHODS = ("register", "fuse")  # global fusion: methods of model.refinement, not its forward


def stage_times(model, left, right, iters: int) -> dict:
    """Seconds per stage of one more forward pass, timed at module boundaries (forward pre/post hooks) and
    around the correlation volume and its lookups; `other` is what lies between them (normalisation, the
    upsampling of the prediction, Python)."""
    import time

    import torch

    import clearstereo.model.stereo as stereo

    spent = {k: 0.0 for k in (*STAGE_MODULES, "global_fusion", "correlation_volume", "correlation_lookup")}
    hooks, started = [], {}
    for stage, names in STAGE_MODULES.items():
        for name in (names,) if isinstance(names, str) else names:
            module = model.get_submodule(name) if _has(model, name) else None
            if module is None:
                continue
            hooks.append(module.register_forward_pre_hook(lambda m, a, k=(stage, name): started.__setitem__(k, time.perf_counter())))
            hooks.append(module.register_forward_hook(lambda m, a, o, k=(stage, name): _add(spent, started, k)))

    make_corr = stereo.make_corr

    def timed_corr(*a, **kw):
        t = time.perf_counter()
        corr = make_corr(*a, **kw)
        spent["correlation_volume"] += time.perf_counter() - t

        def lookup(coords):
            t = time.perf_counter()
            r = corr(coords)
            spent["correlation_lookup"] += time.perf_counter() - t
            return r

        return lookup

    stereo.make_corr = timed_corr
    refinement = getattr(model, "refinement", None)
    for name in GF_METHODS if refinement is not None else ():
        setattr(refinement, name, _timed(getattr(refinement, name), spent, "global_fusion"))
    try:
        with torch.inference_mode():
            t = time.perf_counter()
            model(left, right, iters=iters, test_mode=True)
            total = time.perf_counter() - t
    finally:
        stereo.make_corr = make_corr
        for name in GF_METHODS if refinement is not None else ():
            delattr(refinement, name)  # the class's methods again
        for h in hooks:
            h.remove()
    if spent["depth_anything"]:
        spent["context_encoder"] -= spent["depth_anything"]  # nested in cnet
    out = {k: round(v, 3) for k, v in spent.items()}
    out["other"] = round(total - sum(spent.values()), 3)
    out["total"] = round(total, 3)
    return out


def _timed(fn, spent: dict, key: str):
    import time

    def run(*a, **kw):
        t = time.perf_counter()
        r = fn(*a, **kw)
        spent[key] += time.perf_counter() - t
        return r

    return run


def _has(model, name: str) -> bool:
    try:
        model.get_submodule(name)
        return True
    except AttributeError:
        return False


def _add(spent: dict, started: dict, key) -> None:
    import time

    spent[key[0]] += time.perf_counter() - started.pop(key)


def _gflops(model, left, right, iters: int) -> float:
    """Convolution/matmul GFLOP of one pair at `iters` iterations: counted at 1 and 2 iterations, extrapolated
    (the iterations are identical). Two models' ratio of these is the least time ratio a compute-bound device
    can show at equal outputs."""
    import torch
    from torch.utils.flop_counter import FlopCounterMode

    counts = []
    for n in (1, 2):
        counter = FlopCounterMode(display=False)
        with torch.inference_mode(), counter:
            model(left, right, iters=n, test_mode=True)
        counts.append(counter.get_total_flops())
    per_iter = counts[1] - counts[0]
    return (counts[0] + (iters - 1) * per_iter) / 1e9


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", nargs="+", default=["384x1248", "544x960"])
    ap.add_argument("--corrs", nargs="+", default=["reg", "alt"])
    add_model_args(ap, amps=["none"])
    ap.add_argument("--iters", type=int, default=32)
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--warmup", type=int, default=1)
    ap.add_argument("--fold-bn", type=int, default=1, help="fold batch norms into convolutions (what predict/evaluate do)")
    ap.add_argument("--flops", type=int, default=1, help="also count GFLOP per pair (two short extra runs)")
    ap.add_argument("--stages", type=int, default=1, help="also time each stage (one more forward pass)")
    ap.add_argument(
        "--compiles", nargs="+", type=int, default=[0], help="0/1: torch.compile of the update block and GF (RunOptions.compile)"
    )
    ap.add_argument("--compile", type=int, default=0, help=argparse.SUPPRESS)
    ap.add_argument("--corr", default="reg", help=argparse.SUPPRESS)
    ap.add_argument("--size", default="384x1248", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        print(json.dumps(run_one(args)))
        return
    axes = {
        "size": args.sizes,
        "model": args.models,
        "corr": args.corrs,
        "amp": args.amps,
        "layout": args.layouts,
        "compile": args.compiles,
    }
    rows = sweep(
        __file__,
        axes,
        [
            "--iters",
            str(args.iters),
            "--threads",
            str(args.threads),
            "--device",
            args.device,
            "--repeats",
            str(args.repeats),
            "--warmup",
            str(args.warmup),
            "--fold-bn",
            str(args.fold_bn),
            "--flops",
            str(args.flops),
            "--stages",
            str(args.stages),
        ],
    )
    summary = {}
    for size in args.sizes:
        base = {
            (r["model"], r["corr"]): r
            for r in rows
            if r.get("size") == size and "seconds" in r and r["amp"] == "none" and r["layout"] == args.layouts[0] and not r.get("compile")
        }
        fused = [m for m in args.models if m != "raftstereo"]
        if fused and ("raftstereo", "reg") in base and (fused[0], "reg") in base:
            a, b = base[(fused[0], "reg")], base[("raftstereo", "reg")]
            summary[size] = {"fused_over_baseline_reg": a["seconds"] / b["seconds"]}
            if "gflops" in a:
                summary[size]["fused_over_baseline_gflops"] = a["gflops"] / b["gflops"]
    print(record.dumps({"device": args.device, "threads": args.threads, "rows": rows, "summary": summary}))


if __name__ == "__main__":
    main()
