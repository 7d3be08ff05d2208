"""Contact sheets: one row per sample (left, right, disparity, behind disparity, class mask, occlusion)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from clearstereo import sample_format
from clearstereo.colour import CLASS_COLOURS, colourise
from clearstereo.dataset.check import load_sample
from clearstereo.fileio import atomic_write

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


def _legend(width: int, tiles=TILES):
    """What the sheet's colours mean, one line each, for the tiles shown: the disparity colour bar (far to
    near), the Booster class swatches (wrapped to the width), the occlusion convention. Nothing overlaps."""
    from PIL import Image, ImageDraw

    from clearstereo.materials.spec import BOOSTER_CLASSES

    line = 16
    probe = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    items: list[tuple] = []  # (kind, payload) drawn one below the other
    if {"disparity", "behind"} & set(tiles):
        items.append(("bar", "disparity: low (far) .. high (near), each row's range in its label; black = no surface"))
    if "class" in tiles:
        x, row = 4, []
        for c, name in BOOSTER_CLASSES.items():
            step = 14 + int(probe.textlength(f"{c} {name}")) + 12
            if x + step > width and row:
                items.append(("swatches", row))
                x, row = 4, []
            row.append((x, c, name))
            x += step
        items.append(("swatches", row))
        items.append(("text", "class: black = nothing hit"))
    if "occlusion" in tiles:
        items.append(("text", "occlusion: white = seen by the right camera, black = occluded"))
    img = Image.new("RGB", (width, 4 + line * len(items)), (255, 255, 255))
    draw = ImageDraw.Draw(img)
    y = 3
    for kind, payload in items:
        if kind == "bar":
            bar_w = min(160, width // 4)
            img.paste(Image.fromarray(colourise(np.linspace(1e-3, 1.0, bar_w)[None, :].repeat(10, 0), 0.0, 1.0)), (4, y + 1))
            draw.text((bar_w + 10, y), payload, fill=(0, 0, 0))
        elif kind == "swatches":
            for x, c, name in payload:
                draw.rectangle([x, y + 1, x + 10, y + 11], fill=tuple(int(v) for v in CLASS_COLOURS[c]), outline=(0, 0, 0))
                draw.text((x + 14, y), f"{c} {name}", fill=(0, 0, 0))
        else:
            draw.text((4, y), payload, fill=(0, 0, 0))
        y += line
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
    legend = _legend(w, tiles)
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
    fmt = {".jpg": "JPEG", ".jpeg": "JPEG"}.get(out.suffix.lower(), "PNG")  # the bytes the file name promises
    return atomic_write(
        out, lambda tmp: canvas.convert("RGB").save(tmp, format=fmt, quality=92) if fmt == "JPEG" else canvas.save(tmp, format=fmt)
    )
