"""Printed graphics as the packaging and books on a real table carry them: brand names, titles and small print
in Pillow's own font, simple logos and EAN-13-like barcodes. Each is a function of its Texture (seed, colours,
words, aspect), so both backends and a re-render get the same pixels.

The image is drawn at the proportions of the surface it covers (`aspect` = width / height: a label's
circumference over its height, a spine's length over its thickness) and resampled to the square texture,
which the surface's UVs stretch back: letters keep their shape.
"""

from __future__ import annotations

import numpy as np

from clearstereo.colour import linear_to_srgb, srgb_to_linear
from clearstereo.materials.spec import Texture

# Words for brands, products and titles: invented or generic, so nothing printed is anyone's trademark.
BRANDS = (
    "AQUA", "NORDA", "VITA", "PURA", "SOLE", "MARE", "KORU", "BELLA", "ALPINE", "LUMA", "ORTO", "FJORD",
    "TERRA", "CASA", "NOVA", "VELO", "MIRA", "OLEA", "BRIO", "ZEST",
)  # fmt: skip
PRODUCTS = (
    "Still Water", "Sparkling", "Olive Oil", "Orange Juice", "Apple Cider", "Tomato Passata", "Honey",
    "Oat Drink", "Lemonade", "Cold Brew", "Soy Sauce", "Vinegar", "Tea", "Cereal", "Crackers", "Rice",
    "Pasta", "Cocoa", "Coffee", "Biscuits",
)  # fmt: skip
TITLE_WORDS = (
    "The", "Light", "of", "Glass", "River", "Silent", "Winter", "Garden", "House", "Tide", "North", "Stone",
    "Letters", "Atlas", "Small", "Things", "Harbour", "Clear", "Water", "Night", "Paper", "Field", "Notes",
    "Modern", "Kitchen", "Lost", "Mirror", "Ocean", "Guide", "History",
)  # fmt: skip
NAMES = ("A. Berg", "L. Moreau", "K. Tanaka", "M. Rossi", "J. Okafor", "E. Lind", "S. Varga", "R. Costa", "T. Novak", "H. Weiss")
SMALL = "ingredients water natural flavour sugar salt acid vitamin store cool dry place best before net vol".split()


def words(rng: np.random.Generator, kind: str) -> list[str]:
    """The words a print of this kind carries, drawn once at sampling (recorded in scene.json)."""
    brand = str(BRANDS[int(rng.integers(len(BRANDS)))])
    if kind in ("label", "carton"):
        return [
            brand,
            str(PRODUCTS[int(rng.integers(len(PRODUCTS)))]),
            f"{int(rng.integers(100, 2000))} {'ml' if kind == 'label' else 'g'}",
        ]
    title = " ".join(str(TITLE_WORDS[int(i)]) for i in rng.integers(len(TITLE_WORDS), size=int(rng.integers(2, 5))))
    return [title, str(NAMES[int(rng.integers(len(NAMES)))])]


def _font(size: int):
    from PIL import ImageFont

    return ImageFont.load_default(size=max(6, int(size)))


def _rgb8(c) -> tuple[int, int, int]:
    return tuple(int(v) for v in np.round(linear_to_srgb(np.asarray(c, float)) * 255))


def _fit(draw, text: str, width: float, height: float):
    """The largest font (of Pillow's scalable default) at which `text` fits in width x height pixels."""
    size = max(6, int(height))
    while size > 6:
        font = _font(size)
        x0, y0, x1, y1 = draw.textbbox((0, 0), text, font=font)
        if x1 - x0 <= width and y1 - y0 <= height:
            return font
        size = int(size * 0.9)
    return _font(6)


def _centred(draw, text: str, cx: float, cy: float, width: float, height: float, fill, stroke: int = 0) -> None:
    font = _fit(draw, text, width, height)
    draw.text((cx, cy), text, font=font, fill=fill, anchor="mm", stroke_width=stroke, stroke_fill=fill)


def _barcode(rng, draw, x: float, y: float, w: float, h: float, ink, paper) -> None:
    """An EAN-13-like code: guard bars, 95 modules of random bars, digits under it."""
    draw.rectangle([x - w * 0.06, y - h * 0.06, x + w * 1.06, y + h * 1.25], fill=paper)
    modules = np.concatenate([[1, 0, 1], rng.integers(0, 2, 42), [0, 1, 0, 1, 0], rng.integers(0, 2, 42), [1, 0, 1]])
    m = w / len(modules)
    for k, bar in enumerate(modules):
        if bar:
            draw.rectangle([x + k * m, y, x + (k + 1) * m - 0.01, y + h], fill=ink)
    digits = "".join(str(d) for d in rng.integers(0, 10, 13))
    _centred(draw, digits, x + w / 2, y + h * 1.12, w, h * 0.22, ink)


def _logo(rng, draw, cx: float, cy: float, r: float, fill, paper) -> None:
    """A simple mark: a ring, a leaf-like lens, a star or a drop, in the accent colour."""
    kind = int(rng.integers(4))
    if kind == 0:
        draw.ellipse([cx - r, cy - r, cx + r, cy + r], fill=fill)
        draw.ellipse([cx - r * 0.6, cy - r * 0.6, cx + r * 0.6, cy + r * 0.6], fill=paper)
    elif kind == 1:
        draw.chord([cx - r, cy - r * 1.6, cx + r * 1.4, cy + r * 0.4], 90, 270, fill=fill)
        draw.chord([cx - r * 1.4, cy - r * 0.4, cx + r, cy + r * 1.6], 270, 90, fill=fill)
    elif kind == 2:
        a = np.pi / 2 + np.arange(10) * np.pi / 5
        rad = np.where(np.arange(10) % 2 == 0, r, r * 0.45)
        draw.polygon([(cx + q * np.cos(t), cy - q * np.sin(t)) for q, t in zip(rad, a)], fill=fill)
    else:
        draw.ellipse([cx - r * 0.8, cy - r * 0.2, cx + r * 0.8, cy + r * 1.4], fill=fill)
        draw.polygon([(cx - r * 0.72, cy + r * 0.3), (cx, cy - r * 1.2), (cx + r * 0.72, cy + r * 0.3)], fill=fill)


def _small_print(rng, draw, x0: float, y0: float, x1: float, y1: float, ink, lines: int) -> None:
    """Lines of small print filling the box (words dropped from the end until a line fits)."""
    h = (y1 - y0) / max(lines, 1)
    font = _font(h * 0.75)
    for k in range(lines):
        line = [str(SMALL[int(i)]) for i in rng.integers(len(SMALL), size=12)]
        while len(line) > 1 and draw.textbbox((x0, 0), " ".join(line), font=font)[2] > x1:
            line.pop()
        draw.text((x0, y0 + k * h), " ".join(line), font=font, fill=ink)


def print_image(tex: Texture) -> np.ndarray:
    """(res, res, 3) float32 linear RGB of a printed texture (Texture.kind in PRINT_KINDS). Row 0 is v = 1."""
    from PIL import Image, ImageDraw

    rng = np.random.default_rng(tex.seed)
    res = tex.resolution
    # drawn at the surface's proportions, about res pixels along its longer side times 2 (then resampled)
    long_side = 2 * res
    w, h = (long_side, max(8, int(long_side / tex.aspect))) if tex.aspect >= 1 else (max(8, int(long_side * tex.aspect)), long_side)
    ink, paper = _rgb8(tex.colors[0]), _rgb8(tex.colors[1])
    accent = tuple(int(v) for v in rng.integers(20, 230, 3))
    img = Image.new("RGB", (w, h), paper)
    draw = ImageDraw.Draw(img)
    text = list(tex.text) if tex.text else words(rng, tex.kind)
    if tex.kind == "label":  # wraps around a bottle: the face twice, at u = 1/4 and 3/4, barcode between
        draw.rectangle([0, int(h * 0.78), w, int(h * 0.9)], fill=accent)
        panels = 2 if tex.aspect > 2 else 1
        pw = w / (2 * panels)
        for k in range(panels):
            cx = (2 * k + 0.5) * pw if panels == 2 else w / 2
            _logo(rng, draw, cx, h * 0.2, h * 0.1, accent, paper)
            _centred(draw, text[0], cx, h * 0.46, pw * 0.9, h * 0.22, ink, stroke=max(1, h // 150))
            _centred(draw, text[1], cx, h * 0.66, pw * 0.85, h * 0.1, ink)
            _centred(draw, text[2], cx, h * 0.84, pw * 0.5, h * 0.07, paper)
            bx = cx + pw * 0.55
            _barcode(rng, draw, bx, h * 0.3, min(pw * 0.6, h * 0.5), h * 0.25, (10, 10, 10), (250, 250, 250))
            _small_print(rng, draw, bx, h * 0.05, bx + pw * 0.6, h * 0.22, ink, 4)
    elif tex.kind == "carton":
        draw.rectangle([0, 0, w, int(h * 0.18)], fill=accent)
        _centred(draw, text[0], w / 2, h * 0.09, w * 0.8, h * 0.12, paper, stroke=max(1, h // 200))
        _logo(rng, draw, w * 0.5, h * 0.38, min(w, h) * 0.12, accent, paper)
        _centred(draw, text[1], w / 2, h * 0.6, w * 0.85, h * 0.12, ink, stroke=max(1, h // 300))
        _centred(draw, text[2], w / 2, h * 0.72, w * 0.4, h * 0.06, ink)
        _small_print(rng, draw, w * 0.05, h * 0.8, w * 0.6, h * 0.97, ink, 4)
        _barcode(rng, draw, w * 0.66, h * 0.8, w * 0.28, h * 0.12, (10, 10, 10), (250, 250, 250))
    elif tex.kind == "cover":  # a book's front: a band of colour, the title, the author
        draw.rectangle([0, int(h * 0.55), w, int(h * 0.8)], fill=accent)
        title = text[0].split()
        lines = [" ".join(title[: (len(title) + 1) // 2]), " ".join(title[(len(title) + 1) // 2 :])]
        for k, line in enumerate(t for t in lines if t):
            _centred(draw, line, w / 2, h * (0.18 + 0.14 * k), w * 0.85, h * 0.12, ink, stroke=max(1, h // 250))
        _centred(draw, text[1], w / 2, h * 0.9, w * 0.6, h * 0.06, ink)
        _logo(rng, draw, w / 2, h * 0.675, h * 0.08, paper, accent)
    else:  # spine: title and author along its length
        _centred(draw, text[0], w * 0.42, h / 2, w * 0.7, h * 0.55, ink)
        _centred(draw, text[1], w * 0.86, h / 2, w * 0.2, h * 0.4, ink)
        draw.rectangle([0, 0, w * 0.04, h], fill=accent)
        draw.rectangle([w * 0.96, 0, w, h], fill=accent)
    img = img.resize((res, res), Image.LANCZOS)
    srgb = np.asarray(img, dtype=np.float64) / 255.0
    return srgb_to_linear(srgb).astype(np.float32)
