"""Run benchmark configurations each in a fresh process (so its peak RSS is its own) and parse their JSON lines."""

from __future__ import annotations

import argparse
import itertools
import json
import subprocess
import sys

# Memory layouts the benches compare: NCHW throughout (the default), channels-last encoders, all.
LAYOUTS = ("nchw", "encoders", "all")


def add_model_args(ap: argparse.ArgumentParser, amps: list[str]) -> None:
    """The sweep options both model benches share, and the hidden single-run options a child process gets."""
    ap.add_argument("--models", nargs="+", default=["vitl", "raftstereo"])
    ap.add_argument("--amps", nargs="+", default=amps)
    ap.add_argument(
        "--layouts",
        nargs="+",
        choices=LAYOUTS,
        default=["nchw"],
        help="memory layout: nchw everywhere (the model default), channels-last encoders, or the whole model channels-last",
    )
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--one", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--model", default="vitl", help=argparse.SUPPRESS)
    ap.add_argument("--amp", default="none", help=argparse.SUPPRESS)
    ap.add_argument("--layout", default="nchw", help=argparse.SUPPRESS)


def model_config(args, **extra):
    """The architecture and run options a child's --model/--amp/--layout name, and the memory format of the
    whole model and its inputs ("all" converts everything; otherwise only the encoder option applies)."""
    import torch

    from clearstereo.model.config import ModelConfig, RunOptions

    cfg = ModelConfig(mono_encoder=None if args.model == "raftstereo" else args.model)
    run = RunOptions(
        channels_last_encoders=args.layout != "nchw",
        mixed_precision=args.amp != "none",
        amp_dtype={"fp16": "float16"}.get(args.amp, "bfloat16"),
        **extra,
    )
    return cfg, run, torch.channels_last if args.layout == "all" else torch.contiguous_format


def sweep(script: str, axes: dict[str, list[str]], fixed: list[str]) -> list[dict]:
    """One child `script --one --KEY VALUE ... FIXED` per point of the product of `axes`; its rows."""
    rows = []
    for values in itertools.product(*axes.values()):
        point = dict(zip(axes, values))
        cmd = [sys.executable, script, "--one", *(a for k, v in point.items() for a in (f"--{k}", str(v))), *fixed]
        rows.append(run_isolated(cmd, point))
    return rows


def run_isolated(cmd: list[str], ident: dict) -> dict:
    res = subprocess.run(cmd, capture_output=True, text=True)
    row = json.loads(res.stdout.strip().splitlines()[-1]) if res.returncode == 0 else {**ident, "error": res.stderr[-500:]}
    print(json.dumps(row), file=sys.stderr, flush=True)
    return row
