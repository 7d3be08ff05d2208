"""Contact sheets: one row per sample (left, right, disparity, behind disparity, class mask, occlusion)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from clearstereo import sample_format
from clearstereo.colour import CLASS_COLOURS, colourise
from clearstereo.render.check import load_sample

TILES = ("left", "right", "disparity", "behind", "class", "occlusion")


def sample_row(folder: Path, tiles=TILES) -> tuple[np.ndarray, tuple[float, float]]:
    """The row's tiles side by side, and the disparity range its colours span."""
    s = load_sample(folder)
    valid = s["disp_left"][s["disp_left"] > 0]
    lo, hi = (float(valid.min()), float(valid.max())) if valid.size else (0.0, 1.0)
    cls = np.zeros(s["class_left"].shape + (3,), np.uint8)
    known = s["class_left"] < 4
    cls[known] = CLASS_COLOURS[s["class_left"][known]]
    images = {
        "left": lambda: s["left"],
        "right": lambda: s["right"],
        "disparity": lambda: colourise(s["disp_left"], lo, hi),
        "behind": lambda: colourise(s["disp_left_behind"], lo, hi),
        "class": lambda: cls,
        "occlusion": lambda: np.repeat(s["occ_left"][..., None], 3, axis=2),
    }
    return np.concatenate([images[t]() for t in tiles], axis=1), (lo, hi)


def _legend(width: int, height: int = 34):
    """A disparity colour bar (far to near) and the Booster class swatches."""
    from PIL import Image, ImageDraw

    from clearstereo.materials.spec import BOOSTER_CLASSES

    img = Image.new("RGB", (width, height), (255, 255, 255))
    draw = ImageDraw.Draw(img)
    bar_w = min(220, width // 3)
    ramp = colourise(np.linspace(1e-3, 1.0, bar_w)[None, :].repeat(10, 0), 0.0, 1.0)
    img.paste(Image.fromarray(ramp), (4, 4))
    draw.text((4, 16), "disparity: low (far) .. high (near), row range in its label; black = no surface", fill=(0, 0, 0))
    x = max(bar_w + 12, width // 2)
    for c, name in BOOSTER_CLASSES.items():
        draw.rectangle([x, 4, x + 10, 14], fill=tuple(int(v) for v in CLASS_COLOURS[c]), outline=(0, 0, 0))
        draw.text((x + 14, 3), f"{c} {name}", fill=(0, 0, 0))
        x += 14 + int(draw.textlength(f"{c} {name}")) + 12
    draw.text((max(bar_w + 12, width // 2), 18), "class: black = nothing hit; occlusion: white = seen by the right camera", fill=(0, 0, 0))
    return img


def contact_sheet(root: Path, out: Path, max_samples: int = 16, tiles=TILES) -> Path:
    from PIL import Image, ImageDraw

    folders = sample_format.sample_folders(root)[:max_samples]
    if not folders:
        raise ValueError(f"{root}: no samples under scenes/")
    unknown = [t for t in tiles if t not in TILES]
    if unknown:
        raise ValueError(f"--tiles: unknown {unknown[0]!r} (known: {', '.join(TILES)})")
    made = [sample_row(f, tiles) for f in folders]
    rows = [r for r, _ in made]
    zoom = max(1, -(-160 * len(tiles) // rows[0].shape[1]))  # tiny samples are enlarged (nearest) to be seen
    rows = [np.repeat(np.repeat(r, zoom, axis=0), zoom, axis=1) for r in rows]
    w = max(max(r.shape[1] for r in rows), 640)
    tile_w = rows[0].shape[1] // len(tiles)
    label_h = 14
    legend = _legend(w)
    canvas = Image.new("RGB", (w, label_h + sum(r.shape[0] + label_h for r in rows) + legend.height), (255, 255, 255))
    draw = ImageDraw.Draw(canvas)
    for k, name in enumerate(tiles):
        draw.text((k * tile_w + 3, 1), name, fill=(0, 0, 0))
    y = label_h
    for folder, row, (_, (lo, hi)) in zip(folders, rows, made):
        draw.text((3, y + 1), f"sample {folder.name}   disparity {lo:.1f}..{hi:.1f} px", fill=(0, 0, 0))
        canvas.paste(Image.fromarray(row), (0, y + label_h))
        y += row.shape[0] + label_h
    canvas.paste(legend, (0, y))
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp")
    canvas.save(tmp, format="PNG")
    tmp.replace(out)
    return out
