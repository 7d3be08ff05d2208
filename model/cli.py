"""`clearstereo predict`: disparity of stereo pairs from a checkpoint, written as positive PFM (+ optional PNG)."""

from __future__ import annotations

import glob
import logging
from pathlib import Path

import numpy as np

from clearstereo.errors import UserError

log = logging.getLogger("clearstereo")
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".ppm", ".bmp", ".tif", ".tiff")


def require_torch() -> None:
    """The commands that run a network say how to get PyTorch instead of failing on the import."""
    try:
        import torch  # noqa: F401
    except ImportError as e:
        raise UserError(
            f"PyTorch is not installed ({e}): pip install torch (the CPU build or a CUDA build, see the README), "
            "then pip install -e '.[train]'"
        ) from None


def expand_images(spec: str, what: str) -> list[Path]:
    """A file, a folder of images or a glob pattern -> sorted image paths."""
    p = Path(spec)
    if p.is_dir():
        paths = sorted(q for q in p.iterdir() if q.suffix.lower() in IMAGE_SUFFIXES)
    elif p.is_file():
        paths = [p]
    else:
        paths = sorted(Path(q) for q in glob.glob(spec))
    if not paths:
        raise UserError(f"{what} {spec!r}: no such file, folder or matching images")
    return paths


def read_pair_image(path: Path, what: str) -> np.ndarray:
    from clearstereo.fileio import read_rgb

    try:
        return read_rgb(path).astype(np.float64)
    except ValueError as e:
        raise UserError(f"{what}: {e}") from None


def _image_size(path: Path, what: str) -> tuple[int, int]:
    from PIL import Image

    try:
        with Image.open(path) as img:
            return img.size
    except (OSError, SyntaxError) as e:
        raise UserError(f"{what}: {path}: cannot read image ({e})") from None


def pick_device(name: str):
    import torch

    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if name.startswith("cuda") and not torch.cuda.is_available():
        raise UserError(f"--device {name}: no CUDA device is available here (use cpu or auto)")
    try:
        return torch.device(name)
    except RuntimeError:
        raise UserError(f"--device {name!r}: expected auto, cpu, cuda or cuda:N") from None


def load_for_inference(args):
    """The checkpoint's model with this command's run options, in eval mode on the chosen device; its iterations."""
    import torch

    from clearstereo.model.checkpoint import load_depth_anything, load_model
    from clearstereo.model.config import RunOptions
    from clearstereo.model.inference import fold_batchnorm

    if args.iters is not None and args.iters < 1:
        raise UserError(f"--iters: expected >= 1, got {args.iters}")
    if args.threads is not None:
        if args.threads < 1:
            raise UserError(f"--threads: expected >= 1, got {args.threads}")
        torch.set_num_threads(args.threads)
    device = pick_device(args.device)
    run = RunOptions(
        corr_implementation=args.corr,
        mixed_precision=args.amp != "none",
        amp_dtype="float16" if args.amp == "fp16" else "bfloat16",
        channels_last_encoders=args.channels_last,
    )
    model = load_model(args.checkpoint, run=run)
    if getattr(args, "mono_weights", None):
        load_depth_anything(model, args.mono_weights)
    iters = args.iters or model.iterations.valid
    model.configure(iters=iters)
    log.info(
        "%s: %d iterations (%s), correlation %s, %s",
        args.checkpoint,
        iters,
        "--iters" if args.iters else "the checkpoint's validation iterations",
        args.corr,
        "fp32" if args.amp == "none" else f"{args.amp} autocast",
    )
    model = model.to(device).eval()
    return (fold_batchnorm(model) if args.fold_bn else model), iters, device


def output_names(lefts: list[Path]) -> list[Path]:
    """One PFM name per left image, unique: its path below the images' common folder ('Adirondack/im0.pfm' for
    'trainingH/Adirondack/im0.png'), so pairs from many folders never overwrite each other. Two left images that
    would still share a name (a.png and a.jpg) are refused before anything runs."""
    import os

    root = Path(os.path.commonpath([str(p.resolve().parent) for p in lefts]))
    names = [p.resolve().relative_to(root).with_suffix(".pfm") for p in lefts]
    seen: dict[Path, Path] = {}
    for name, left in zip(names, lefts):
        if name in seen:
            raise UserError(f"--left: {seen[name]} and {left} would both be written as {name}: rename one or predict them apart")
        seen[name] = left
    return names


def cmd_predict(args) -> int:
    require_torch()
    from tqdm import tqdm

    from clearstereo.colour import disparity_png
    from clearstereo.fileio import check_writable_dir, check_writable_file, write_pfm, write_png
    from clearstereo.model.inference import predict_disparity

    lefts, rights = expand_images(args.left, "--left"), expand_images(args.right, "--right")
    if len(lefts) != len(rights):
        raise UserError(f"--left gives {len(lefts)} images and --right {len(rights)}: expected one right image per left image")
    out = Path(args.out)
    many = len(lefts) > 1
    if many and out.suffix:
        raise UserError(f"--out {out}: {len(lefts)} pairs need an output folder, not a {out.suffix} file")
    if not many and out.suffix and out.suffix.lower() != ".pfm":
        raise UserError(f"--out {out}: the disparity of one pair is a .pfm file (or give a folder); --png FILE adds a colour map")
    if not many and out.suffix:
        check_writable_file(out, "--out")
    else:
        check_writable_dir(out, "--out")
    if args.png and not many:
        check_writable_file(args.png, "--png")
    for left_path, right_path in zip(lefts, rights):  # headers only: every pair is checked before the model loads
        sizes = [_image_size(q, flag) for q, flag in ((left_path, "--left"), (right_path, "--right"))]
        if sizes[0] != sizes[1]:
            raise UserError(
                f"{left_path} is {sizes[0][0]}x{sizes[0][1]} but {right_path} is {sizes[1][0]}x{sizes[1][1]}: a pair must have one size"
            )
    targets = [out] if not many and out.suffix else [out / name for name in output_names(lefts)]
    model, iters, device = load_for_inference(args)
    for t in {t.parent for t in targets}:
        try:
            t.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise UserError(f"--out {t}: cannot create the folder ({e.strerror})") from None
    for left_path, right_path, target in tqdm(
        list(zip(lefts, rights, targets)), desc="predict", unit="pair", disable=not many or args.quiet
    ):
        left, right = read_pair_image(left_path, "--left"), read_pair_image(right_path, "--right")
        disp = predict_disparity(model, left, right, iters, device)
        write_pfm(target, disp)  # never clamped: negative values stay visible as the model's answer
        if args.png or many:
            write_png(Path(args.png) if args.png and not many else target.with_suffix(".png"), disparity_png(disp))
        if not many:
            print(f"{target}: disparity {disp.shape[1]}x{disp.shape[0]}, range {disp.min():.2f}..{disp.max():.2f} px")
    if many:
        print(f"{len(targets)} disparities (PFM + PNG) in {out}")
    return 0


def add_run_options(p) -> None:
    """Flags shared by predict and evaluate: how the network runs (never read from the checkpoint)."""
    p.add_argument("--iters", type=int, help="GRU iterations (default: the checkpoint's validation iterations, 32 for official ones)")
    p.add_argument("--corr", choices=["reg", "alt"], default="reg", help="correlation implementation (alt: same values, bounded memory)")
    p.add_argument("--amp", choices=["none", "bf16", "fp16"], default="none", help="autocast the networks (faster, not equal to fp32)")
    p.add_argument(
        "--channels-last", action="store_true", help="run the encoders in NHWC (faster on CPU, off the official output by ~0.01 px)"
    )
    p.add_argument("--fold-bn", action="store_true", help="fold batch norms into convolutions (same outputs; measure before use)")
    p.add_argument("--device", default="auto", help="auto | cpu | cuda | cuda:N")
    p.add_argument("--threads", type=int, help="CPU threads (default: torch's)")


def add_parsers(sub, formatter) -> None:
    p = sub.add_parser("predict", formatter_class=formatter, help="disparity of stereo pairs from a checkpoint")
    p.add_argument("--checkpoint", required=True, help="official .pth (with or without 'module.') or a clearstereo checkpoint")
    p.add_argument(
        "--mono-weights",
        help="DepthAnything V2 weights (depth_anything_v2_vitl.pth) for the mono encoder (default: none, the checkpoint's)",
    )
    p.add_argument("--left", required=True, help="left image, folder of left images, or a quoted glob ('data/*/im0.png')")
    p.add_argument("--right", required=True, help="right image(s), matched to the left ones in sorted order")
    p.add_argument("--out", required=True, help="disparity PFM for one pair (positive: x_left - x_right), or a folder for many")
    p.add_argument("--png", help="one pair: also a colour-mapped PNG here (default: none; many pairs always get NAME.png beside NAME.pfm)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_run_options(p)
    p.set_defaults(fn=cmd_predict)
