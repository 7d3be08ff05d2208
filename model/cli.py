"""`clearstereo predict`: disparity of stereo pairs from a checkpoint, written as positive PFM (+ optional PNG)."""

from __future__ import annotations

import glob
import logging
from pathlib import Path

import numpy as np

from clearstereo.errors import UserError
from clearstereo.model.runtime import add_run_options, load_for_inference, require_torch

log = logging.getLogger("clearstereo")
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".ppm", ".bmp", ".tif", ".tiff")


def expand_images(spec: str, what: str) -> list[Path]:
    """A file, a folder of images or a glob pattern -> sorted image paths."""
    p = Path(spec)
    if p.is_dir():
        paths = sorted(q for q in p.iterdir() if q.suffix.lower() in IMAGE_SUFFIXES)
    elif p.is_file():
        paths = [p]
    else:
        paths = sorted(Path(q) for q in glob.glob(spec, recursive=True))  # '**' descends into subfolders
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
