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


def _view(folder: Path, what: str) -> Path | None:
    """A clearstereo sample folder (scene.json beside left.png and right.png) stands for its view: --left's
    left.png, --right's right.png."""
    if not (folder / "scene.json").is_file():
        return None
    view = folder / ("right.png" if what == "--right" else "left.png")
    if not view.is_file():
        raise UserError(f"{what} {folder}: a clearstereo sample folder without {view.name}")
    return view


def expand_images(spec: str, what: str) -> list[Path]:
    """A file, a folder of images, a clearstereo sample folder (its left.png or right.png), a folder of sample
    folders (a dataset's scenes/) or a glob pattern -> sorted image paths. A sample's label maps
    (class_left.png, occ_left.png, ...) are not views: given as images they are refused."""
    from clearstereo.sample_format import FILES

    p = Path(spec)
    if p.is_dir():
        view = _view(p, what)
        if view is None and (p / "scenes").is_dir() and (p / "manifest.json").is_file():
            p = p / "scenes"  # a dataset's root: its samples
        paths = [view] if view else sorted(q for q in p.iterdir() if q.suffix.lower() in IMAGE_SUFFIXES)
        if view is None and not paths:
            paths = [v for q in sorted(p.iterdir()) if q.is_dir() for v in [_view(q, what)] if v]
    elif p.is_file():
        paths = [p]
    else:
        paths = sorted(Path(q) for q in glob.glob(spec, recursive=True))  # '**' descends into subfolders
    if not paths:
        raise UserError(f"{what} {spec!r}: no such file, folder or matching images")
    labels = {f.name for f in FILES if f.ground_truth and f.format == "png"}
    for q in paths:
        if q.name in labels and (q.parent / "scene.json").is_file():
            raise UserError(
                f"{what}: {q} is a label map of a clearstereo sample, not a view; give the sample folder "
                f"({q.parent}) for its {'right' if what == '--right' else 'left'}.png"
            )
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


def _parse_range(text: str | None) -> tuple[float, float] | None:
    if text is None:
        return None
    try:
        lo, hi = (float(v) for v in text.split(","))
    except ValueError:
        raise UserError(f"--range {text!r}: expected LO,HI in pixels of disparity, e.g. 0,64") from None
    if not hi > lo:
        raise UserError(f"--range {text!r}: expected LO < HI")
    return lo, hi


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
    if args.png and Path(args.png).suffix.lower() != ".png":
        raise UserError(f"--png {args.png}: the colour map is written as PNG: give a name ending in .png")
    if args.png and not many:
        check_writable_file(args.png, "--png")
    for left_path, right_path in zip(lefts, rights):  # headers only: every pair is checked before the model loads
        sizes = [_image_size(q, flag) for q, flag in ((left_path, "--left"), (right_path, "--right"))]
        if sizes[0] != sizes[1]:
            raise UserError(
                f"{left_path} is {sizes[0][0]}x{sizes[0][1]} but {right_path} is {sizes[1][0]}x{sizes[1][1]}: a pair must have one size"
            )
    value_range = _parse_range(args.range)
    targets = [out] if not many and out.suffix else [out / name for name in output_names(lefts)]
    for left_path, right_path in zip(lefts, rights):
        if left_path.resolve() == right_path.resolve():
            raise UserError(
                f"--left and --right both give {left_path}: a pair is two views (for a clearstereo sample folder, give the folder to both)"
            )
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
            write_png(Path(args.png) if args.png and not many else target.with_suffix(".png"), disparity_png(disp, value_range))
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
    p.add_argument(
        "--range",
        metavar="LO,HI",
        help="the PNGs' colour range in px of disparity, the same for every pair (default: each map's 1st-99th percentile; the bar below states it)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_run_options(p)
    p.set_defaults(fn=cmd_predict)
