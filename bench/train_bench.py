"""Training speed and memory: steps/s and peak RSS at a crop for fused vs RAFT-Stereo, fp32 / AMP /
memory layouts, and data-loader throughput (samples/s with augmentation) against the step rate.

Each configuration runs in its own process. Prints one JSON object.
Usage: python bench/train_bench.py --data clearstereo=out/big [--crop 320 736] [--iters 22] [--steps 2]
       [--checkpoints none convolutions all]  (what the GRU updates keep for backward; ratios in relative_to_none)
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
    from clearstereo.training.loss import sequence_loss
    from clearstereo.training.trainer import freeze_bn, trainable_parameters

    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    dev = torch.device(args.device)
    cfg, run, fmt = model_config(args, checkpoint_updates=args.checkpoint)
    model = StereoModel(cfg, run).to(dev)
    names = set(trainable_parameters(model, "end-to-end"))
    for n, p in model.named_parameters():
        p.requires_grad_(n in names)
    model = model.to(memory_format=fmt).train()
    freeze_bn(model)
    params = [p for n, p in model.named_parameters() if n in names]
    opt = torch.optim.AdamW(params, lr=1e-4)
    h, w = args.crop
    left = (torch.rand(args.batch, 3, h, w, device=dev) * 255).contiguous(memory_format=fmt)
    right = torch.roll(left, -8, dims=3)
    disp = torch.full((args.batch, 1, h, w), 8.0, device=dev)
    valid = torch.ones_like(disp, dtype=torch.bool)
    scaler = torch.amp.GradScaler(dev.type, enabled=args.amp == "fp16")
    times, loss_v = [], None
    for k in range(args.steps + 1):
        t = time.perf_counter()
        preds = model(left, right, iters=args.iters)
        loss, _ = sequence_loss(preds, disp, valid)
        opt.zero_grad(set_to_none=True)
        scaler.scale(loss).backward()
        scaler.unscale_(opt)
        torch.nn.utils.clip_grad_norm_(params, 1.0)
        scaler.step(opt)
        scaler.update()
        if dev.type == "cuda":
            torch.cuda.synchronize()
        if k:  # the first step allocates and builds kernels
            times.append(time.perf_counter() - t)
        loss_v = float(loss)
    out = {
        "model": args.model,
        "amp": args.amp,
        "checkpoint_updates": args.checkpoint,
        "layout": args.layout,
        "crop": list(args.crop),
        "iters": args.iters,
        "batch": args.batch,
        "seconds_per_step": sum(times) / len(times),
        "steps_per_s": len(times) / sum(times),
        "peak_rss_gb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20,
        "last_loss": loss_v,
    }
    if dev.type == "cuda":
        out["peak_gpu_gb"] = torch.cuda.max_memory_allocated() / 2**30
    return out


def _relative(rows: list[dict]) -> list[dict]:
    """Each checkpointing policy's step time and peak memory over keeping everything ("none", what the model
    did before checkpointing was a default), for the same model, precision and layout."""
    base = {(r["model"], r["amp"], r["layout"]): r for r in rows if r.get("checkpoint_updates") == "none" and "seconds_per_step" in r}
    out = []
    for r in rows:
        b = base.get((r.get("model"), r.get("amp"), r.get("layout")))
        if b is not None and r is not b and "seconds_per_step" in r:
            out.append(
                {
                    "model": r["model"],
                    "amp": r["amp"],
                    "checkpoint_updates": r["checkpoint_updates"],
                    "time": round(r["seconds_per_step"] / b["seconds_per_step"], 3),
                    "peak_rss": round(r["peak_rss_gb"] / b["peak_rss_gb"], 3),
                    "loss_equal": r["last_loss"] == b["last_loss"],
                }
            )
    return out


def loader_throughput(spec: str, crop, n: int, workers: int) -> dict:
    import time

    import torch

    from clearstereo.training.augment import AugmentConfig
    from clearstereo.training.mix import MixtureStream, PositionSampler, parse_spec

    stream = MixtureStream([parse_spec(spec)], AugmentConfig(crop=tuple(crop)), seed=0)
    loader = torch.utils.data.DataLoader(
        stream,
        batch_size=1,
        sampler=PositionSampler(0, 0, 1, 1, n),
        num_workers=workers,
        multiprocessing_context="spawn" if workers else None,
    )
    t = time.perf_counter()
    count = sum(1 for _ in loader)
    return {"loader_workers": workers, "samples": count, "samples_per_s": count / (time.perf_counter() - t)}


def main() -> None:
    ap = argparse.ArgumentParser()
    add_model_args(ap, amps=["none", "bf16"])
    ap.add_argument("--crop", nargs=2, type=int, default=[320, 736])
    ap.add_argument("--iters", type=int, default=22)
    ap.add_argument("--batch", type=int, default=1)
    ap.add_argument("--steps", type=int, default=2)
    ap.add_argument("--data", help="KIND=PATH for the data-loader throughput (images larger than the crop)")
    ap.add_argument("--loader-samples", type=int, default=20)
    ap.add_argument(
        "--checkpoints",
        nargs="+",
        default=["none", "convolutions", "all"],
        help="what GRU updates keep for the backward pass (RunOptions.checkpoint_updates; none = every activation)",
    )
    ap.add_argument("--checkpoint", default="none", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        print(json.dumps(run_one(args)))
        return
    axes = {"model": args.models, "amp": args.amps, "layout": args.layouts, "checkpoint": args.checkpoints}
    rows = sweep(
        __file__,
        axes,
        [
            "--crop",
            *map(str, args.crop),
            "--iters",
            str(args.iters),
            "--batch",
            str(args.batch),
            "--steps",
            str(args.steps),
            "--threads",
            str(args.threads),
            "--device",
            args.device,
        ],
    )
    report = {"device": args.device, "threads": args.threads, "rows": rows, "relative_to_none": _relative(rows)}
    if args.data:
        report["loader"] = [loader_throughput(args.data, args.crop, args.loader_samples, w) for w in (0, 2)]
    print(record.dumps(report))


if __name__ == "__main__":
    main()
