"""Contact sheets: one row per sample (left, right, disparity, behind disparity, class mask, occlusion by default;
also the material and instance maps and the number of layers along each ray), of any lighting set-up."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from clearstereo import sample_format
from clearstereo.colour import CLASS_COLOURS, colourise
from clearstereo.dataset.check import load_sample
from clearstereo.fileio import atomic_write

DEFAULT_TILES = ("left", "right", "disparity", "behind", "class", "occlusion")
TILES = (*DEFAULT_TILES, "material", "instance", "layers")


def id_colours(ids: np.ndarray) -> np.ndarray:
    """A distinct colour per id (material or instance), the same for the same id in every sample; 0 (nothing) black."""
    x = ids.astype(np.uint32) * np.uint32(2654435761)  # Knuth's multiplicative hash spreads neighbouring ids
    rgb = np.stack([(x >> 8) & 255, (x >> 16) & 255, (x >> 24) & 255], -1).astype(np.uint8) // 2 + 96
    rgb[ids == 0] = 0
    return rgb


def layer_counts(layers: dict) -> np.ndarray:
    """Surfaces along each left ray up to the first opaque one: 0 black, 1 grey, then brighter per layer."""
    n = (layers["disp"] > 0).sum(axis=0)
    return np.repeat(np.where(n == 0, 0, np.minimum(80 + 35 * n, 255)).astype(np.uint8)[..., None], 3, axis=2)


def sample_row(folder: Path, tiles=DEFAULT_TILES, illumination: int = 0) -> tuple[np.ndarray, tuple[float, float]]:
    """The row's tiles side by side (the views of lighting set-up `illumination`), and the disparity range its
    colours span."""
    s = load_sample(folder)
    if "layers" in tiles and "disp_left_layers" not in s:
        raise ValueError(f"--tiles layers: {folder} has no layers (rendered with --labels leaving them out)")
    if illumination:
        views = sample_format.illumination_dir(folder, illumination)
        if not (views / "left.png").is_file():
            raise ValueError(f"--illumination {illumination}: {folder} has no such lighting set-up ({views} is missing)")
        s["left"], s["right"] = sample_format.read(views, "left"), sample_format.read(views, "right")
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
        "material": lambda: id_colours(s["material_left"]),
        "instance": lambda: id_colours(s["instance_left"]),
        "layers": lambda: layer_counts(s["disp_left_layers"]),
    }
    return np.concatenate([images[t]() for t in tiles], axis=1), (lo, hi)


def _legend(width: int, tiles=DEFAULT_TILES):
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
    if {"material", "instance"} & set(tiles):
        items.append(("text", "material, instance: a colour per id (meta.json 'materials'; object index + 1), black = nothing"))
    if "layers" in tiles:
        items.append(("text", "layers: surfaces along the ray up to the first opaque one, grey = 1, brighter = more, black = none"))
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


def contact_sheet(root: Path, out: Path, max_samples: int = 16, tiles=DEFAULT_TILES, illumination: int = 0) -> Path:
    from PIL import Image, ImageDraw

    folders = sample_format.sample_folders(root)[:max_samples]
    if not folders:
        raise ValueError(f"{root}: no samples under scenes/")
    unknown = [t for t in tiles if t not in TILES]
    if unknown:
        raise ValueError(f"--tiles: unknown {unknown[0]!r} (known: {', '.join(TILES)})")
    made = [sample_row(f, tiles, illumination) for f in folders]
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
        setup = f"   lighting set-up {illumination}" if illumination else ""
        draw.text((3, y + 1), f"sample {folder.name}{setup}   disparity {lo:.1f}..{hi:.1f} px", fill=(0, 0, 0))
        canvas.paste(Image.fromarray(row), (0, y + label_h))
        y += row.shape[0] + label_h
    canvas.paste(legend, (0, y))
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fmt = {".jpg": "JPEG", ".jpeg": "JPEG"}.get(out.suffix.lower(), "PNG")  # the bytes the file name promises
    return atomic_write(
        out, lambda tmp: canvas.convert("RGB").save(tmp, format=fmt, quality=92) if fmt == "JPEG" else canvas.save(tmp, format=fmt)
    )
