"""`clearstereo predict`: one stereo pair through a checkpoint, disparity written as positive PFM."""
from __future__ import annotations

from pathlib import Path

import numpy as np


def read_rgb(path: str, what: str) -> np.ndarray:
    from cli.errors import UserError
    from training.datasets import SampleError, read_image

    if not Path(path).is_file():
        raise UserError(f"{what} {path!r}: no such file")
    try:
        return read_image(Path(path)).astype(np.float64)
    except SampleError as e:
        raise UserError(f"{what}: {e}") from None


def pick_device(name: str):
    import torch

    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(name)


def disparity_png(disp: np.ndarray) -> np.ndarray:
    from render.preview import colourise

    valid = disp[np.isfinite(disp)]
    lo, hi = (float(np.percentile(valid, 1)), float(np.percentile(valid, 99))) if valid.size else (0.0, 1.0)
    return colourise(np.where(np.isfinite(disp), disp, 0), lo, max(hi, lo + 1e-3))


def cmd_predict(args) -> int:
    import torch

    from cli.errors import UserError
    from model.checkpoint import CheckpointError, load_depth_anything, load_model
    from model.inference import fold_batchnorm, predict_disparity
    from render.io import write_pfm, write_png

    left, right = read_rgb(args.left, "--left"), read_rgb(args.right, "--right")
    if left.shape != right.shape:
        raise UserError(f"--left {left.shape[1]}x{left.shape[0]} and --right {right.shape[1]}x{right.shape[0]}: images must have the same size")
    if args.threads:
        torch.set_num_threads(args.threads)
    try:
        model = load_model(args.checkpoint, corr_implementation=args.corr) if args.corr else load_model(args.checkpoint)
        if args.mono_weights:
            load_depth_anything(model, args.mono_weights)
    except CheckpointError as e:
        raise UserError(str(e)) from None
    device = pick_device(args.device)
    model = fold_batchnorm(model.to(device).eval())
    disp = predict_disparity(model, left, right, args.iters, device)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_pfm(out, disp)  # never clamped: negative values stay visible as the model's answer
    if args.png:
        write_png(args.png, disparity_png(disp))
    print(f"{out}: disparity {disp.shape[1]}x{disp.shape[0]}, range {disp.min():.2f}..{disp.max():.2f} px")
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("predict", help="disparity of one stereo pair from a checkpoint")
    p.add_argument("--checkpoint", required=True, help="official .pth (with or without 'module.') or a clearstereo checkpoint")
    p.add_argument("--mono-weights", help="DepthAnything V2 weights (depth_anything_v2_vitl.pth) for the mono encoder")
    p.add_argument("--left", required=True)
    p.add_argument("--right", required=True)
    p.add_argument("--iters", type=int, default=32)
    p.add_argument("--out", required=True, help="disparity PFM (positive: x_left - x_right)")
    p.add_argument("--png", help="also a colour-mapped PNG")
    p.add_argument("--device", default="auto", help="auto | cpu | cuda | cuda:N")
    p.add_argument("--corr", choices=["reg", "alt"], help="correlation implementation (alt saves memory)")
    p.add_argument("--threads", type=int, help="CPU threads")
    p.set_defaults(fn=cmd_predict)
