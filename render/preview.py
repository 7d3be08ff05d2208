"""Contact sheets: one row per sample (left, right, disparity, behind disparity, class mask, occlusion)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from clearstereo import sample_format
from clearstereo.colour import CLASS_COLOURS, colourise
from clearstereo.render.check import load_sample

TILES = ("left", "right", "disparity", "behind", "class", "occlusion")


def sample_row(folder: Path) -> np.ndarray:
    s = load_sample(folder)
    valid = s["disp_left"][s["disp_left"] > 0]
    lo, hi = (float(valid.min()), float(valid.max())) if valid.size else (0.0, 1.0)
    cls = np.zeros(s["class_left"].shape + (3,), np.uint8)
    known = s["class_left"] < 4
    cls[known] = CLASS_COLOURS[s["class_left"][known]]
    occ = np.repeat(s["occ_left"][..., None], 3, axis=2)
    return np.concatenate(
        [s["left"], s["right"], colourise(s["disp_left"], lo, hi), colourise(s["disp_left_behind"], lo, hi), cls, occ], axis=1
    )


def contact_sheet(root: Path, out: Path, max_samples: int = 16) -> Path:
    from PIL import Image, ImageDraw

    folders = sample_format.sample_folders(root)[:max_samples]
    if not folders:
        raise ValueError(f"{root}: no samples under scenes/")
    rows = [sample_row(f) for f in folders]
    zoom = max(1, -(-160 * len(TILES) // rows[0].shape[1]))  # tiny samples are enlarged (nearest) to be seen
    rows = [np.repeat(np.repeat(r, zoom, axis=0), zoom, axis=1) for r in rows]
    w = max(r.shape[1] for r in rows)
    tile_w = rows[0].shape[1] // len(TILES)
    label_h = 14
    canvas = Image.new("RGB", (w, label_h + sum(r.shape[0] + label_h for r in rows)), (255, 255, 255))
    draw = ImageDraw.Draw(canvas)
    for k, name in enumerate(TILES):
        draw.text((k * tile_w + 3, 1), name, fill=(0, 0, 0))
    y = label_h
    for folder, row in zip(folders, rows):
        draw.text((3, y + 1), f"sample {folder.name}", fill=(0, 0, 0))
        canvas.paste(Image.fromarray(row), (0, y + label_h))
        y += row.shape[0] + label_h
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    canvas.save(out)
    return out
